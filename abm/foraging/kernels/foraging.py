"""The central-place foraging run, compiled: robots, server and drone.

Implements the robot state machine of iAnt-Sim (facts 1.3-1.6 for iant13,
2.3-2.5 for cpfa7) with the fixes of DESIGN.md section 2, the server's
pheromone waypoints (facts 1.5, 2.4), the drone of DESIGN.md section 3 and
the clock and arena of the Feb 2013 robots (facts 1.9) where a config asks
for them (a circular fence, travel give-up checks at an interval of driving
time, turning passes, re-localisation, a nest radius). The pieces live in
:mod:`~.motion`, :mod:`~.search`, :mod:`~.nest`, :mod:`~.pheromones` and
:mod:`~.drone`; this module runs them.

Time: every action returns the time it took in fixed-point ticks
(``FP_ONE``): travelling one cell ``cell_cost``, a search step
``step_cost`` plus its turn, a decision that does not move the robot (a
give-up, the start of a search) one tick, and the pauses of the neighbour
scan and the nest visit. Each tick a robot acts until its actions have used
the tick; what they used beyond it is carried (``R_DELAY``) and idles the
robot in the ticks that follow. With every cost a whole number of ticks this
is iAnt-Sim's integer delay.

Random draws: each robot's decisions come from its own stream (``rng[r]``,
see :mod:`heteroswarm.abm.foraging.kernels.decisions`); everything else (goal-step noise, tag
detection, sensor error, departure targets, re-localisation, the server's
roulette, the drone) comes from the world stream ``wrng[0]``, in the order
the kernels take them. :mod:`heteroswarm.abm.foraging.reference` takes the same draws in
the same order.

One tick (:func:`step`): the drone moves (and looks, every
``drone_look_every`` ticks) if enabled, then robots 0..R-1 act in order, then
the trace is recorded. :func:`run_foraging` runs the ticks left. State
layout: :mod:`heteroswarm.abm.foraging.kernels.state`.
"""

import math

import numpy as np

from heteroswarm.abm.foraging.kernels.bodies import avoid, move_to, step_ahead
from heteroswarm.abm.foraging.kernels.decisions import INFORMED_NONE, travel_giveup
from heteroswarm.abm.foraging.kernels.drone import drone_look, move_drone
from heteroswarm.abm.foraging.kernels.jit import kernel
from heteroswarm.abm.foraging.kernels.motion import edge_target, goal_step
from heteroswarm.abm.foraging.kernels.nest import at_nest
from heteroswarm.abm.foraging.kernels.search import begin_search, search_step
from heteroswarm.abm.foraging.kernels.state import (
    AT_NEST,
    AVOID_IANT,
    C_DELIVERIES,
    C_REPORTS_LEFT,
    C_TICK,
    DEPARTING,
    DR_X,
    DR_Y,
    FP_ONE,
    R_AVOID,
    R_CARRY,
    R_CHECK,
    R_DELAY,
    R_INFORMED,
    R_STATE,
    R_TX,
    R_TY,
    R_X,
    R_Y,
    RETURNING,
    SCANNING,
    SEARCHING,
    T_CARRY,
    T_STATE,
    T_X,
    T_Y,
    Walk,
)
from heteroswarm.abm.foraging.params import CTRL_IANT13


@kernel
def travel_checks(s, params, rb, r):
    """The give-up checks that driving one cell brings due, one per ``check_cost``
    of driving time (the remainder is carried in R_CHECK): True at the first that
    stops the robot."""
    ints = rb.ints
    acc = ints[r, R_CHECK] + s.cell_cost
    gave_up = False
    while acc >= s.check_cost:
        acc -= s.check_cost
        if travel_giveup(s.controller, params, rb.rng, r, ints[r, R_INFORMED]):
            gave_up = True
            break
    ints[r, R_CHECK] = acc
    return gave_up


@kernel(inline="always")
def travel_avoid(s, rb, bd, sc, r):
    """A travelling robot's avoidance (it has a body): -1 if it makes its goal step,
    else the time of what it does instead: a cell of the iAnt's drive after turning
    away, or the turn away (and the foot-bot's step)."""
    ints = rb.ints
    if ints[r, R_AVOID] > 0:  # the iAnt drives on along its heading
        ints[r, R_AVOID] -= 1
        if not step_ahead(s, rb, bd, r):
            ints[r, R_AVOID] = 0
        return s.cell_cost
    dx = ints[r, R_TX] - ints[r, R_X]
    dy = ints[r, R_TY] - ints[r, R_Y]
    if dx == 0 and dy == 0:
        return np.int64(-1)
    c = avoid(s, rb, bd, r, math.atan2(float(dy), float(dx)), sc)
    if c < 0 or s.avoid == AVOID_IANT:
        return c
    return c + s.cell_cost


@kernel(inline="always")
def travel(s, st, r):
    """One goal step toward the target, through the avoidance of robots with bodies;
    returns its time."""
    ints = st.robots.ints
    if s.bodies:
        c = travel_avoid(s, st.robots, st.bodies, st.scratch, r)
        if c >= 0:
            return c
    x, y = goal_step(ints[r, R_X], ints[r, R_Y], ints[r, R_TX], ints[r, R_TY], s.width,
                     s.height, st.wrng, st.scratch.gains)
    move_to(s, ints, st.bodies, r, x, y)
    return s.cell_cost


@kernel(inline="always")
def depart(s, params, st, r, tick):
    """One action of a departing robot; returns its time. cpfa7 starts its search on
    the action after it arrives (HEAD), iant13 in the one it arrives (S13b); a
    give-up starts an uninformed search where the robot stands (one tick, and
    cpfa7's first turn)."""
    rb = st.robots
    ints = rb.ints
    ctrl = s.controller
    tx = ints[r, R_TX]
    ty = ints[r, R_TY]
    if ctrl != CTRL_IANT13 and ints[r, R_X] == tx and ints[r, R_Y] == ty:
        return FP_ONE + begin_search(s, params, st, r, ints[r, R_INFORMED], tick)
    if s.check_cost == s.cell_cost:  # one check per cell (iAnt-Sim)
        gave_up = travel_giveup(ctrl, params, rb.rng, r, ints[r, R_INFORMED])
    else:
        gave_up = travel_checks(s, params, rb, r)
    if gave_up:
        return FP_ONE + begin_search(s, params, st, r, INFORMED_NONE, tick)
    used = travel(s, st, r)
    if ctrl == CTRL_IANT13 and ints[r, R_X] == tx and ints[r, R_Y] == ty:
        used += begin_search(s, params, st, r, ints[r, R_INFORMED], tick)
    return used


@kernel(inline="always")
def come_home(s, params, st, r, tick):
    """One action of a returning robot: one cell home, or none if already home (one
    tick); at home, the nest visit. Returns its time."""
    ints = st.robots.ints
    used = np.int64(FP_ONE)
    dx = ints[r, R_X] - s.nest_x
    dy = ints[r, R_Y] - s.nest_y
    if dx * dx + dy * dy > s.nest_r2:
        used = travel(s, st, r)
        dx = ints[r, R_X] - s.nest_x
        dy = ints[r, R_Y] - s.nest_y
        if dx * dx + dy * dy > s.nest_r2:
            return used
    return used + at_nest(s, params, st.robots, st.tags, st.server, r, tick, st.wrng)


@kernel(inline="always")
def act(s, params, st, r, tick):
    """Robot r's share of one tick: idle out time already used, else act until the
    tick is used and carry the excess (R_DELAY). A pause state (AT_NEST,
    SCANNING) ends at the robot's next action."""
    ints = st.robots.ints
    used = ints[r, R_DELAY]
    if used >= FP_ONE:
        ints[r, R_DELAY] = used - FP_ONE
        return
    while used < FP_ONE:
        state = ints[r, R_STATE]
        if state == AT_NEST:
            state = DEPARTING
            ints[r, R_STATE] = DEPARTING
        elif state == SCANNING:
            state = RETURNING
            ints[r, R_STATE] = RETURNING
        if state == DEPARTING:
            used += depart(s, params, st, r, tick)
        elif state == SEARCHING:
            used += search_step(s, params, Walk(st.robots, st.tags, st.bodies, st.scratch,
                                                st.wrng), r, tick)
        else:
            used += come_home(s, params, st, r, tick)
    ints[r, R_DELAY] = used - FP_ONE


@kernel(inline="always")
def record(st, tick):
    """Write every robot's cell, state and carried tag, and the drone's position, to
    the trace's row ``tick``."""
    ints, tr = st.robots.ints, st.trace.robots
    for r in range(ints.shape[0]):
        tr[tick, r, T_X] = ints[r, R_X]
        tr[tick, r, T_Y] = ints[r, R_Y]
        tr[tick, r, T_STATE] = ints[r, R_STATE]
        tr[tick, r, T_CARRY] = ints[r, R_CARRY]
    st.trace.drone[tick, 0] = st.drone.state[DR_X]
    st.trace.drone[tick, 1] = st.drone.state[DR_Y]


@kernel(inline="always")
def step(s, params, st):
    """Run one tick (the next, ``counters[C_TICK]``) of the world in place; return the
    tags delivered so far. A test can drive a run tick by tick with it."""
    counters = st.server.counters
    tick = counters[C_TICK]
    if s.drone_on:
        move_drone(s, st.drone)
        # every roundel reported: nothing left to see
        if counters[C_REPORTS_LEFT] > 0 and tick % s.drone_look_every == 0:
            drone_look(s, st.drone, st.server, st.scratch.ids, tick, st.wrng)
    for r in range(st.robots.ints.shape[0]):
        act(s, params, st, r, tick)
    if s.record_trace:
        record(st, tick)
    counters[C_TICK] = tick + 1
    return counters[C_DELIVERIES]


@kernel
def first_targets(s, ints, wrng):
    """Send every robot, robot by robot, to a random edge cell (facts 1.4, step 1):
    the departures of a world before its first tick."""
    for r in range(ints.shape[0]):
        x, y = edge_target(s, wrng)
        ints[r, R_TX] = x
        ints[r, R_TY] = y


@kernel
def run_foraging(s, params, st):
    """Run the world's ticks left (to ``s.ticks``) in place; return the tags
    delivered.

    ``st`` is the :class:`~heteroswarm.abm.foraging.kernels.state.State` that
    :func:`heteroswarm.abm.foraging.world.build_world` allocates.
    """
    while st.server.counters[C_TICK] < s.ticks:
        step(s, params, st)
    return st.server.counters[C_DELIVERIES]
