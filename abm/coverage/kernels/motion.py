"""Motion under the connectivity constraints inside numba (Theorem 1 with two
documented corrections; paper section 3.1).

A relay-relay Gabriel edge keeps both ends inside the disk of radius R/2
about their midpoint (Ando et al.; Cortes, Martinez, Bullo 2006), a
relay-base edge keeps the relay inside B(b, R); a relay-leaf link with
p = x_i + (eps / R)(x_k - x_i) keeps the relay inside B(p, eps) and the leaf
inside B(p, R - eps): the radii of Theorem 1 (goal points in B(x_i, R -
eps), the relay moving at most eps), with the centre moved toward the leaf
so that both current positions lie inside and the rule stays feasible step
after step. Every disk holds the current position, so no intersection is
empty; a relay takes a few sweeps of alternating projections and then the
exact line search from its position; a bicycle shortens its step (and may
back off) until the end point is feasible. Search-mode agents also keep to
the band B(x_i, R_eps - eps) minus B(x_i, R_s + eps) of Corollary 1 while
they are in it. Every agent writes its next state into the N* columns; the
commit makes it the state.
"""

import math

import numba as nb

from heteroswarm.abm.coverage.gains import G_HEADING, G_OBSTACLE
from heteroswarm.abm.coverage.kernels.dynamics import bicycle_arc, servo
from heteroswarm.abm.coverage.kernels.geometry import disk_smax
from heteroswarm.abm.coverage.kernels.laws import (
    bicycle_command,
    evader_law,
    generalist_law,
    hub_law,
    leaf_law,
    virtual_velocity,
)
from heteroswarm.abm.coverage.kernels.obstacles import (
    clear_path,
    line_filter,
    obstacle_accel,
    required_clearance,
    seg_candidates,
)
from heteroswarm.abm.coverage.kernels.reception import predicted_sinr, relay_move_holds, surely_holds
from heteroswarm.abm.coverage.kernels.state import (
    BICYCLE,
    BODY,
    C_FOLLOWER,
    C_QOS,
    C_QOS_CUT,
    C_STALLED,
    CT,
    E_CAPTURED,
    E_X,
    E_Y,
    GAM,
    GD,
    GENERALIST,
    KIND,
    M_DISABLED,
    M_FOLLOWER,
    M_HOLD,
    M_QOS,
    M_SEARCH,
    MODE,
    NCT,
    NST,
    NTH,
    NV,
    NVX,
    NVY,
    NX,
    NY,
    PARENT,
    PX,
    PY,
    QOS_CONSTRAINT,
    RADIUS_TOL,
    REVERSE,
    REVERSE_S,
    SENSOR,
    ST,
    TH,
    VX,
    VY,
    V,
    X,
    Y,
)

#: fractions of the commanded speed a bicycle tries, in order, until its step is feasible
#: (backing off at half speed is the escape when no forward step is)
SPEED_TRIES = (1.0, 0.5, 0.25, 0.125, 0.0625, -0.5, 0.0)
#: alternating-projection sweeps before the exact line search (relays)
SWEEPS = 6


@nb.njit(cache=True, _nrt=False)
def project_disks(x, y, tx, ty, disks, nd):
    """A point near t inside every disk (cx, cy, r) of ``disks[:nd]``, each of which
    holds x: alternating projections, then the exact line search from x."""
    px = tx
    py = ty
    for _ in range(SWEEPS):
        moved = False
        for d in range(nd):
            dx = px - disks[d, 0]
            dy = py - disks[d, 1]
            r = disks[d, 2]
            d2 = dx * dx + dy * dy
            if d2 > r * r:
                f = r / math.sqrt(d2)
                px = disks[d, 0] + f * dx
                py = disks[d, 1] + f * dy
                moved = True
        if not moved:
            break
    sc = 1.0
    for d in range(nd):
        sd = disk_smax(x, y, px - x, py - y, disks[d, 0], disks[d, 1], disks[d, 2])
        if sd < sc:
            sc = sd
    return x + sc * (px - x), y + sc * (py - y)


@nb.njit(cache=True, _nrt=False)
def ground_feasible(x, y, ex, ey, disks, nd, band, segs, cand, nc, req2):
    """Whether a bicycle's end of step e is allowed: inside every disk, inside the band
    ``band = (bx, by, rin, rout)`` when rin >= 0, and clear of the edges."""
    for d in range(nd):
        dx = ex - disks[d, 0]
        dy = ey - disks[d, 1]
        if dx * dx + dy * dy > disks[d, 2] * disks[d, 2]:
            return False
    if band[2] >= 0.0:
        dx = ex - band[0]
        dy = ey - band[1]
        d2 = dx * dx + dy * dy
        if d2 < band[2] * band[2] or d2 > band[3] * band[3]:
            return False
    return clear_path(x, y, ex, ey, segs, cand, nc, req2)


@nb.njit(cache=True, _nrt=False, inline="always")
def qos_allows(a, ex, ey, check, t, s, st, sc, stay):
    """The QoS constraint on agent a's end of step e: a ground agent (``check`` 1) keeps a
    predicted SINR of T + margin or no lower than ``stay`` (its SINR if it stayed; a
    negative value: not known yet, then worked out here and returned); a relay
    (``check`` 2) keeps every receiver it affects (:func:`relay_move_holds`). Returns
    (allowed, stay)."""
    if check == 1:
        if surely_holds(a, ex, ey, s, st, sc):
            return True, stay
        pred = predicted_sinr(a, ex, ey, t, s, st, sc)
        if pred >= s.qos_lin:
            return True, stay
        if stay < 0.0:
            # what staying gives: only needed once a step falls below T + margin
            x = st.af[a, X]
            y = st.af[a, Y]
            stay = (s.qos_lin if surely_holds(a, x, y, s, st, sc)
                    else predicted_sinr(a, x, y, t, s, st, sc))
        return pred >= stay, stay
    return relay_move_holds(a, ex, ey, t, s, st, sc), stay


@nb.njit(cache=True, _nrt=False, inline="always")
def ground_move(af, a, v, disks, nd, band, segs, cand, nc, req2, s, check, t, st, sc):
    """Write agent a's feasible end of step (NX, NY, NTH, NV) for commanded speed v;
    returns the fraction of v taken (SPEED_TRIES: negative for the escape, 0 to stop).
    ``check`` adds the QoS constraint (:func:`qos_allows`; 0: none); a step the
    constraint alone refused is counted in C_QOS_CUT."""
    x = af[a, X]
    y = af[a, Y]
    th = af[a, TH]
    ct = af[a, CT]
    sn = af[a, ST]
    gam = af[a, GAM]
    # a step keeps T + margin or, for a receiver already below it, what staying gives
    # (worked out by qos_allows when a step first falls below T + margin)
    stay = -1.0
    cut = False
    for f in SPEED_TRIES:
        vt = v * f
        ex, ey, eth, ect, est = bicycle_arc(x, y, th, ct, sn, vt, gam, s.wheelbase, s.dt)
        ok = f == 0.0
        if not ok and ground_feasible(x, y, ex, ey, disks, nd, band, segs, cand, nc, req2):
            ok = check == 0
            if not ok:
                ok, stay = qos_allows(a, ex, ey, check, t, s, st, sc, stay)
            cut = cut or not ok
        if ok:
            if f == 0.0:
                ex = x
                ey = y
                eth = th
                ect = ct
                est = sn
            af[a, NX] = ex
            af[a, NY] = ey
            af[a, NTH] = eth
            af[a, NCT] = ect
            af[a, NST] = est
            af[a, NV] = vt
            af[a, NVX] = vt * ect
            af[a, NVY] = vt * est
            if cut:
                st.counters[C_QOS_CUT] += 1
            return f
    return 0.0

@nb.njit(cache=True, _nrt=False, inline="always")
def after_move(ai, a, f, v, s, counters):
    """Bookkeeping of a bicycle's step: count a stop; an escape starts (or ends) a
    reversing manoeuvre."""
    if f == 0.0 and v != 0.0:
        counters[C_STALLED] += 1
    if f < 0.0:
        ai[a, REVERSE] = 0 if v < 0.0 else int(math.ceil(REVERSE_S / s.dt))


@nb.njit(cache=True, _nrt=False, inline="always")
def hub_disks(af, b, s, bx, by, gg_start, gg_items, leaf_start, leaf_items, disks):
    """The connectivity disks of relay b (see the module docstring); returns how many."""
    nh = s.n_hub
    nd = 0
    tb = RADIUS_TOL * s.r_backbone
    for e in range(gg_start[b], gg_start[b + 1]):
        j = gg_items[e]
        if j == nh:
            disks[nd, 0] = s.base_x
            disks[nd, 1] = s.base_y
            disks[nd, 2] = s.r_backbone - tb
        else:
            disks[nd, 0] = 0.5 * (bx[b] + bx[j])
            disks[nd, 1] = 0.5 * (by[b] + by[j])
            disks[nd, 2] = 0.5 * (s.r_backbone - tb)
        nd += 1
    tl = RADIUS_TOL * s.r_leaf
    w = s.eps / s.r_leaf
    for e in range(leaf_start[b], leaf_start[b + 1]):
        k = leaf_items[e]
        disks[nd, 0] = af[b, X] + w * (af[k, X] - af[b, X])
        disks[nd, 1] = af[b, Y] + w * (af[k, Y] - af[b, Y])
        disks[nd, 2] = s.eps - 0.5 * tl
        nd += 1
    return nd


@nb.njit(cache=True, _nrt=False, inline="always")
def move_holonomic(af, b, ux, uy, s, disks, nd, segs, cand, nc, req2):
    """A holonomic relay's next position (NX, NY): the double integrator's step
    (acceleration and speed caps), projected into its connectivity disks and cut short
    of the edges; returns whether it was commanded to move."""
    a2 = ux * ux + uy * uy
    if a2 > s.relay_amax * s.relay_amax:
        f = s.relay_amax / math.sqrt(a2)
        ux *= f
        uy *= f
    vx = af[b, VX] + ux * s.dt
    vy = af[b, VY] + uy * s.dt
    sp = math.sqrt(vx * vx + vy * vy)
    if sp > s.relay_vmax:
        vx *= s.relay_vmax / sp
        vy *= s.relay_vmax / sp
    disks[nd, 0] = af[b, X]
    disks[nd, 1] = af[b, Y]
    disks[nd, 2] = s.relay_vmax * s.dt
    tx, ty = project_disks(af[b, X], af[b, Y], af[b, X] + vx * s.dt, af[b, Y] + vy * s.dt,
                           disks, nd + 1)
    sl = line_filter(af[b, X], af[b, Y], tx, ty, segs, cand, nc, req2)
    af[b, NX] = af[b, X] + sl * (tx - af[b, X])
    af[b, NY] = af[b, Y] + sl * (ty - af[b, Y])
    af[b, NTH] = af[b, TH]
    af[b, NCT] = af[b, CT]
    af[b, NST] = af[b, ST]
    return sp > 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def relay_qos_cut(b, t, s, st, sc, segs, cand, nc, req2):
    """Shorten holonomic relay b's step (NX, NY) until the QoS constraint holds: the
    step itself, then halves of it down to 1/16 (each still clear of the edges), else
    no step. A step that holds becomes b's decided position in ``sc.rpx``."""
    af = st.af
    x = af[b, X]
    y = af[b, Y]
    dx = af[b, NX] - x
    dy = af[b, NY] - y
    if dx == 0.0 and dy == 0.0:
        return
    f = 1.0
    for _ in range(5):
        ex = x + f * dx
        ey = y + f * dy
        if ((f == 1.0 or clear_path(x, y, ex, ey, segs, cand, nc, req2))
                and relay_move_holds(b, ex, ey, t, s, st, sc)):
            if f < 1.0:
                st.counters[C_QOS_CUT] += 1
                af[b, NX] = ex
                af[b, NY] = ey
            return
        f *= 0.5
    st.counters[C_QOS_CUT] += 1
    af[b, NX] = x
    af[b, NY] = y

@nb.njit(cache=True, _nrt=False)
def move_relays(t, s, g, st, ar, sc):
    """Every relay's law (mode counted) and next state, in index order: obstacle
    repulsion (when it avoids obstacles), its body's step under its connectivity disks
    and, with the QoS constraint, shortened until every receiver it affects keeps its
    SINR, given the steps the relays before it chose (Gauss-Seidel). The homogeneous
    mesh's generalists take the same path with their own law."""
    af = st.af
    ai = st.ai
    ev = st.ev
    counters = st.counters
    segs = ar.segs
    sg_start = ar.sg_start
    sg_items = ar.sg_items
    fan = ar.fan
    cand = sc.cand
    disks = sc.disks
    bx = sc.bx
    by = sc.by
    gg_start = sc.gg_start
    gg_items = sc.gg_items
    leaf_start = sc.leaf_start
    leaf_items = sc.leaf_items
    rpx = sc.rpx
    rpy = sc.rpy
    eta = g[G_OBSTACLE]
    kh = g[G_HEADING]
    check = 2 if s.qos == QOS_CONSTRAINT and s.n > s.n_hub else 0
    for b in range(s.n_hub):
        rpx[b] = af[b, X]
        rpy[b] = af[b, Y]
    for b in range(s.n_hub):
        if ai[b, KIND] == GENERALIST:
            if ai[b, MODE] == M_DISABLED or ai[b, MODE] == M_HOLD:
                hold_still(af, b)
                continue
            ux, uy = generalist_law(af, ai, ev, b, s, g, bx, by, gg_start, gg_items)
        else:
            ux, uy = hub_law(af, ai, b, s, g, bx, by, gg_start, gg_items, leaf_start,
                             leaf_items)
        if ai[b, MODE] == M_FOLLOWER:
            counters[C_FOLLOWER] += 1
        avoid = s.relay_avoid or ai[b, BODY] == BICYCLE
        c0 = af[b, CT] if ai[b, BODY] == BICYCLE else 1.0
        s0 = af[b, ST] if ai[b, BODY] == BICYCLE else 0.0
        nc = seg_candidates(af[b, X], af[b, Y], s, sg_start, sg_items, not avoid, cand)
        if avoid:
            ox, oy = obstacle_accel(af[b, X], af[b, Y], c0, s0, s, eta, fan, segs, cand, nc)
            ux += ox
            uy += oy
        nd = hub_disks(af, b, s, bx, by, gg_start, gg_items, leaf_start, leaf_items, disks)
        req2 = required_clearance(af[b, X], af[b, Y], segs, cand, nc, s.clearance)
        if ai[b, BODY] == BICYCLE:
            wx, wy = virtual_velocity(af[b, VX], af[b, VY], ux, uy, s.dt, s.hub_vmax)
            v, gd = bicycle_command(af, ai, b, wx, wy, s.hub_vmax, s, kh)
            af[b, GD] = gd
            f = ground_move(af, b, v, disks, nd, (0.0, 0.0, -1.0, 0.0), segs, cand, nc, req2, s,
                            check, t, st, sc)
            after_move(ai, b, f, v, s, counters)
            af[b, NVX] = wx
            af[b, NVY] = wy
        else:
            moving = move_holonomic(af, b, ux, uy, s, disks, nd, segs, cand, nc, req2)
            if check != 0:
                relay_qos_cut(b, t, s, st, sc, segs, cand, nc, req2)
            if moving and af[b, NX] == af[b, X] and af[b, NY] == af[b, Y]:
                counters[C_STALLED] += 1
            af[b, NVX] = (af[b, NX] - af[b, X]) / s.dt
            af[b, NVY] = (af[b, NY] - af[b, Y]) / s.dt
        rpx[b] = af[b, NX]
        rpy[b] = af[b, NY]

@nb.njit(cache=True, _nrt=False)
def hold_still(af, k):
    """A disabled or holding manipulator's next state: where it is, at rest."""
    af[k, GD] = af[k, GAM]
    af[k, NX] = af[k, X]
    af[k, NY] = af[k, Y]
    af[k, NTH] = af[k, TH]
    af[k, NCT] = af[k, CT]
    af[k, NST] = af[k, ST]
    af[k, NV] = 0.0
    af[k, NVX] = 0.0
    af[k, NVY] = 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def leaf_disk(af, k, i, s, disks):
    """Ground agent k's link disk B(p, R_leaf - eps) about p = x_i + (eps / R)(x_k - x_i)
    (i its relay) into ``disks[0]``."""
    w = s.eps / s.r_leaf
    disks[0, 0] = af[i, X] + w * (af[k, X] - af[i, X])
    disks[0, 1] = af[i, Y] + w * (af[k, Y] - af[i, Y])
    disks[0, 2] = s.r_leaf - s.eps - 0.5 * RADIUS_TOL * s.r_leaf


@nb.njit(cache=True, _nrt=False, inline="always")
def leaf_band(af, ai, k, i, s):
    """The band (bx, by, rin, rout) of Corollary 1 that ground agent k keeps to: a
    search-mode agent inside it; rin = -1 (none) otherwise."""
    rin = s.r_inner + s.eps
    rout = s.r_rest - s.eps
    if ai[k, MODE] == M_SEARCH:
        dx = af[k, X] - af[i, X]
        dy = af[k, Y] - af[i, Y]
        d2 = dx * dx + dy * dy
        if rin * rin <= d2 <= rout * rout:
            return (af[i, X], af[i, Y], rin, rout)
    return (af[i, X], af[i, Y], -1.0, rout)


@nb.njit(cache=True, _nrt=False)
def move_leaves(t, s, g, st, ar, sc):
    """Every ground agent's law (QoS mode counted) and next state: obstacle repulsion,
    the bicycle command, and the step under its link disk (and band) and, with the QoS
    constraint, its predicted SINR given where the relays decided to go."""
    af = st.af
    ai = st.ai
    ev = st.ev
    astreams = st.astreams
    counters = st.counters
    segs = ar.segs
    sg_start = ar.sg_start
    sg_items = ar.sg_items
    fan = ar.fan
    cand = sc.cand
    disks = sc.disks
    eta = g[G_OBSTACLE]
    kh = g[G_HEADING]
    check = 1 if s.qos == QOS_CONSTRAINT else 0
    for k in range(s.n_hub, s.n):
        ux, uy = leaf_law(af, ai, ev, k, s, g, astreams)
        mode = ai[k, MODE]
        if mode == M_QOS:
            counters[C_QOS] += 1
        nc = seg_candidates(af[k, X], af[k, Y], s, sg_start, sg_items, False, cand)
        if mode == M_DISABLED or mode == M_HOLD:
            hold_still(af, k)
            continue
        ox, oy = obstacle_accel(af[k, X], af[k, Y], af[k, CT], af[k, ST], s, eta, fan, segs, cand,
                                nc)
        vmax = s.sensor_vmax if ai[k, KIND] == SENSOR else s.manip_vmax
        wx, wy = virtual_velocity(af[k, VX], af[k, VY], ux + ox, uy + oy, s.dt, vmax)
        v, gd = bicycle_command(af, ai, k, wx, wy, vmax, s, kh)
        af[k, GD] = gd
        i = ai[k, PARENT]
        leaf_disk(af, k, i, s, disks)
        band = leaf_band(af, ai, k, i, s)
        req2 = required_clearance(af[k, X], af[k, Y], segs, cand, nc, s.clearance)
        f = ground_move(af, k, v, disks, 1, band, segs, cand, nc, req2, s, check, t, st, sc)
        after_move(ai, k, f, v, s, counters)
        af[k, NVX] = wx
        af[k, NVY] = wy


@nb.njit(cache=True, _nrt=False, inline="always")
def evader_move(s, st, ar, sc):
    """The evader's next position: its law's direction at its speed, cut short of the
    edges; where it is once captured or when there is none."""
    ev = st.ev
    if not s.evader_on or ev[E_CAPTURED] != 0.0:
        return ev[E_X], ev[E_Y]
    x = ev[E_X]
    y = ev[E_Y]
    ex, ey = evader_law(st.af, st.ai, ev, s)
    norm = math.sqrt(ex * ex + ey * ey)
    if norm == 0.0:
        return x, y
    step = s.evader_speed * s.dt / norm
    tx = x + step * ex
    ty = y + step * ey
    cand = sc.cand
    nc = seg_candidates(x, y, s, ar.sg_start, ar.sg_items, False, cand)
    req2 = required_clearance(x, y, ar.segs, cand, nc, s.clearance)
    sl = line_filter(x, y, tx, ty, ar.segs, cand, nc, req2)
    return x + sl * (tx - x), y + sl * (ty - y)


@nb.njit(cache=True, _nrt=False, inline="always")
def commit(s, st, ex, ey):
    """Make every agent's next state (N* columns) its state, step the steering servos,
    move the evader to (ex, ey)."""
    af = st.af
    ai = st.ai
    for a in range(s.n):
        af[a, PX] = af[a, X]
        af[a, PY] = af[a, Y]
        af[a, X] = af[a, NX]
        af[a, Y] = af[a, NY]
        af[a, VX] = af[a, NVX]
        af[a, VY] = af[a, NVY]
        if ai[a, BODY] == BICYCLE:
            af[a, TH] = af[a, NTH]
            af[a, CT] = af[a, NCT]
            af[a, ST] = af[a, NST]
            af[a, V] = af[a, NV]
            af[a, GAM] = servo(af[a, GAM], af[a, GD], s.servo, s.dt, s.steer_max)
    st.ev[E_X] = ex
    st.ev[E_Y] = ey
