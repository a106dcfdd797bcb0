"""Robots with bodies (``robots.body_radius_m > 0``): discs that never overlap,
found through buckets, and the two avoidance behaviours.

* **footbot** (CPFA-ARGoS, BCLab-UNM/CPFA-ARGoS at 18fc0d9,
  ``source/Base/BaseController.cpp`` ``CollisionDetection`` lines 297-323 and
  ``GetCollisionVector`` lines 325-339): the foot-bot's ring of 24 proximity
  sensors (ARGoS's foot-bot: on the body's rim from 7.5 degrees in steps of 15,
  each a ray of 0.1 m reading 1 closer than 0.0099 m, else 0.0100527 /
  (d + 0.000163144)); the collision vector is the mean of the readings as
  vectors at their sensors' angles. When its angle lies within
  GoStraightAngleRange, [-37.5, 37.5] degrees, the robot stops, turns 37.5
  degrees plus the angle away from it (left for an angle <= 0, right above)
  and moves one search step forward. The check runs at every control step, so
  a robot that still has something ahead after its turn turns again before it
  steps (here: until nothing is ahead, ten turns at most).
* **iant** (the Feb 2013 iAnt, BCLab-UNM/iAnt-Arduino at 558d1c0,
  ``Libraries/Ant/Ant.cpp``): an ultrasound ahead, ``robotRadius`` = 10.5 cm
  in front of the centre, modelled as a ray along the heading.
  ``collisionAvoidance`` (lines 159-201): while driving, something within
  ``collisionDistance`` = 30 cm makes the robot rotate right until nothing is
  within 60 cm (here in steps of 1 degree), wait 500 ms and drive 30 cm, then
  drive on to its goal; ``randomWalk`` (lines 566-567) takes a search step only
  when nothing is within 30 cm.

Whatever the behaviour, a move that would bring a robot's centre closer than
two radii to another's is not made: the robot slides along the other body
instead, to the free neighbour cell nearest in direction (within 90 degrees),
or stays where it is (the physics engine's contact). Positions are cell
centres.
"""

import math

import numpy as np

from heteroswarm.abm.foraging.kernels.buckets import bucket_axis
from heteroswarm.abm.foraging.kernels.jit import kernel
from heteroswarm.abm.foraging.kernels.layouts import iround
from heteroswarm.abm.foraging.kernels.motion import (
    NB_DX,
    NB_DY,
    set_heading,
    signed_angle,
    turn_cost,
    wrap_angle,
)
from heteroswarm.abm.foraging.kernels.state import (
    AVOID_FOOTBOT,
    F_COS,
    F_HEADING,
    F_MEMO_IN,
    F_MEMO_OUT,
    F_SIN,
    R_AVOID,
    R_MEMO_COST,
    R_MEMO_SEEN,
    R_MEMO_STEP,
    R_MEMO_X,
    R_MEMO_Y,
    R_X,
    R_Y,
)

#: The foot-bot's proximity ring: 24 sensors from 7.5 degrees in steps of 15 (ARGoS's
#: PROXIMITY_SENSOR_RING_START_ANGLE = pi / 24).
FOOTBOT_SENSORS = 24
FOOTBOT_START = math.pi / 24.0
FOOTBOT_STEP = 2.0 * math.pi / 24.0
#: Each sensor's direction in the robot's frame.
FOOTBOT_COS = tuple(math.cos(FOOTBOT_START + k * FOOTBOT_STEP) for k in range(FOOTBOT_SENSORS))
FOOTBOT_SIN = tuple(math.sin(FOOTBOT_START + k * FOOTBOT_STEP) for k in range(FOOTBOT_SENSORS))
#: The same as arrays: indexed by a variable, they were measured faster than the tuples.
RING_COS = np.array(FOOTBOT_COS)
RING_SIN = np.array(FOOTBOT_SIN)
#: Added to a body's fan (rad): far above the rounding of the bearing and the ray's
#: arithmetic, so a ray the float test would count is never left out.
FAN_MARGIN = 1e-7
#: GoStraightAngleRangeInDegrees = [-37.5, 37.5] (BaseController.cpp:34).
GO_STRAIGHT_DEG = 37.5
#: Turns away in a row before a foot-bot boxed in on every side gives up for this action
#: (each turns 37.5 degrees or more: ten exceed a full turn).
FOOTBOT_TURNS = 10
#: The compass point (0 east, counter-clockwise, in eighths of a turn) of each offset
#: (dx, dy), indexed (dy + 1) * 3 + dx + 1 (the centre, -1, is never asked for).
COMPASS = (5, 6, 7, 4, -1, 0, 3, 2, 1)
#: How far (cells) a move takes a centre at most, a diagonal cell, with a margin far
#: above rounding: two radii plus this bounds what a move can touch (move_body).
MOVE_REACH_CELLS = math.sqrt(2.0) + 1e-9
#: The iAnt's turn while something is within 60 cm, per check.
IANT_TURN_STEP = math.pi / 180.0


@kernel(inline="always")
def robot_bucket(s, x, y):
    """The robot bucket of cell (x, y)."""
    return (bucket_axis(float(y), s.robot_bucket, s.rnby) * s.rnbx
            + bucket_axis(float(x), s.robot_bucket, s.rnbx))


@kernel
def link(bd, r, b):
    """Put robot r first in bucket b."""
    h = bd.head[b]
    bd.next[r] = h
    bd.prev[r] = -1
    if h >= 0:
        bd.prev[h] = r
    bd.head[b] = r
    bd.bucket[r] = b


@kernel
def unlink(bd, r):
    """Take robot r out of its bucket."""
    p = bd.prev[r]
    n = bd.next[r]
    if p >= 0:
        bd.next[p] = n
    else:
        bd.head[bd.bucket[r]] = n
    if n >= 0:
        bd.prev[n] = p


@kernel
def place_bodies(s, ints, bd):
    """Bucket every robot where it stands (at the start of a run)."""
    bd.head[:] = -1
    for r in range(ints.shape[0]):
        link(bd, r, robot_bucket(s, ints[r, R_X], ints[r, R_Y]))


@kernel(inline="always")
def blocked(s, ints, near, m, x, y):
    """Would a centre at cell (x, y) come closer than two radii to one of the robots
    ``near[:m]``?"""
    for a in range(m):
        j = near[a]
        dx = x - ints[j, R_X]
        dy = y - ints[j, R_Y]
        if dx * dx + dy * dy < s.body_d2:
            return True
    return False


@kernel
def relink(s, bd, r, x, y):
    """Keep robot r's bucket right for its new cell (x, y)."""
    b = robot_bucket(s, x, y)
    if b != bd.bucket[r]:
        unlink(bd, r)
        link(bd, r, b)


@kernel
def slide(s, ints, bd, r, x, y, m):
    """Robot r, kept from the neighbouring cell (x, y) by another body, slides along it
    instead: to the first free cell among the neighbours 45 degrees from (x, y),
    then those 90 degrees from it (each pair in neighbour order); True if it found
    one. ``bd.near[:m]``: the robots its move could touch (:func:`move_body`)."""
    x0 = ints[r, R_X]
    y0 = ints[r, R_Y]
    want = COMPASS[(y - y0 + 1) * 3 + (x - x0 + 1)]
    for sep in range(1, 3):
        for k in range(8):
            c = COMPASS[(NB_DY[k] + 1) * 3 + NB_DX[k] + 1]
            if (c - want) % 8 != sep and (want - c) % 8 != sep:
                continue
            nx = x0 + NB_DX[k]
            ny = y0 + NB_DY[k]
            if nx < 0 or ny < 0 or nx >= s.width or ny >= s.height:
                continue
            if not blocked(s, ints, bd.near, m, nx, ny):
                relink(s, bd, r, nx, ny)
                ints[r, R_X] = nx
                ints[r, R_Y] = ny
                return True
    return False


@kernel
def move_body(s, ints, bd, r, x, y):
    """:func:`move_to` for a robot with a body. Every cell it may take lies within one
    diagonal of its own, so only the robots within two radii plus a diagonal of it
    can block one: they are gathered once (one bucket walk, not one per cell
    tried; the buckets are at least that wide, ``MOVE_REACH_CELLS``)."""
    reach = 2.0 * s.body_r + MOVE_REACH_CELLS
    m = neighbours(s, ints, bd, r, reach * reach, bd.near)
    if blocked(s, ints, bd.near, m, x, y):
        return slide(s, ints, bd, r, x, y, m)
    relink(s, bd, r, x, y)
    ints[r, R_X] = x
    ints[r, R_Y] = y
    return True


@kernel(inline="always")
def move_to(s, ints, bd, r, x, y):
    """Move robot r to the neighbouring cell (x, y) (or keep it where it is); with
    bodies, a cell that would overlap another body is not entered and the robot
    slides (:func:`slide`). True if it moved as asked or slid."""
    if s.bodies:
        return move_body(s, ints, bd, r, x, y)
    ints[r, R_X] = x
    ints[r, R_Y] = y
    return True


@kernel(inline="always")
def ray_to_disc(px, py, ux, uy, cx, cy, r2):
    """How far along the ray p + t u (|u| = 1, t >= 0) it meets the disc |q - c|^2 <= r2:
    t, 0 if p is inside, -1 if never."""
    fx = px - cx
    fy = py - cy
    c = fx * fx + fy * fy - r2
    if c <= 0.0:
        return 0.0
    b = fx * ux + fy * uy
    if b >= 0.0:
        return -1.0
    disc = b * b - c
    if disc < 0.0:
        return -1.0
    return -b - math.sqrt(disc)


@kernel(inline="always")
def neighbours(s, ints, bd, r, reach2, ids):
    """The robots whose centres lie within sqrt(reach2) cells of robot r's, in ``ids``
    (in bucket order); returns how many."""
    x = ints[r, R_X]
    y = ints[r, R_Y]
    b = bd.bucket[r]
    bx = b % s.rnbx
    by = b // s.rnbx
    m = 0
    for yy in range(max(by - 1, 0), min(by + 1, s.rnby - 1) + 1):
        for xx in range(max(bx - 1, 0), min(bx + 1, s.rnbx - 1) + 1):
            j = bd.head[yy * s.rnbx + xx]
            while j >= 0:
                if j != r:
                    dx = ints[j, R_X] - x
                    dy = ints[j, R_Y] - y
                    if dx * dx + dy * dy <= reach2:
                        ids[m] = j
                        m += 1
                j = bd.next[j]
    return m


@kernel(inline="always")
def footbot_reading(d_m):
    """A foot-bot proximity reading for an obstacle ``d_m`` metres along the ray."""
    if d_m < 0.009889556:
        return 1.0
    return 0.0100527 / (d_m + 0.000163144)


@kernel
def ray_hit(s, ints, ids, m, p, u, reach):
    """The nearest of the bodies ``ids[:m]`` along the ray p + t u (``p``, ``u``: (x,
    y) tuples, cells, |u| = 1) within ``reach`` cells: t, or -1."""
    px, py = p
    ux, uy = u
    r2 = s.body_r * s.body_r
    best = -1.0
    for a in range(m):
        j = ids[a]
        t = ray_to_disc(px, py, ux, uy, float(ints[j, R_X]), float(ints[j, R_Y]), r2)
        if 0.0 <= t <= reach and (best < 0.0 or t < best):
            best = t
    return best


@kernel(inline="always")
def fan_of(body_r, dx, dy):
    """A body at offset (dx, dy) cells from a foot-bot's centre: its bearing (rad,
    world frame) and the half-width (rad) of the fan of directions from the centre
    that meet its disc, asin(body_r / distance) plus a margin (pi if the centre is
    inside it): a radial ray outside the fan cannot meet the disc."""
    d = math.sqrt(dx * dx + dy * dy)
    half = math.pi if d <= body_r else math.asin(body_r / d) + FAN_MARGIN
    return math.atan2(dy, dx), half


@kernel
def fill_fans(s, fan):
    """:func:`fan_of` for every offset within the sensing reach's whole cells K, in
    ``fan`` (float64[2, 2K + 1, 2K + 1], indexed [dy + K, dx + K]): positions are
    cells, so a body's bearing and fan are looked up, not worked out."""
    k = (fan.shape[1] - 1) // 2
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            b, w = fan_of(s.body_r, float(dx), float(dy))
            fan[0, dy + k, dx + k] = b
            fan[1, dy + k, dx + k] = w


@kernel
def sense_bodies(s, ints, bd, r, m, sc):
    """What robot r's proximity ring needs of the bodies ``sc.ids[:m]`` while they
    stay put (its turns away): each one's bearing (rad) in ``sc.bear`` and its fan's
    half-width in ``sc.half`` (:func:`fan_of`, from ``bd.fan``). Returns the offsets
    as bits (:data:`~.state.R_MEMO_SEEN`), or -1 if they do not fit in 63."""
    x = ints[r, R_X]
    y = ints[r, R_Y]
    k = (bd.fan.shape[1] - 1) // 2
    seen = np.int64(0) if 2 * k + 1 <= 7 else np.int64(-1)
    for a in range(m):
        j = sc.ids[a]
        dx = ints[j, R_X] - x
        dy = ints[j, R_Y] - y
        if -k <= dx <= k and -k <= dy <= k:
            sc.bear[a] = bd.fan[0, dy + k, dx + k]
            sc.half[a] = bd.fan[1, dy + k, dx + k]
            if seen >= 0:
                seen |= np.int64(1) << ((dy + k) * (2 * k + 1) + dx + k)
        else:  # beyond the table (not within reach): worked out
            sc.bear[a], sc.half[a] = fan_of(s.body_r, float(dx), float(dy))
            seen = np.int64(-1)
    return seen


@kernel(inline="always")
def footbot_angle(s, ints, r, h, m, sc):
    """The collision vector of robot r heading h (rad) among the bodies ``sc.ids[:m]``
    (:func:`sense_bodies` done): its angle in the robot's frame (degrees, (-180, 180])
    and whether it is not zero.

    Each sensor's ray (origin and direction, world frame) is computed once in
    ``sc.rays``; each body is cast against the sensors whose angle lies within its
    fan (``sc.half``) of its bearing, the others cannot meet it. ``sc.ring`` keeps
    each sensor's nearest hit.
    """
    x = float(ints[r, R_X])
    y = float(ints[r, R_Y])
    ch = math.cos(h)
    sh = math.sin(h)
    r2 = s.body_r * s.body_r
    ring, rays = sc.ring, sc.rays
    for k in range(FOOTBOT_SENSORS):
        ca = RING_COS[k]
        sa = RING_SIN[k]
        ux = ch * ca - sh * sa  # the sensor's direction, h + its angle
        uy = sh * ca + ch * sa
        rays[0, k] = x + s.body_r * ux
        rays[1, k] = y + s.body_r * uy
        rays[2, k] = ux
        rays[3, k] = uy
        ring[k] = -1.0
    for a in range(m):
        j = sc.ids[a]
        cx = float(ints[j, R_X])
        cy = float(ints[j, R_Y])
        w = sc.half[a]
        if w >= math.pi:
            lo = 0
            hi = FOOTBOT_SENSORS - 1
        else:
            rel = signed_angle(sc.bear[a] - h)
            lo = np.int64(math.ceil((rel - w - FOOTBOT_START) / FOOTBOT_STEP))
            hi = min(np.int64(math.floor((rel + w - FOOTBOT_START) / FOOTBOT_STEP)),
                     lo + FOOTBOT_SENSORS - 1)
        for i in range(lo, hi + 1):
            k = i % FOOTBOT_SENSORS
            t = ray_to_disc(rays[0, k], rays[1, k], rays[2, k], rays[3, k], cx, cy, r2)
            if 0.0 <= t <= s.sense_range and (ring[k] < 0.0 or t < ring[k]):
                ring[k] = t
    vx = 0.0
    vy = 0.0
    for k in range(FOOTBOT_SENSORS):
        if ring[k] >= 0.0:
            v = footbot_reading(ring[k] * s.cell_m)
            vx += v * RING_COS[k]
            vy += v * RING_SIN[k]
    vx /= FOOTBOT_SENSORS
    vy /= FOOTBOT_SENSORS
    if vx == 0.0 and vy == 0.0:
        return 0.0, False
    return math.atan2(vy, vx) * 180.0 / math.pi, True


@kernel(inline="always")
def footbot_turn(s, ints, r, h, m, sc):
    """CollisionDetection for robot r about to move along heading h among the bodies
    ``sc.ids[:m]`` (:func:`sense_bodies` done): the turn (rad, counter-clockwise
    positive) away from something ahead, or 0 if nothing is ahead within
    GoStraightAngleRange."""
    angle, seen = footbot_angle(s, ints, r, h, m, sc)
    if not seen or angle < -GO_STRAIGHT_DEG or angle > GO_STRAIGHT_DEG:
        return 0.0
    if angle <= 0.0:  # SetLeftTurn(37.5 - collisionAngle)
        return (GO_STRAIGHT_DEG - angle) * math.pi / 180.0
    return -(GO_STRAIGHT_DEG + angle) * math.pi / 180.0  # SetRightTurn(37.5 + angle)


@kernel(inline="always")
def footbot_avoid(s, rb, bd, r, h, sc):
    """The foot-bot's CollisionDetection before robot r moves along h: -1 if nothing
    is ahead, else the time of its turns away. CollisionDetection runs at every
    control step, the turn's too: the robot turns away until nothing is ahead
    (at most FOOTBOT_TURNS times), then steps one cell (whose time the caller
    counts).

    The turns are a function of r's cell, h and the cells of the bodies within
    reach, nothing else: a robot that meets the very same (a boxed-in robot,
    its goal's direction unchanged, nothing near it moved) repeats its last
    turns from its memo (``R_MEMO_*``) instead of sensing again.

    Inlined, so that the common case, nothing within reach, makes no call (a call
    copies the bundles field by field); :func:`footbot_react` does the rest."""
    reach = 2.0 * s.body_r + s.sense_range
    m = neighbours(s, rb.ints, bd, r, reach * reach, sc.ids)
    if m == 0:
        return np.int64(-1)
    return footbot_react(s, rb, bd, r, h, sc, m)


@kernel
def footbot_react(s, rb, bd, r, h, sc, m):
    """:func:`footbot_avoid` once the bodies within reach are in ``sc.ids[:m]`` (m > 0)."""
    ints = rb.ints
    seen = sense_bodies(s, ints, bd, r, m, sc)  # the bodies stay put while r turns
    floats = rb.floats
    x = ints[r, R_X]
    y = ints[r, R_Y]
    if (seen >= 0 and ints[r, R_MEMO_SEEN] == seen and ints[r, R_MEMO_X] == x
            and ints[r, R_MEMO_Y] == y and floats[r, F_MEMO_IN] == h):
        cost = ints[r, R_MEMO_COST]
        if cost >= 0:
            set_heading(floats, r, floats[r, F_MEMO_OUT])
            if ints[r, R_MEMO_STEP] == 1:
                step_ahead(s, rb, bd, r)
        return cost
    h0 = h
    cost = np.int64(-1)
    d = footbot_turn(s, ints, r, h, m, sc)
    if d != 0.0:
        cost = np.int64(0)
        k = 0
        while d != 0.0 and k < FOOTBOT_TURNS:
            h = wrap_angle(h + d)
            cost += turn_cost(abs(d), s.turn_chunk, s.pass_cost, s.rad_cost)
            d = footbot_turn(s, ints, r, h, m, sc)
            k += 1
    ints[r, R_MEMO_X] = x
    ints[r, R_MEMO_Y] = y
    ints[r, R_MEMO_SEEN] = seen
    ints[r, R_MEMO_COST] = cost
    ints[r, R_MEMO_STEP] = 1 if d == 0.0 else 0
    floats[r, F_MEMO_IN] = h0
    floats[r, F_MEMO_OUT] = h
    if cost >= 0:
        set_heading(floats, r, h)
        if d == 0.0:
            step_ahead(s, rb, bd, r)
    return cost


@kernel
def ultrasound(s, ints, ids, m, r, h, reach):
    """How far ahead (cells) the iAnt's ultrasound, ``body_r`` in front of robot r's
    centre and pointing along h, meets one of the bodies ``ids[:m]`` within
    ``reach``; -1 if it meets none."""
    ux = math.cos(h)
    uy = math.sin(h)
    return ray_hit(s, ints, ids, m, (ints[r, R_X] + s.body_r * ux, ints[r, R_Y] + s.body_r * uy),
                   (ux, uy), reach)


@kernel
def iant_turn(s, ints, bd, r, h, ids):
    """collisionAvoidance's rotation for robot r driving along h: 0 if nothing is
    within the collision distance ahead, else the clockwise turn (negative rad,
    1 degree at a time, a full turn at most) until nothing is within the clearing
    distance."""
    reach = 2.0 * s.body_r + s.clear_range
    m = neighbours(s, ints, bd, r, reach * reach, ids)
    if m == 0 or ultrasound(s, ints, ids, m, r, h, s.sense_range) < 0.0:
        return 0.0
    k = 1
    while k < 360 and ultrasound(s, ints, ids, m, r, h - k * IANT_TURN_STEP, s.clear_range) >= 0.0:
        k += 1
    return -k * IANT_TURN_STEP


@kernel
def step_ahead(s, rb, bd, r):
    """One cell along robot r's heading, if it stays on the arena and clear of other
    bodies; True if the robot moved."""
    ints, floats = rb.ints, rb.floats
    x = iround(ints[r, R_X] + floats[r, F_COS])
    y = iround(ints[r, R_Y] + floats[r, F_SIN])
    if x < 0 or y < 0 or x >= s.width or y >= s.height:
        return False
    return move_to(s, ints, bd, r, x, y)


@kernel(inline="always")
def avoid(s, rb, bd, r, h, sc):
    """The avoidance of robot r about to move along h (rad): -1 if it goes ahead as
    planned, else the time of the turn it makes instead, now heading away (footbot:
    :func:`footbot_avoid`; iant: :func:`iant_avoid`)."""
    if s.avoid == AVOID_FOOTBOT:
        return footbot_avoid(s, rb, bd, r, h, sc)
    return iant_avoid(s, rb, bd, r, h, sc)


@kernel
def iant_avoid(s, rb, bd, r, h, sc):
    """The iAnt's avoidance (see :func:`avoid`): the turn and the wait, the drive of
    ``avoid_cells`` following in its next actions."""
    ints = rb.ints
    d = iant_turn(s, ints, bd, r, h, sc.ids)
    if d == 0.0:
        return np.int64(-1)
    set_heading(rb.floats, r, wrap_angle(h + d))
    ints[r, R_AVOID] = s.avoid_cells
    return np.int64(math.floor(abs(d) * s.rad_cost + 0.5)) + s.avoid_cost


@kernel
def ahead_blocked(s, rb, bd, r, ids):
    """The iAnt's check before a search step (two pings, Ant.cpp randomWalk):
    something within the collision distance ahead."""
    ints = rb.ints
    reach = 2.0 * s.body_r + s.sense_range
    m = neighbours(s, ints, bd, r, reach * reach, ids)
    if m == 0:
        return False
    return ultrasound(s, ints, ids, m, r, rb.floats[r, F_HEADING], s.sense_range) >= 0.0
