"""The radio of one step inside numba (paper section 3.2): every receiver's links
(its relay and the relays within R_s of it), their shadowing and gains, the
relays' powers (Foschini-Miljanic / Yates within P_max, or P_max throughout),
and every receiver's SINR. The formulas are in
:mod:`~heteroswarm.abm.coverage.kernels.radio`."""

import math

import numba as nb

from heteroswarm.abm.coverage.kernels.radio import (
    db_to_lin,
    path_gain,
    power_control,
    shadow_update,
    sinr_db,
)
from heteroswarm.abm.coverage.kernels.state import PARENT, PX, PY, QOS_CONSTRAINT, SINR, X, Y


@nb.njit(cache=True, _nrt=False, inline="always")
def link_relays(k, s, af, ai, rg_start, rg_items, hubs):
    """The relays whose links receiver k hears: its own and those within R_s of it,
    ascending, into ``hubs`` (from the radio grid's buckets); returns how many, as a
    negative number when some other relay is within R_s + 3 eps (k is not isolated:
    within one step a relay could enter its interference set)."""
    nh = s.n_hub
    rs2 = s.r_s * s.r_s
    iso2 = (s.r_s + 3.0 * s.eps) ** 2
    isolated = True
    xk = af[k, X]
    yk = af[k, Y]
    par = ai[k, PARENT]
    cx = min(max(int(math.floor(xk / s.rg_cell)), 0), s.rgx - 1)
    cy = min(max(int(math.floor(yk / s.rg_cell)), 0), s.rgy - 1)
    nhub = 0
    has_par = False
    for yy in range(max(cy - 1, 0), min(cy + 2, s.rgy)):
        for xx in range(max(cx - 1, 0), min(cx + 2, s.rgx)):
            b = yy * s.rgx + xx
            for e in range(rg_start[b], rg_start[b + 1]):
                j = rg_items[e]
                if j >= nh:
                    continue
                dx = af[j, X] - xk
                dy = af[j, Y] - yk
                d2 = dx * dx + dy * dy
                if j != par and d2 <= iso2:
                    isolated = False
                if d2 <= rs2:
                    hubs[nhub] = j
                    nhub += 1
                    if j == par:
                        has_par = True
    if not has_par:
        hubs[nhub] = par
        nhub += 1
    for a in range(1, nhub):
        v = hubs[a]
        b2 = a - 1
        while b2 >= 0 and hubs[b2] > v:
            hubs[b2 + 1] = hubs[b2]
            b2 -= 1
        hubs[b2 + 1] = v
    return nhub if isolated else -nhub


@nb.njit(cache=True, _nrt=False, inline="always")
def radio_step(t, s, st, sc):
    """Shadowing, power control and every receiver's SINR (dB, into af[:, SINR]).
    Inlined into the step, whose bundles a call would copy field by field (measured:
    about 3 % of a pursuit-evasion step; docs/development/kernels-coverage.md)."""
    af = st.af
    ai = st.ai
    shadow = st.shadow
    shadow_step = st.shadow_step
    rstreams = st.rstreams
    power = st.power
    hubs = sc.hubs
    rg_start = sc.rg_start
    rg_items = sc.rg_items
    srv_tx = sc.srv_tx
    srv_a = sc.srv_a
    srv_s = sc.srv_s
    int_start = sc.int_start
    int_tx = sc.int_tx
    int_a = sc.int_a
    int_s = sc.int_s
    nh = s.n_hub
    nl = s.n - nh
    q = 0
    for k in range(nh, s.n):
        r = k - nh
        int_start[r] = q
        xk = af[k, X]
        yk = af[k, Y]
        par = ai[k, PARENT]
        nhub = link_relays(k, s, af, ai, rg_start, rg_items, hubs)
        sc.iso[r] = 1 if nhub > 0 else 0
        nhub = abs(nhub)
        for e in range(nhub):
            j = hubs[e]
            dx = xk - af[j, X]
            dy = yk - af[j, Y]
            ddx = dx - (af[k, PX] - af[j, PX])
            ddy = dy - (af[k, PY] - af[j, PY])
            fresh = shadow_step[j, r] != t - 1
            sh = shadow_update(shadow[j, r], fresh, math.sqrt(ddx * ddx + ddy * ddy),
                               s.decorrelation, s.sigma_db, rstreams, k)
            shadow[j, r] = sh
            shadow_step[j, r] = t
            dist = math.sqrt(dx * dx + dy * dy)
            gain = path_gain(dist, s.beta, s.l0, s.gain_k, s.lmin)
            add = 0.0
            if s.additive:
                add = s.psi0 * db_to_lin(sh)
            else:
                gain *= db_to_lin(sh)
            if j == par:
                srv_tx[r] = j
                srv_a[r] = gain
                srv_s[r] = add
            else:
                int_tx[q] = j
                int_a[q] = gain
                int_s[q] = add
                q += 1
    int_start[nl] = q
    if s.power_control:
        power_control(nl, srv_tx, srv_a, srv_s, int_start, int_tx, int_a, int_s, power,
                      sc.pscratch, s.pc_iters, s.threshold_lin, s.noise, s.pmin, s.pmax)
    else:
        for j in range(nh):
            power[j] = s.pmax
    for k in range(nh, s.n):
        af[k, SINR] = sinr_db(k - nh, power, srv_tx, srv_a, srv_s, int_start, int_tx, int_a,
                              int_s, s.noise)
    if s.qos == QOS_CONSTRAINT:
        # iso[nl]: the receivers that are not isolated (the QoS checks scan for them)
        sc.iso[nl] = 0
        for r in range(nl):
            sc.iso[nl] += 1 - sc.iso[r]
        for r in range(nl):
            sc.reach2[r] = (reach_distance(power[srv_tx[r]], srv_a[r], srv_s[r],
                                           af[nh + r, X] - af[srv_tx[r], X],
                                           af[nh + r, Y] - af[srv_tx[r], Y], s)
                            if sc.iso[r] == 1 else -1.0)


@nb.njit(cache=True, _nrt=False, inline="always")
def reach_distance(p, a, add, dx, dy, s):
    """Squared distance from its relay within which an isolated receiver (one no relay
    can bring interference to within a step: :func:`link_relays`) keeps SINR >= T +
    qos margin at power p, its link now having gain a and additive term add at offset
    (dx, dy); shrunk by a relative 1e-9 so that it only ever answers where the exact
    prediction agrees (-1: nowhere, inf: everywhere). A shortcut of the QoS checks."""
    d = max(math.sqrt(dx * dx + dy * dy), s.lmin)
    left = s.qos_lin * s.noise - add
    if left <= 0.0:
        return math.inf
    # p a (d / l)^beta = left  ->  l = d (p a / left)^(1 / beta), where the gain follows
    # (l0 / l)^beta (l >= l_min)
    ratio = p * a / left
    if ratio <= 0.0:
        return -1.0
    lim = d * math.exp(math.log(ratio) / s.beta)
    if lim < s.lmin:
        return -1.0
    lim *= 1.0 - 1e-9
    return lim * lim


@nb.njit(cache=True, _nrt=False, inline="always")
def link_gain(dx, dy, j, r, t, s, shadow, shadow_step):
    """(a, s) of the link from relay j to receiver r at offset (dx, dy) (m): received power
    = P_j a + s, with the link's shadowing of this step (its median, 0 dB, for a link the
    receiver did not hear this step)."""
    gain = path_gain(math.sqrt(dx * dx + dy * dy), s.beta, s.l0, s.gain_k, s.lmin)
    sh = shadow[j, r] if shadow_step[j, r] == t else 0.0
    if s.additive:
        return gain, s.psi0 * db_to_lin(sh)
    return gain * db_to_lin(sh), 0.0


@nb.njit(cache=True, _nrt=False)
def interference_at(k, ex, ey, t, s, st, sc):
    """Noise plus the power receiver k would hear at (ex, ey) from every relay other than
    its own within R_s of it, the relays where ``sc.rpx, sc.rpy`` hold them (decided so
    far this step), this step's powers and shadowing; summed in ascending index order.
    The relays have moved at most one step since the radio grid was bucketed, so the
    3 x 3 cells around (ex, ey) hold them (W)."""
    nh = s.n_hub
    r = k - nh
    rpx = sc.rpx
    rpy = sc.rpy
    hubs = sc.hubs
    rg_start = sc.rg_start
    rg_items = sc.rg_items
    srv = st.ai[k, PARENT]
    rs2 = s.r_s * s.r_s
    cx = min(max(int(math.floor(ex / s.rg_cell)), 0), s.rgx - 1)
    cy = min(max(int(math.floor(ey / s.rg_cell)), 0), s.rgy - 1)
    nint = 0
    for yy in range(max(cy - 1, 0), min(cy + 2, s.rgy)):
        for xx in range(max(cx - 1, 0), min(cx + 2, s.rgx)):
            b = yy * s.rgx + xx
            for e in range(rg_start[b], rg_start[b + 1]):
                j = rg_items[e]
                if j >= nh or j == srv:
                    continue
                dx = ex - rpx[j]
                dy = ey - rpy[j]
                if dx * dx + dy * dy <= rs2:
                    # insertion in ascending order (a handful at most)
                    a = nint
                    while a > 0 and hubs[a - 1] > j:
                        hubs[a] = hubs[a - 1]
                        a -= 1
                    hubs[a] = j
                    nint += 1
    tot = s.noise
    for a in range(nint):
        j = hubs[a]
        g, add = link_gain(ex - rpx[j], ey - rpy[j], j, r, t, s, st.shadow, st.shadow_step)
        tot += st.power[j] * g + add
    return tot


@nb.njit(cache=True, _nrt=False, inline="always")
def predicted_sinr(k, ex, ey, t, s, st, sc):
    """SINR (linear) receiver k would have at (ex, ey), served by its relay (see
    :func:`interference_at`)."""
    srv = st.ai[k, PARENT]
    g, add = link_gain(ex - sc.rpx[srv], ey - sc.rpy[srv], srv, k - s.n_hub, t, s, st.shadow,
                       st.shadow_step)
    return (st.power[srv] * g + add) / interference_at(k, ex, ey, t, s, st, sc)


@nb.njit(cache=True, _nrt=False, inline="always")
def surely_holds(k, ex, ey, s, st, sc):
    """The QoS checks' shortcut: receiver k is isolated and (ex, ey) lies within its reach
    of its relay's decided position (:func:`reach_distance`), so the exact prediction
    would find T + qos margin there too."""
    r = k - s.n_hub
    if sc.iso[r] == 0:
        return False
    i = st.ai[k, PARENT]
    dx = ex - sc.rpx[i]
    dy = ey - sc.rpy[i]
    return dx * dx + dy * dy <= sc.reach2[r]


@nb.njit(cache=True, _nrt=False)
def hearers_hold(i, t, s, st, sc):
    """Whether every receiver of another relay that hears relay i (i within R_s of it)
    keeps a predicted SINR of T + margin where it is, with the powers as they are now."""
    af = st.af
    ai = st.ai
    nh = s.n_hub
    if sc.iso[s.n - nh] == 0:
        return True
    rs2 = s.r_s * s.r_s
    x = sc.rpx[i]
    y = sc.rpy[i]
    gx = min(max(int(math.floor(x / s.rg_cell)), 0), s.rgx - 1)
    gy = min(max(int(math.floor(y / s.rg_cell)), 0), s.rgy - 1)
    for yy in range(max(gy - 1, 0), min(gy + 2, s.rgy)):
        for xx in range(max(gx - 1, 0), min(gx + 2, s.rgx)):
            c = yy * s.rgx + xx
            for e in range(sc.lg_start[c], sc.lg_start[c + 1]):
                k = nh + sc.lg_items[e]
                if ai[k, PARENT] == i or sc.iso[k - nh] == 1:
                    continue
                dx = af[k, X] - x
                dy = af[k, Y] - y
                if (dx * dx + dy * dy <= rs2
                        and predicted_sinr(k, af[k, X], af[k, Y], t, s, st, sc) < s.qos_lin):
                    return False
    return True


@nb.njit(cache=True, _nrt=False)
def raise_power(k, t, s, st, sc):
    """Raise receiver k's relay to the power that gives k the power control's target
    T + pc margin where it is, if that is within P_max and every receiver of another
    relay that hears it keeps T + qos margin; the old power goes to the undo log
    (``sc.undo_j``, ``sc.undo_p``; ``sc.undo_j[n_hub]`` counts the entries)."""
    i = st.ai[k, PARENT]
    ex = st.af[k, X]
    ey = st.af[k, Y]
    g, add = link_gain(ex - sc.rpx[i], ey - sc.rpy[i], i, k - s.n_hub, t, s, st.shadow,
                       st.shadow_step)
    need = (s.threshold_lin * interference_at(k, ex, ey, t, s, st, sc) - add) / g
    old = st.power[i]
    if need > s.pmax:
        return False
    if need <= old:
        return True
    st.power[i] = need
    if not hearers_hold(i, t, s, st, sc):
        st.power[i] = old
        return False
    u = sc.undo_j[s.n_hub]
    sc.undo_j[u] = i
    sc.undo_p[u] = old
    sc.undo_j[s.n_hub] = u + 1
    return True


@nb.njit(cache=True, _nrt=False, inline="always")
def receiver_holds(k, t, s, st, sc, b, bx_old, by_old):
    """Whether receiver k, where it is, lets relay b move to ``(sc.rpx[b], sc.rpy[b])``
    from (bx_old, by_old) under the QoS constraint. A receiver at T + margin or above
    before the move keeps a predicted SINR of T + margin, if need be with its relay's
    power raised (:func:`raise_power`); one already below it may not be pushed further
    down by a relay that interferes with it, but its own relay may move (the receiver
    restores its SINR by following it: a relay that waited would hold up the start)."""
    ex = st.af[k, X]
    ey = st.af[k, Y]
    if surely_holds(k, ex, ey, s, st, sc):
        return True
    now = predicted_sinr(k, ex, ey, t, s, st, sc)
    if now >= s.qos_lin:
        return True
    nx = sc.rpx[b]
    ny = sc.rpy[b]
    sc.rpx[b] = bx_old
    sc.rpy[b] = by_old
    before = predicted_sinr(k, ex, ey, t, s, st, sc)
    sc.rpx[b] = nx
    sc.rpy[b] = ny
    if before < s.qos_lin:
        return st.ai[k, PARENT] == b or now >= before
    return raise_power(k, t, s, st, sc)


@nb.njit(cache=True, _nrt=False, inline="always")
def relay_move_holds(b, cx, cy, t, s, st, sc):
    """Whether relay b may move to (cx, cy) under the QoS constraint: every receiver it
    serves, and every receiver within R_s of (cx, cy), keeps it (:func:`receiver_holds`),
    each where it is now, the relays before b where they decided to go and those after
    where they are. On success the decided position of b becomes (cx, cy) and the power
    raises stay; on failure both are undone. Inlined: it runs for every relay that
    moves, every step, and a call would copy the bundles field by field."""
    af = st.af
    ai = st.ai
    nh = s.n_hub
    ox = sc.rpx[b]
    oy = sc.rpy[b]
    sc.rpx[b] = cx
    sc.rpy[b] = cy
    sc.undo_j[nh] = 0
    ok = True
    for e in range(sc.leaf_start[b], sc.leaf_start[b + 1]):
        if not receiver_holds(sc.leaf_items[e], t, s, st, sc, b, ox, oy):
            ok = False
            break
    if ok and sc.iso[s.n - nh] > 0:
        # the receivers of other relays within R_s of (cx, cy), checked in index order
        # (a power raise for one changes what the next one hears)
        near = sc.near
        nn = 0
        rs2 = s.r_s * s.r_s
        gx = min(max(int(math.floor(cx / s.rg_cell)), 0), s.rgx - 1)
        gy = min(max(int(math.floor(cy / s.rg_cell)), 0), s.rgy - 1)
        for yy in range(max(gy - 1, 0), min(gy + 2, s.rgy)):
            for xx in range(max(gx - 1, 0), min(gx + 2, s.rgx)):
                c = yy * s.rgx + xx
                for e in range(sc.lg_start[c], sc.lg_start[c + 1]):
                    k = nh + sc.lg_items[e]
                    if ai[k, PARENT] == b or sc.iso[k - nh] == 1:
                        continue
                    dx = af[k, X] - cx
                    dy = af[k, Y] - cy
                    if dx * dx + dy * dy <= rs2:
                        a = nn
                        while a > 0 and near[a - 1] > k:
                            near[a] = near[a - 1]
                            a -= 1
                        near[a] = k
                        nn += 1
        for a in range(nn):
            if not receiver_holds(near[a], t, s, st, sc, b, ox, oy):
                ok = False
                break
    if not ok:
        sc.rpx[b] = ox
        sc.rpy[b] = oy
        for u in range(sc.undo_j[nh] - 1, -1, -1):
            st.power[sc.undo_j[u]] = sc.undo_p[u]
    return ok
