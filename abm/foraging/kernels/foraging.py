"""The central-place foraging run, compiled: robots, server and drone.

Implements the robot state machine of iAnt-Sim (facts 1.3-1.6 for iant13,
2.3-2.5 for cpfa7) with the fixes of DESIGN.md section 2, the server's
pheromone waypoints (facts 1.5, 2.4) and the drone of DESIGN.md section 3.

Random draws: each robot's decisions come from its own stream (``rrng[r]``,
see :mod:`abm.foraging.kernels.decisions`); everything else (goal-step noise, tag
detection, sensor error, departure targets, the server's roulette, the
drone) comes from the world stream ``wrng[0]``, in the order this file takes
them. :mod:`abm.foraging.reference` takes the same draws in the same order.

One tick: the drone moves and looks (if enabled), then robots 0..R-1 act in
order, then the trace is recorded. State layout: :mod:`abm.foraging.kernels.state`.
"""

import math

import numba as nb
import numpy as np

from abm.foraging.kernels.decisions import (
    INFORMED_MEMORY,
    INFORMED_NONE,
    INFORMED_PHEROMONE,
    follow_pheromone,
    lay_pheromone,
    search_giveup,
    site_fidelity,
    travel_giveup,
    turn_angle,
)
from abm.foraging.kernels.layouts import iround
from abm.foraging.kernels.state import (
    C_DELIVERIES,
    C_LOG,
    C_PHEROMONES,
    C_REPORTS_LEFT,
    D_ROBOT,
    D_TAG,
    D_TICK,
    DEPARTING,
    DR_OFFSET,
    DR_SEG,
    DR_X,
    DR_Y,
    F_COS,
    F_HEADING,
    F_SIN,
    L_SOURCE,
    L_TICK,
    L_X,
    L_Y,
    P_DECAYS,
    P_UPDATED,
    P_X,
    P_Y,
    R_CARRY,
    R_DELAY,
    R_FX,
    R_FY,
    R_INFORMED,
    R_MOVES,
    R_NEIGH,
    R_STATE,
    R_TSEARCH,
    R_TX,
    R_TY,
    R_X,
    R_Y,
    RETURNING,
    SEARCHING,
    SOURCE_DRONE,
    SOURCE_ROBOT,
    T_STATE,
    T_X,
    T_Y,
)
from abm.foraging.params import C7_DECAY, CTRL_IANT13, I13_DECAY
from abm.rng import normal, randint, uniform

TWO_PI = 2.0 * math.pi
TURN_DELAY_STEP = math.pi / 4.0 + 0.001  # cpfa7: one idle tick per 45 degrees turned

# Goal-step neighbour order (fixed: the reference walks the same order).
NB_DX = (-1, 0, 1, -1, 1, -1, 0, 1)
NB_DY = (-1, -1, -1, 0, 0, 1, 1, 1)


@nb.njit(cache=True, inline="always")
def wrap_angle(h):
    """h modulo 2 pi, in [0, 2 pi)."""
    return h - TWO_PI * math.floor(h / TWO_PI)


# ------------------------------------------------------------- movement --
@nb.njit(cache=True)
def goal_step(s, rs, r, wrng, gains):
    """Move robot r one cell toward its target (facts 1.3).

    A neighbour that is the target is taken at once; otherwise a neighbour
    that brings the robot closer is drawn with probability proportional to
    the distance it gains. ``gains`` is a float64[8] scratch buffer.
    """
    x = rs[r, R_X]
    y = rs[r, R_Y]
    tx = rs[r, R_TX]
    ty = rs[r, R_TY]
    if x == tx and y == ty:
        return
    if abs(tx - x) <= 1 and abs(ty - y) <= 1:
        rs[r, R_X] = tx
        rs[r, R_Y] = ty
        return
    d0 = math.sqrt(float((tx - x) * (tx - x) + (ty - y) * (ty - y)))
    total = 0.0
    for k in range(8):
        nx = x + NB_DX[k]
        ny = y + NB_DY[k]
        g = 0.0
        # a step with no component toward the target cannot gain: skip its sqrt
        toward = NB_DX[k] * (tx - x) + NB_DY[k] * (ty - y) > 0
        if toward and 0 <= nx < s.width and 0 <= ny < s.height:
            g = d0 - math.sqrt(float((tx - nx) * (tx - nx) + (ty - ny) * (ty - ny)))
            if g < 0.0:
                g = 0.0
        gains[k] = g
        total += g
    u = uniform(wrng, 0) * total
    acc = 0.0
    pick = 0
    for k in range(8):
        if gains[k] > 0.0:
            pick = k
            acc += gains[k]
            if u < acc:
                break
    rs[r, R_X] = x + NB_DX[pick]
    rs[r, R_Y] = y + NB_DY[pick]


@nb.njit(cache=True)
def edge_target(s, wrng):
    """A uniform cell on a uniformly chosen wall (the uninformed departure goal)."""
    side = randint(wrng, 0, 4)
    if side == 0:
        return randint(wrng, 0, s.width), 0
    if side == 1:
        return randint(wrng, 0, s.width), s.height - 1
    if side == 2:
        return 0, randint(wrng, 0, s.height)
    return s.width - 1, randint(wrng, 0, s.height)


@nb.njit(cache=True)
def perturb(s, x, y, ax, bx, ay, by, wrng):
    """A position with distance-scaled Gaussian error (facts 2.5), as a cell.

    SD per axis = max(a d + b, 0) cells, d the cell distance from the nest;
    no draw on an axis whose SD is 0.
    """
    d = math.sqrt(float((x - s.nest_x) ** 2 + (y - s.nest_y) ** 2))
    sx = max(ax * d + bx, 0.0)
    sy = max(ay * d + by, 0.0)
    px = float(x)
    py = float(y)
    if sx > 0.0:
        px = min(max(px + sx * normal(wrng, 0), 0.0), s.width - 1.0)
    if sy > 0.0:
        py = min(max(py + sy * normal(wrng, 0), 0.0), s.height - 1.0)
    return iround(px), iround(py)


# ------------------------------------------------------------ pheromones --
@nb.njit(cache=True)
def add_pheromone(ph, phw, plog, counters, x, y, weight, decays, tick, source):
    """Append a waypoint to the server's list and to the lay log."""
    k = counters[C_PHEROMONES]
    ph[k, P_X] = x
    ph[k, P_Y] = y
    ph[k, P_UPDATED] = tick
    ph[k, P_DECAYS] = decays
    phw[k] = weight
    counters[C_PHEROMONES] = k + 1
    j = counters[C_LOG]
    plog[j, L_TICK] = tick
    plog[j, L_X] = x
    plog[j, L_Y] = y
    plog[j, L_SOURCE] = source
    counters[C_LOG] = j + 1


@nb.njit(cache=True)
def decay_pheromones(s, params, ph, phw, counters, tick):
    """Decay every decaying waypoint to ``tick`` and drop the weak ones.

    iant13: w (1 - decayRate)^dt; cpfa7: w exp(-lambda dt), dt in ticks. The
    list keeps its insertion order.
    """
    keep = 0
    last_dt = -1  # entries read together share dt: compute each factor once
    factor = 1.0
    for k in range(counters[C_PHEROMONES]):
        w = phw[k]
        if ph[k, P_DECAYS]:
            dt = tick - ph[k, P_UPDATED]
            if dt > 0:
                if dt != last_dt:
                    last_dt = dt
                    if s.controller == CTRL_IANT13:
                        factor = (1.0 - params[I13_DECAY]) ** float(dt)
                    else:
                        factor = math.exp(-params[C7_DECAY] * dt)
                w = w * factor
            if w < s.ph_threshold:
                continue
        if keep != k:
            for c in range(ph.shape[1]):
                ph[keep, c] = ph[k, c]
        ph[keep, P_UPDATED] = tick
        phw[keep] = w
        keep += 1
    counters[C_PHEROMONES] = keep


@nb.njit(cache=True)
def select_pheromone(s, params, ph, phw, counters, tick, wrng):
    """Decay the list, then draw one waypoint by roulette; -1 if none is left."""
    decay_pheromones(s, params, ph, phw, counters, tick)
    n = counters[C_PHEROMONES]
    if n == 0:
        return -1
    total = 0.0
    for k in range(n):
        total += phw[k]
    u = uniform(wrng, 0) * total
    acc = 0.0
    for k in range(n):
        acc += phw[k]
        if u < acc:
            return k
    return n - 1


# -------------------------------------------------------------- robots ---
@nb.njit(cache=True, inline="always")
def set_heading(rf, r, h):
    """Set robot r's heading (rad) and cache its cosine and sine."""
    rf[r, F_HEADING] = h
    rf[r, F_COS] = math.cos(h)
    rf[r, F_SIN] = math.sin(h)


@nb.njit(cache=True)
def turn_cpfa(s, params, rs, rf, rrng, r):
    """cpfa7 turn: new heading, post-incremented counter, one idle tick per 45 degrees."""
    d = turn_angle(s.controller, params, rrng, r, rs[r, R_INFORMED], rs[r, R_TSEARCH])
    rs[r, R_TSEARCH] += 1
    set_heading(rf, r, wrap_angle(rf[r, F_HEADING] + d))
    rs[r, R_DELAY] += np.int64(math.floor(abs(d) / TURN_DELAY_STEP)) + 1


@nb.njit(cache=True)
def begin_search(s, params, rs, rf, rrng, r, informed, wrng):
    """Start a correlated random walk at the robot's cell.

    The heading starts pointing away from the nest (a random one at the
    nest). cpfa7 turns at once and pauses for the turn.
    """
    rs[r, R_STATE] = SEARCHING
    rs[r, R_INFORMED] = informed
    rs[r, R_MOVES] = 0
    dx = rs[r, R_X] - s.nest_x
    dy = rs[r, R_Y] - s.nest_y
    if dx == 0 and dy == 0:
        set_heading(rf, r, uniform(wrng, 0) * TWO_PI)
    else:
        set_heading(rf, r, wrap_angle(math.atan2(float(dy), float(dx))))
    if s.controller != CTRL_IANT13:
        turn_cpfa(s, params, rs, rf, rrng, r)


@nb.njit(cache=True)
def search_move(s, rs, rf, r, wrng):
    """One cell along the heading; off the arena, redraw the heading until on it."""
    x = rs[r, R_X]
    y = rs[r, R_Y]
    nx = iround(x + rf[r, F_COS])
    ny = iround(y + rf[r, F_SIN])
    while nx < 0 or ny < 0 or nx >= s.width or ny >= s.height:
        set_heading(rf, r, uniform(wrng, 0) * TWO_PI)
        nx = iround(x + rf[r, F_COS])
        ny = iround(y + rf[r, F_SIN])
    rs[r, R_X] = nx
    rs[r, R_Y] = ny


@nb.njit(cache=True)
def look_ahead(s, rs, rf, r, grid, wrng):
    """Look at the next cell along the heading; pick up a tag seen there.

    On a find: take the tag off the grid, count the tags left in the 3 x 3
    block around it (each seen with p_neighbour), remember the find's
    perturbed position and head home. Returns True on a find.
    """
    lx = iround(rs[r, R_X] + rf[r, F_COS])
    ly = iround(rs[r, R_Y] + rf[r, F_SIN])
    if lx < 0 or ly < 0 or lx >= s.width or ly >= s.height:
        return False
    t = grid[ly, lx]
    if t < 0:
        return False
    if uniform(wrng, 0) >= s.p_tag:
        return False
    grid[ly, lx] = -1
    n = 0
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            cx = lx + dx
            cy = ly + dy
            if 0 <= cx < s.width and 0 <= cy < s.height:
                if grid[cy, cx] >= 0:
                    if uniform(wrng, 0) < s.p_neighbour:
                        n += 1
    rs[r, R_CARRY] = t
    rs[r, R_NEIGH] = n
    fx, fy = perturb(s, lx, ly, s.loc_ax, s.loc_bx, s.loc_ay, s.loc_by, wrng)
    rs[r, R_FX] = fx
    rs[r, R_FY] = fy
    rs[r, R_STATE] = RETURNING
    rs[r, R_TX] = s.nest_x
    rs[r, R_TY] = s.nest_y
    rs[r, R_DELAY] += s.scan_ticks
    return True


@nb.njit(cache=True)
def search_step(s, params, rs, rf, rrng, r, grid, wrng):
    """One step of the correlated random walk, in the rule set's cadence.

    iant13: give up?, turn every ``turn_every`` steps (t pre-incremented on
    informed walks), move, look, then idle ``search_delay - 1`` ticks unless
    a tag was found (then the neighbour scan's pause follows instead).
    cpfa7: give up?, move, turn (pausing for it), look.
    """
    ctrl = s.controller
    if search_giveup(ctrl, params, rrng, r):
        rs[r, R_STATE] = RETURNING
        rs[r, R_TX] = s.nest_x
        rs[r, R_TY] = s.nest_y
        return
    if ctrl == CTRL_IANT13:
        if rs[r, R_MOVES] % s.turn_every == 0:
            inf = rs[r, R_INFORMED]
            if inf != INFORMED_NONE:
                rs[r, R_TSEARCH] += 1
            d = turn_angle(ctrl, params, rrng, r, inf, rs[r, R_TSEARCH])
            set_heading(rf, r, wrap_angle(rf[r, F_HEADING] + d))
        rs[r, R_MOVES] += 1
        search_move(s, rs, rf, r, wrng)
        if not look_ahead(s, rs, rf, r, grid, wrng):
            rs[r, R_DELAY] = s.search_delay - 1
    else:
        search_move(s, rs, rf, r, wrng)
        turn_cpfa(s, params, rs, rf, rrng, r)
        look_ahead(s, rs, rf, r, grid, wrng)


@nb.njit(cache=True)
def go_to(s, rs, r, x, y, informed, wrng):
    """Send robot r out to (x, y) with travel error, informed as given."""
    tx, ty = perturb(s, x, y, s.trv_ax, s.trv_bx, s.trv_ay, s.trv_by, wrng)
    rs[r, R_TX] = tx
    rs[r, R_TY] = ty
    rs[r, R_INFORMED] = informed


@nb.njit(cache=True)
def at_nest(s, params, rs, rrng, r, ph, phw, plog, counters, deliv, tick, wrng):
    """Deliver, talk to the server and choose the next trip (facts 1.4 / 2.3).

    iant13, with a tag: lay?, draw a pheromone, follow it? else site
    fidelity? else a random edge; without a tag: follow any pheromone.
    cpfa7: lay?, fidelity flag, draw a pheromone; fidelity if a tag was
    found and the flag is up, else the pheromone if the flag is down.
    """
    ctrl = s.controller
    has_tag = rs[r, R_CARRY] >= 0
    n = rs[r, R_NEIGH]
    if has_tag:
        k = counters[C_DELIVERIES]
        deliv[k, D_TICK] = tick
        deliv[k, D_ROBOT] = r
        deliv[k, D_TAG] = rs[r, R_CARRY]
        counters[C_DELIVERIES] = k + 1
    fidelity = False
    follow = False
    if ctrl == CTRL_IANT13:
        if has_tag:
            if lay_pheromone(ctrl, params, rrng, r, n):
                add_pheromone(ph, phw, plog, counters, rs[r, R_FX], rs[r, R_FY], 1.0, 1, tick,
                              SOURCE_ROBOT)
            p = select_pheromone(s, params, ph, phw, counters, tick, wrng)
            if p >= 0 and follow_pheromone(ctrl, params, rrng, r, n):
                follow = True
            elif site_fidelity(ctrl, params, rrng, r, n):
                fidelity = True
        else:
            p = select_pheromone(s, params, ph, phw, counters, tick, wrng)
            follow = p >= 0
    else:
        if has_tag and lay_pheromone(ctrl, params, rrng, r, n):
            add_pheromone(ph, phw, plog, counters, rs[r, R_FX], rs[r, R_FY], 1.0, 1, tick,
                          SOURCE_ROBOT)
        flag = site_fidelity(ctrl, params, rrng, r, n)
        p = select_pheromone(s, params, ph, phw, counters, tick, wrng)
        if has_tag and flag:
            fidelity = True
        elif p >= 0 and not flag:
            follow = True
    if follow:
        go_to(s, rs, r, ph[p, P_X], ph[p, P_Y], INFORMED_PHEROMONE, wrng)
    elif fidelity:
        go_to(s, rs, r, rs[r, R_FX], rs[r, R_FY], INFORMED_MEMORY, wrng)
    else:
        ex, ey = edge_target(s, wrng)
        rs[r, R_TX] = ex
        rs[r, R_TY] = ey
        rs[r, R_INFORMED] = INFORMED_NONE
    rs[r, R_CARRY] = -1
    rs[r, R_NEIGH] = -1
    rs[r, R_TSEARCH] = 0
    rs[r, R_STATE] = DEPARTING
    rs[r, R_DELAY] += s.nest_ticks


# --------------------------------------------------------------- drone ---
@nb.njit(cache=True)
def move_drone(s, path, seg_len, dstate):
    """Fly ``drone_speed`` cells along the closed lawnmower loop."""
    nseg = seg_len.shape[0]
    seg = np.int64(dstate[DR_SEG])
    off = dstate[DR_OFFSET] + s.drone_speed
    while off > seg_len[seg]:
        off -= seg_len[seg]
        seg = (seg + 1) % nseg
    dstate[DR_SEG] = seg
    dstate[DR_OFFSET] = off
    frac = off / seg_len[seg]
    dstate[DR_X] = path[seg, 0] + frac * (path[seg + 1, 0] - path[seg, 0])
    dstate[DR_Y] = path[seg, 1] + frac * (path[seg + 1, 1] - path[seg, 1])


@nb.njit(cache=True)
def drone_look(s, dstate, roundels, reports, bstart, bitems, scratch,
               ph, phw, plog, counters, tick, wrng):
    """Detect roundels in the camera disk; lay a waypoint for each detection.

    A roundel at distance r <= Xi is seen with probability exp(-r^2 / 2 phi^2)
    (the paper's Gaussian field, 1 at the centre); the waypoint goes at the
    drone's reported (noisy) position and never decays. Roundels are tried in
    index order; only the buckets near the drone are searched.
    """
    px = dstate[DR_X]
    py = dstate[DR_Y]
    bs = s.bucket_size
    bx = np.int64(math.floor((px + 0.5) / bs))
    by = np.int64(math.floor((py + 0.5) / bs))
    reach = np.int64(math.ceil(s.view_radius / bs))
    m = 0
    for yy in range(max(by - reach, 0), min(by + reach, s.nby - 1) + 1):
        for xx in range(max(bx - reach, 0), min(bx + reach, s.nbx - 1) + 1):
            b = yy * s.nbx + xx
            for j in range(bstart[b], bstart[b + 1]):
                scratch[m] = bitems[j]
                m += 1
    for a in range(1, m):  # insertion sort: candidates are few
        v = scratch[a]
        c = a - 1
        while c >= 0 and scratch[c] > v:
            scratch[c + 1] = scratch[c]
            c -= 1
        scratch[c + 1] = v
    r2max = s.view_radius * s.view_radius
    for a in range(m):
        k = scratch[a]
        if reports[k] >= s.max_reports:
            continue
        dx = roundels[k, 0] - px
        dy = roundels[k, 1] - py
        r2 = dx * dx + dy * dy
        if r2 > r2max:
            continue
        if uniform(wrng, 0) < math.exp(-r2 / (2.0 * s.phi * s.phi)):
            qx = px
            qy = py
            if s.drone_sigma > 0.0:
                qx += s.drone_sigma * normal(wrng, 0)
                qy += s.drone_sigma * normal(wrng, 0)
            wx = min(max(iround(qx), 0), s.width - 1)
            wy = min(max(iround(qy), 0), s.height - 1)
            add_pheromone(ph, phw, plog, counters, wx, wy, s.waypoint_weight, 0, tick,
                          SOURCE_DRONE)
            reports[k] += 1
            counters[C_REPORTS_LEFT] -= 1


# ----------------------------------------------------------------- run ---
@nb.njit(cache=True)
def run_foraging(s, params, rs, rf, rrng, grid, ph, phw, plog, counters, deliv,
                 path, seg_len, dstate, roundels, reports, bstart, bitems, scratch,
                 trace, trace_drone, wrng, gains):
    """Run ``s.ticks`` ticks of the world in place; return the tags delivered.

    Array arguments are the packed state of :mod:`abm.foraging.kernels.state` as
    allocated by :func:`abm.foraging.world.build_world`.
    """
    nrob = rs.shape[0]
    ctrl = s.controller
    for tick in range(s.ticks):
        if s.drone_on:
            move_drone(s, path, seg_len, dstate)
            if counters[C_REPORTS_LEFT] > 0:  # every roundel reported: nothing left to see
                drone_look(s, dstate, roundels, reports, bstart, bitems, scratch,
                           ph, phw, plog, counters, tick, wrng)
        for r in range(nrob):
            if rs[r, R_DELAY] > 0:
                rs[r, R_DELAY] -= 1
                continue
            st = rs[r, R_STATE]
            if st == DEPARTING:
                if travel_giveup(ctrl, params, rrng, r, rs[r, R_INFORMED]):
                    begin_search(s, params, rs, rf, rrng, r, INFORMED_NONE, wrng)
                    continue
                goal_step(s, rs, r, wrng, gains)
                if rs[r, R_X] == rs[r, R_TX] and rs[r, R_Y] == rs[r, R_TY]:
                    begin_search(s, params, rs, rf, rrng, r, rs[r, R_INFORMED], wrng)
            elif st == SEARCHING:
                search_step(s, params, rs, rf, rrng, r, grid, wrng)
            else:
                goal_step(s, rs, r, wrng, gains)
                if rs[r, R_X] == s.nest_x and rs[r, R_Y] == s.nest_y:
                    at_nest(s, params, rs, rrng, r, ph, phw, plog, counters, deliv, tick, wrng)
        if s.record_trace:
            for r in range(nrob):
                trace[tick, r, T_X] = rs[r, R_X]
                trace[tick, r, T_Y] = rs[r, R_Y]
                trace[tick, r, T_STATE] = rs[r, R_STATE]
            trace_drone[tick, 0] = dstate[DR_X]
            trace_drone[tick, 1] = dstate[DR_Y]
    return counters[C_DELIVERIES]
