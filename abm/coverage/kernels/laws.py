"""Control laws of the coverage world inside numba (paper section 3.1): each
agent's mode and planar law u (m/s^2) from the state at time t, and the
bicycle command that tracks it.

* Relays (:func:`hub_law`): follower mode toward the farthest own agent in
  (R_eps, R_leaf) (eq. purc, with damping), else the Gabriel spring-mass law
  (eq. spring).
* Ground agents (:func:`leaf_law`): QoS return, pursuit (eq. purs),
  manipulation (eq. manipulate), spring out of B(x_i, R_s) (eq. sensd) or a
  random search in the band of Corollary 1.
* The homogeneous team's generalists (:func:`generalist_law`): pursuit, then
  manipulation, else the spring-mass law of the mesh.
* The evader (:func:`evader_law`): flee the nearest sensor (or generalist),
  chase the nearest manipulator, else circle D.
"""

import math

import numba as nb

from heteroswarm.abm.coverage.gains import (
    G_ATTRACTION,
    G_FOLLOWER,
    G_MANIP,
    G_PURSUIT,
    G_RELAY_DAMPING,
    G_RELAY_SPRING,
    G_SEARCH_STEP,
    G_SEARCH_TURN,
    G_SENSOR_DAMPING,
    G_SENSOR_SPRING,
)
from heteroswarm.abm.coverage.kernels.dynamics import planar_to_bicycle, spring_accel
from heteroswarm.abm.coverage.kernels.geometry import wrap_angle
from heteroswarm.abm.coverage.kernels.sensing import NEAR_HALF, OUTSIDE, in_sector
from heteroswarm.abm.coverage.kernels.state import (
    CT,
    E_MODE,
    E_X,
    E_Y,
    GENERALIST,
    GOAL_SET,
    GOAL_TIMER,
    GOX,
    GOY,
    KIND,
    M_CHASE,
    M_DISABLED,
    M_FLEE,
    M_FOLLOWER,
    M_HOLD,
    M_MANIPULATE,
    M_ORBIT,
    M_PURSUIT,
    M_QOS,
    M_SEARCH,
    M_SPRING,
    M_SPRING_MASS,
    MANIPULATOR,
    MODE,
    PARENT,
    PSI,
    QOS_CONSTRAINT,
    QOS_NONE,
    REVERSE,
    REVERSE_SPEED,
    SEEN_D,
    SENSOR,
    SINR,
    ST,
    TH,
    TRACK,
    VX,
    VY,
    X,
    Y,
)
from heteroswarm.abm.rng import normal, uniform

#: a search goal closer than this (m) counts as reached
SEARCH_TOL = 1.0


@nb.njit(cache=True, _nrt=False)
def nearer_other(af, i, x, y, n_hub):
    """Whether some relay other than i is strictly nearer (x, y) than relay i."""
    di = (x - af[i, X]) ** 2 + (y - af[i, Y]) ** 2
    for j in range(n_hub):
        if j != i and (x - af[j, X]) ** 2 + (y - af[j, Y]) ** 2 < di:
            return True
    return False


@nb.njit(cache=True, _nrt=False)
def new_search_goal(af, ai, k, i, s, g, astreams):
    """Next goal of a search: a step of length l ~ U[0.5, 1.5] * search_step along the
    search heading turned by N(0, turn_sd^2); a goal outside the band [R_s + eps,
    R_eps - eps] about the relay is reflected radially back into it (a clamp would put
    it on the edge beside the agent, which then crawls along the edge); a goal nearer
    another relay is mirrored through the relay; stored as an offset from the relay."""
    length = g[G_SEARCH_STEP] * (0.5 + uniform(astreams, k))
    psi = af[k, PSI] + g[G_SEARCH_TURN] * normal(astreams, k)
    ox = af[k, X] + length * math.cos(psi) - af[i, X]
    oy = af[k, Y] + length * math.sin(psi) - af[i, Y]
    lo = s.r_inner + s.eps
    hi = s.r_rest - s.eps
    r = math.sqrt(ox * ox + oy * oy)
    if r < lo or r > hi:
        rc = 2.0 * hi - r if r > hi else 2.0 * lo - r
        rc = min(max(rc, lo), hi)
        if r > 0.0:
            ox *= rc / r
            oy *= rc / r
        else:
            ox = rc * math.cos(psi)
            oy = rc * math.sin(psi)
        psi = math.atan2(af[i, Y] + oy - af[k, Y], af[i, X] + ox - af[k, X])
    if nearer_other(af, i, af[i, X] + ox, af[i, Y] + oy, s.n_hub):
        # a goal in another relay's region is mirrored through the relay into its own
        # (the paper assigns each agent to its nearest relay: keep it nearest)
        ox = -ox
        oy = -oy
        psi = math.atan2(af[i, Y] + oy - af[k, Y], af[i, X] + ox - af[k, X])
    af[k, PSI] = psi
    af[k, GOX] = ox
    af[k, GOY] = oy
    ai[k, GOAL_SET] = 1
    ai[k, GOAL_TIMER] = int(math.ceil(3.0 * length / (s.sensor_vmax * s.dt)))


@nb.njit(cache=True, _nrt=False, inline="always")
def search_law(af, ai, k, i, s, g, astreams):
    """The search law: a spring toward the current goal, drawing a new one when there
    is none, it is reached or its timer ran out (m/s^2, undamped)."""
    x = af[k, X]
    y = af[k, Y]
    need = ai[k, GOAL_SET] == 0 or ai[k, GOAL_TIMER] <= 0
    if not need:
        gx = af[i, X] + af[k, GOX] - x
        gy = af[i, Y] + af[k, GOY] - y
        need = gx * gx + gy * gy < SEARCH_TOL * SEARCH_TOL
    if need:
        new_search_goal(af, ai, k, i, s, g, astreams)
    ai[k, GOAL_TIMER] -= 1
    ks = g[G_SENSOR_SPRING]
    return ks * (af[i, X] + af[k, GOX] - x), ks * (af[i, Y] + af[k, GOY] - y)


@nb.njit(cache=True, _nrt=False, inline="always")
def pursuit_law(af, ev, k, s, g):
    """Eq. (purs): sensor k closes on the evader, aiming its field of view's centroid at
    it while it is in the far half, its own position when near or out of view."""
    x = af[k, X]
    y = af[k, Y]
    where = in_sector(ev[E_X], ev[E_Y], x, y, af[k, CT], af[k, ST], s.view_cos, s.view_min,
                      s.view_range)
    ap = g[G_PURSUIT]
    if where == NEAR_HALF or where == OUTSIDE:
        return ap * (ev[E_X] - x), ap * (ev[E_Y] - y)
    mid = 0.5 * (s.view_min + s.view_range)
    return ap * (ev[E_X] - (x + mid * af[k, CT])), ap * (ev[E_Y] - (y + mid * af[k, ST]))


@nb.njit(cache=True, _nrt=False, inline="always")
def manipulation_law(af, k, s, g):
    """Eq. (manipulate): manipulator k takes its end effector (reach ahead) to D."""
    am = g[G_MANIP]
    return (am * (s.target_x - (af[k, X] + s.reach * af[k, CT])),
            am * (s.target_y - (af[k, Y] + s.reach * af[k, ST])))


@nb.njit(cache=True, _nrt=False)
def out_of_interference(af, k, i, s, ks):
    """The restoring push of the QoS constraint on receiver k: a spring out of the disk
    B(x_j, R_s + 2 eps) of every relay j other than its own i that it lies in, with
    stiffness ks (m/s^2): outside every such disk it hears no interference at all."""
    ux = 0.0
    uy = 0.0
    r0 = s.r_s + 2.0 * s.eps
    for j in range(s.n_hub):
        if j == i:
            continue
        dx = af[k, X] - af[j, X]
        dy = af[k, Y] - af[j, Y]
        d2 = dx * dx + dy * dy
        if 0.0 < d2 < r0 * r0:
            d = math.sqrt(d2)
            f = ks * (r0 - d) / d
            ux += f * dx
            uy += f * dy
    return ux, uy


@nb.njit(cache=True, _nrt=False, inline="always")
def leaf_law(af, ai, ev, k, s, g, astreams):
    """Mode and planar law u (m/s^2) of ground agent k (eqs. sensd, mand, purs,
    manipulate; search and QoS as documented). The spring, search and QoS laws are
    damped by -delta_k v; pursuit and manipulation are not (as in the paper). A
    receiver below T (with a QoS rule) drives toward its relay until it is back above
    ``qos_exit_db``."""
    i = ai[k, PARENT]
    mode = ai[k, MODE]
    if mode == M_DISABLED or mode == M_HOLD:
        return 0.0, 0.0
    kind = ai[k, KIND]
    x = af[k, X]
    y = af[k, Y]
    dxr = af[i, X] - x
    dyr = af[i, Y] - y
    d = math.sqrt(dxr * dxr + dyr * dyr)
    ks = g[G_SENSOR_SPRING]
    ds = g[G_SENSOR_DAMPING]
    vx = af[k, VX]
    vy = af[k, VY]
    if s.qos != QOS_NONE and (af[k, SINR] < s.threshold_db
                              or (mode == M_QOS and af[k, SINR] < s.qos_exit_db)):
        mode = M_QOS
        ux = ks * dxr
        uy = ks * dyr
        if s.qos == QOS_CONSTRAINT:
            ox, oy = out_of_interference(af, k, i, s, ks)
            ux += ox
            uy += oy
    elif kind == SENSOR and ai[k, TRACK] == 1:
        mode = M_PURSUIT
        ux, uy = pursuit_law(af, ev, k, s, g)
    elif kind == MANIPULATOR and ai[k, TRACK] == 1:
        mode = M_MANIPULATE
        ux, uy = manipulation_law(af, k, s, g)
    elif d <= s.r_inner:
        mode = M_SPRING
        # rest length R_s + 2 eps: the spring delivers the agent inside Corollary 1's band
        # (an overdamped spring with rest length R_s never leaves B(x_i, R_s))
        if d > 0.0:
            f = ks * (d - (s.r_inner + 2.0 * s.eps)) / d
            ux = f * dxr
            uy = f * dyr
        else:
            ux = ks * s.r_inner * af[k, CT]
            uy = ks * s.r_inner * af[k, ST]
    else:
        mode = M_SEARCH
        ux, uy = search_law(af, ai, k, i, s, g, astreams)
    if mode != M_SEARCH:
        ai[k, GOAL_SET] = 0
    ai[k, MODE] = mode
    if mode == M_PURSUIT or mode == M_MANIPULATE:
        # eqs. (purs) and (manipulate) carry no damping: the agent closes at its speed cap
        return ux, uy
    return ux - ds * vx, uy - ds * vy


@nb.njit(cache=True, _nrt=False, inline="always")
def hub_law(af, ai, b, s, g, bx, by, gg_start, gg_items, leaf_start, leaf_items):
    """Mode and law u (m/s^2) of relay b: follower mode toward its farthest agent in
    (R_eps, R_leaf) (eq. purc, with damping), else eq. (spring)."""
    far = -1
    dfar = 0.0
    for e in range(leaf_start[b], leaf_start[b + 1]):
        k = leaf_items[e]
        dx = af[k, X] - af[b, X]
        dy = af[k, Y] - af[b, Y]
        d = math.sqrt(dx * dx + dy * dy)
        if s.r_rest < d < s.r_leaf and d > dfar:
            far = k
            dfar = d
    delta = g[G_RELAY_DAMPING]
    if far >= 0:
        ai[b, MODE] = M_FOLLOWER
        a = g[G_FOLLOWER]
        return (a * (af[far, X] - af[b, X]) - delta * af[b, VX],
                a * (af[far, Y] - af[b, Y]) - delta * af[b, VY])
    ai[b, MODE] = M_SPRING_MASS
    # spring_accel reads velocities of the backbone arrays: only node b's is used
    ax, ay = spring_accel(b, bx, by, af[:, VX], af[:, VY], gg_start, gg_items, s.n_hub,
                          g[G_RELAY_SPRING], delta, g[G_ATTRACTION], s.centre_x, s.centre_y,
                          s.r_rest)
    return ax, ay


@nb.njit(cache=True, _nrt=False, inline="always")
def virtual_velocity(vx, vy, ux, uy, dt, vmax):
    """The planar law's point mass: w = v + u dt, at most vmax (m/s). A bicycle tracks
    this velocity; it is the v of the damping terms."""
    wx = vx + ux * dt
    wy = vy + uy * dt
    sp = math.sqrt(wx * wx + wy * wy)
    if sp > vmax:
        wx *= vmax / sp
        wy *= vmax / sp
    return wx, wy


@nb.njit(cache=True, _nrt=False, inline="always")
def bicycle_command(af, ai, a, wx, wy, vmax, s, kh):
    """(v, gamma_d) of bicycle a tracking the planar velocity w: the map of
    :func:`planar_to_bicycle`, or, during a reversing manoeuvre, back up at
    REVERSE_SPEED * vmax on the lock that turns the nose toward w."""
    if ai[a, REVERSE] > 0:
        ai[a, REVERSE] -= 1
        err = wrap_angle(math.atan2(wy, wx) - af[a, TH])
        return -REVERSE_SPEED * vmax, (-s.steer_max if err > 0.0 else s.steer_max)
    return planar_to_bicycle(wx, wy, af[a, TH], vmax, s.wheelbase, kh, s.steer_max)


@nb.njit(cache=True, _nrt=False)
def evader_law(af, ai, ev, s):
    """The evader's mode and heading direction (ex, ey) (not normalised): flee the
    nearest sensor, else chase the nearest manipulator, within its sensing radius,
    else circle D; back toward D beyond the leash."""
    x = ev[E_X]
    y = ev[E_Y]
    best_s = -1
    ds2 = s.sense_r * s.sense_r
    best_m = -1
    dm2 = s.sense_r * s.sense_r
    for k in range(0 if s.mesh else s.n_hub, s.n):
        dx = af[k, X] - x
        dy = af[k, Y] - y
        d2 = dx * dx + dy * dy
        if ai[k, KIND] == SENSOR:
            if d2 <= ds2:
                best_s = k
                ds2 = d2
        elif ai[k, KIND] == GENERALIST:
            # a generalist carries a sensor's camera: the evader flees it
            if d2 <= ds2:
                best_s = k
                ds2 = d2
        elif ai[k, KIND] == MANIPULATOR and ai[k, MODE] != M_DISABLED:
            if d2 <= dm2:
                best_m = k
                dm2 = d2
    rx = x - s.target_x
    ry = y - s.target_y
    r = math.sqrt(rx * rx + ry * ry)
    if r > s.leash:
        ev[E_MODE] = M_ORBIT
        ex = -rx
        ey = -ry
    elif best_s >= 0:
        ev[E_MODE] = M_FLEE
        ex = x - af[best_s, X]
        ey = y - af[best_s, Y]
    elif best_m >= 0:
        ev[E_MODE] = M_CHASE
        ex = af[best_m, X] - x
        ey = af[best_m, Y] - y
    else:
        ev[E_MODE] = M_ORBIT
        if r > 0.0:
            # counter-clockwise tangent plus a radial pull to the orbit
            c = (s.orbit_r - r) / s.orbit_r
            ex = -ry / r + c * rx / r
            ey = rx / r + c * ry / r
        else:
            ex = 1.0
            ey = 0.0
    return ex, ey


@nb.njit(cache=True, _nrt=False)
def generalist_law(af, ai, ev, b, s, g, bx, by, gg_start, gg_items):
    """Mode and law u (m/s^2) of generalist b, a node of the homogeneous mesh: the
    sensors' pursuit law while it tracks the evader, the manipulators' law once it has
    seen D, else eq. (spring) over its Gabriel neighbours in the mesh."""
    if ai[b, TRACK] == 1:
        ai[b, MODE] = M_PURSUIT
        return pursuit_law(af, ev, b, s, g)
    if ai[b, SEEN_D] == 1:
        ai[b, MODE] = M_MANIPULATE
        return manipulation_law(af, b, s, g)
    ai[b, MODE] = M_SPRING_MASS
    return spring_accel(b, bx, by, af[:, VX], af[:, VY], gg_start, gg_items, s.n_hub,
                        g[G_RELAY_SPRING], g[G_RELAY_DAMPING], g[G_ATTRACTION], s.centre_x,
                        s.centre_y, s.r_rest)
