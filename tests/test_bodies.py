"""Robots with bodies: they never overlap, and they avoid each other as CPFA-ARGoS's
foot-bots (BaseController.cpp CollisionDetection at 18fc0d9) and the Feb 2013 iAnts
(Ant.cpp collisionAvoidance at 558d1c0) did. The sensors' readings are worked out here
with shapely (rays against discs), independently of the kernel's ray casting."""

import math

import numpy as np
import pytest
from scipy.spatial.distance import pdist
from shapely.geometry import LineString, Point

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.abm.foraging.kernels.bodies import (
    FOOTBOT_COS,
    FOOTBOT_SIN,
    MOVE_REACH_CELLS,
    blocked,
    footbot_angle,
    footbot_avoid,
    footbot_turn,
    iant_turn,
    neighbours,
    place_bodies,
    sense_bodies,
)
from heteroswarm.abm.foraging.kernels.state import F_HEADING, R_MEMO_COST, R_MEMO_SEEN, R_X, R_Y
from heteroswarm.abm.foraging.simulate import simulate
from heteroswarm.abm.foraging.world import build_world


def least_distances(cfg, seed=0):
    """Per tick, the least distance between two robots' centres (m), from the trace."""
    tr = simulate(cfg, replicates=1, seed=seed, trace=True, progress=False).trace
    robots = tr[tr.agent == "robot"].sort_values(["tick", "agent_id"])
    n = cfg["robots.count"]
    xy = robots[["x_m", "y_m"]].to_numpy().reshape(-1, n, 2)
    return np.array([pdist(p).min() for p in xy])


@pytest.mark.parametrize("preset, over", [
    ("cpfa-argos", {"robots.count": 48, "duration_s": 600.0}),
    ("testbed", {"robots.count": 8, "duration_s": 600.0}),
])
def test_no_two_bodies_overlap_at_any_tick_of_a_crowded_run(preset, over):
    cfg = load_config(preset, over)
    body = cfg["robots.body_radius_m"]
    assert body > 0
    least = least_distances(cfg)
    assert least.min() >= 2 * body - 1e-9
    # and they did crowd: bodies within a cell of touching, often
    assert np.mean(least < 2 * body + cfg["cell_m"]) > 0.1


def test_point_robots_do_overlap():
    """The negative control: without bodies the same run puts robots on one cell."""
    cfg = load_config("cpfa-argos", {"robots.count": 48, "duration_s": 300.0,
                                     "robots.body_radius_m": 0.0})
    assert least_distances(cfg).min() == 0.0


@pytest.mark.parametrize("preset, body", [("cpfa-argos", 0.03), ("cpfa-argos", 0.085),
                                          ("cpfa-argos", 0.2), ("testbed", None)])
def test_a_move_sees_every_body_that_blocks_a_cell_it_may_take(preset, body):
    """A move gathers the bodies within two radii plus a diagonal of the robot (one
    bucket walk, bodies.move_body) and checks the cells it may take, its own and its
    eight neighbours, against them: the answer is a brute force over every robot's
    distance (numpy), for robots packed densely at random cells."""
    over = {"robots.count": 60}
    if body is not None:
        over["robots.body_radius_m"] = body
    w = build_world(load_config(preset, over), 0)
    s, bd = w.settings, w.state.bodies
    rng = np.random.default_rng(7)
    n = w.rs.shape[0]
    # a patch where the bodies' discs cover about half the cells: blocked cells and near
    # misses both
    side = int(2 * s.body_r * math.sqrt(2 * math.pi * n)) + 4
    w.rs[:, R_X] = 50 + rng.integers(0, side, n)
    w.rs[:, R_Y] = 50 + rng.integers(0, side, n)
    place_bodies(s, w.rs, bd)
    reach = 2.0 * s.body_r + MOVE_REACH_CELLS
    xy = w.rs[:, [R_X, R_Y]].astype(float)
    near_misses = 0
    for r in range(n):
        m = neighbours(s, w.rs, bd, r, reach * reach, bd.near)
        others = np.delete(xy, r, axis=0)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                c = xy[r] + (dx, dy)
                d2 = ((others - c) ** 2).sum(axis=1)
                want = bool((d2 < s.body_d2).any())
                near_misses += int(not want and (d2 < (math.sqrt(s.body_d2) + 1.5) ** 2).any())
                assert blocked(s, w.rs, bd.near, m, int(c[0]), int(c[1])) == want, (r, dx, dy)
    assert near_misses > 20  # the patch tested the edges


def two_robots(preset, offset, h=0.0, **over):
    """A world of two robots with bodies: robot 0 at cell (60, 60) heading h, robot 1
    ``offset`` cells from it."""
    w = build_world(load_config(preset, {"robots.count": 2, **over}), 0)
    w.rs[0, R_X], w.rs[0, R_Y] = 60, 60
    w.rs[1, R_X], w.rs[1, R_Y] = 60 + offset[0], 60 + offset[1]
    place_bodies(w.settings, w.rs, w.state.bodies)
    return w


def footbot_readings(cfg, offset):
    """The foot-bot's collision vector by hand: 24 sensors on the rim from 7.5 degrees
    in steps of 15, each a 0.1 m ray, reading 1 closer than 0.009889556 m else
    0.0100527 / (d + 0.000163144); their mean as vectors. Returns its angle (degrees,
    robot frame, heading 0)."""
    cell, b = cfg["cell_m"], cfg["robots.body_radius_m"]
    other = Point(offset[0] * cell, offset[1] * cell).buffer(b, quad_segs=4096)
    vx = vy = 0.0
    for k in range(24):
        a = math.radians(7.5 + 15 * k)
        start = (b * math.cos(a), b * math.sin(a))
        end = ((b + 0.1) * math.cos(a), (b + 0.1) * math.sin(a))
        hit = LineString([start, end]).intersection(other)
        if hit.is_empty:
            continue
        d = min(Point(start).distance(Point(c)) for g in getattr(hit, "geoms", [hit])
                for c in g.coords)
        v = 1.0 if d < 0.009889556 else 0.0100527 / (d + 0.000163144)
        vx += v * math.cos(a) / 24
        vy += v * math.sin(a) / 24
    return math.degrees(math.atan2(vy, vx))


def kernel_turn(w, h=0.0):
    s, st = w.settings, w.state
    m = neighbours(s, w.rs, st.bodies, 0, (2 * s.body_r + s.sense_range) ** 2, st.scratch.ids)
    sense_bodies(s, w.rs, st.bodies, 0, m, st.scratch)
    return footbot_turn(s, w.rs, 0, h, m, st.scratch)


def test_head_on_the_foot_bot_turns_37_5_degrees():
    """Another foot-bot straight ahead, 0.24 m between centres: the readings are
    symmetric, the collision angle 0, and SetLeftTurn(37.5 - 0) turns it 37.5 degrees
    (the sign of a zero angle is rounding's to choose)."""
    w = two_robots("cpfa-argos", (3, 0))
    assert abs(footbot_readings(w.config, (3, 0))) < 1e-6
    assert math.degrees(abs(kernel_turn(w))) == pytest.approx(37.5, abs=1e-6)


@pytest.mark.parametrize("offset", [(3, 1), (3, -1), (2, 1), (2, -1)])
def test_an_oblique_meeting_turns_37_5_degrees_plus_the_angle_away(offset):
    """Another foot-bot ahead to one side: the collision angle c from the readings
    (worked out with shapely), and the turn away is right by 37.5 + c for c > 0
    (SetRightTurn), left by 37.5 - c for c <= 0 (SetLeftTurn)."""
    w = two_robots("cpfa-argos", offset)
    c = footbot_readings(w.config, offset)
    assert 1.0 < abs(c) <= 37.5
    expected = -(37.5 + c) if c > 0 else 37.5 - c
    assert math.degrees(kernel_turn(w)) == pytest.approx(expected, abs=1e-4)


@pytest.mark.parametrize("offset", [(1, 2), (-3, 0), (4, 0)])
def test_nothing_ahead_no_turn(offset):
    """A foot-bot at 63 degrees (outside GoStraightAngleRange), one behind, and one
    beyond the sensors' 0.1 m reach: no collision."""
    w = two_robots("cpfa-argos", offset)
    if offset == (1, 2):
        assert abs(footbot_readings(w.config, offset)) > 37.5
    assert kernel_turn(w) == 0.0


def every_ray_vector(s, xy, h):
    """The collision vector (vx, vy) of a foot-bot at ``xy[0]`` heading h among the
    discs at ``xy[1:]`` (cells), casting all 24 rays against every disc: the formula
    the kernel's fans must reproduce bit for bit (the reference's, written out)."""
    x, y = float(xy[0][0]), float(xy[0][1])
    ch, sh = math.cos(h), math.sin(h)
    r2 = s.body_r * s.body_r
    vx = vy = 0.0
    for ca, sa in zip(FOOTBOT_COS, FOOTBOT_SIN):  # the sensors' angles, as the reference
        ux, uy = ch * ca - sh * sa, sh * ca + ch * sa
        px, py = x + s.body_r * ux, y + s.body_r * uy
        best = -1.0
        for cx, cy in xy[1:]:
            fx, fy = px - float(cx), py - float(cy)
            c = fx * fx + fy * fy - r2
            b = fx * ux + fy * uy
            t = 0.0 if c <= 0.0 else (-1.0 if b >= 0.0 or b * b - c < 0.0
                                      else -b - math.sqrt(b * b - c))
            if 0.0 <= t <= s.sense_range and (best < 0.0 or t < best):
                best = t
        if best >= 0.0:
            d = best * s.cell_m
            v = 1.0 if d < 0.009889556 else 0.0100527 / (d + 0.000163144)
            vx += v * ca
            vy += v * sa
    return vx / 24, vy / 24


def test_the_fans_of_rays_give_every_rays_collision_angle_exactly():
    """The kernel casts each body only against the sensors within its fan
    (asin(radius / distance) of its bearing); on 400 random crowds (up to 10 bodies
    within reach, touching and overlapping ones included, any heading) its
    collision angle equals, to the last bit, that of all 24 rays against every
    body."""
    w = build_world(load_config("cpfa-argos", {"robots.count": 11}), 0)
    s, st = w.settings, w.state
    reach = 2 * s.body_r + s.sense_range
    rng = np.random.default_rng(18)
    k = math.ceil(reach)
    offsets = [(dx, dy) for dx in range(-k, k + 1) for dy in range(-k, k + 1)
               if dx * dx + dy * dy <= reach * reach]
    seen = 0
    for _ in range(400):
        m = int(rng.integers(1, 11))
        pick = rng.choice(len(offsets), m, replace=False)
        xy = [(60, 60)] + [(60 + offsets[i][0], 60 + offsets[i][1]) for i in pick]
        for j in range(11):  # the robots not in this crowd wait far away
            w.rs[j, R_X], w.rs[j, R_Y] = xy[j] if j <= m else (5 + 3 * j, 5)
        place_bodies(s, w.rs, st.bodies)
        h = float(rng.uniform(0.0, 2 * math.pi))
        n = neighbours(s, w.rs, st.bodies, 0, reach * reach, st.scratch.ids)
        assert n == m
        sense_bodies(s, w.rs, st.bodies, 0, n, st.scratch)
        angle, hit = footbot_angle(s, w.rs, 0, h, n, st.scratch)
        vx, vy = every_ray_vector(s, xy, h)
        assert hit == (vx != 0.0 or vy != 0.0)
        if hit:
            assert angle == math.atan2(vy, vx) * 180.0 / math.pi
            seen += 1
    assert seen > 300


def test_a_boxed_in_foot_bot_repeats_its_turns_only_while_nothing_it_senses_moved():
    """CollisionDetection is a function of the robot's cell, its heading and the cells
    of the bodies within reach: a robot that meets exactly the same again takes its
    last turns from its memo (seen here by planting a marker in the memo's time),
    and any change (a body one cell over, another heading, another cell of its own)
    makes it sense again, with what sensing afresh gives."""
    crowd = [(3, 0), (3, 1), (3, -1), (2, 2), (2, -2), (0, 3), (0, -3), (-3, 0)]
    w = build_world(load_config("cpfa-argos", {"robots.count": 9}), 0)
    s, st = w.settings, w.state

    def avoid(h, others=crowd, me=(60, 60)):
        w.rs[0, R_X], w.rs[0, R_Y] = me
        for j, (dx, dy) in enumerate(others, start=1):
            w.rs[j, R_X], w.rs[j, R_Y] = 60 + dx, 60 + dy
        place_bodies(s, w.rs, st.bodies)
        c = footbot_avoid(s, st.robots, st.bodies, 0, h, st.scratch)
        return c, w.rs[0, R_X], w.rs[0, R_Y], st.robots.floats[0, F_HEADING]

    def fresh(h, others=crowd, me=(60, 60)):
        w.rs[0, R_MEMO_SEEN] = -1  # nothing kept
        return avoid(h, others, me)

    first = avoid(0.1)
    assert first[0] > 0  # it turned
    w.rs[0, R_MEMO_COST] = 777_777
    assert avoid(0.1)[0] == 777_777  # the very same: from the memo
    assert fresh(0.1) == first
    for others, me, h in [(crowd[:-1] + [(-3, 1)], (60, 60), 0.1), (crowd, (60, 60), 0.2),
                          ([(dx - 1, dy) for dx, dy in crowd], (59, 60), 0.1)]:
        avoid(0.1)
        w.rs[0, R_MEMO_COST] = 777_777
        got = avoid(h, others, me)
        assert got[0] != 777_777
        assert fresh(h, others, me) == got


def test_the_iant_turns_right_until_60_cm_are_clear():
    """An iAnt 6 cells (0.455 m) ahead: its near side is 0.455 - 2 x 0.105 = 0.245 m
    from the ultrasound (within collisionDistance, 0.3 m); the robot rotates right a
    degree at a time while its 0.6 m ray meets it (shapely), and stops at the first
    clear degree."""
    w = two_robots("testbed", (6, 0))
    cell, b = w.config["cell_m"], w.config["robots.body_radius_m"]
    other = Point(6 * cell, 0.0).buffer(b, quad_segs=4096)

    def sees(h, reach):
        start = (b * math.cos(h), b * math.sin(h))
        end = ((b + reach) * math.cos(h), (b + reach) * math.sin(h))
        return LineString([start, end]).intersects(other)

    assert sees(0.0, 0.30)
    k = 1
    while sees(-math.radians(k), 0.60):
        k += 1
    s, st = w.settings, w.state
    assert math.degrees(-iant_turn(s, w.rs, st.bodies, 0, 0.0, st.scratch.ids)) == pytest.approx(k)
    # and with nothing within 30 cm ahead it keeps its way
    far = two_robots("testbed", (9, 0))
    assert not sees(0.0, 0.30 - 3 * cell)
    assert iant_turn(far.settings, far.rs, far.state.bodies, 0, 0.0, far.state.scratch.ids) == 0.0
