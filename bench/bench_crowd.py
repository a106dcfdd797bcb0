"""Why the cost per robot-tick grows with foot-bot bodies (issue 18): cpfa-argos run
tick by tick (``step``), each tick's CPU time split between the robots that have
another body within sensing reach at the tick's start (``crowd``: the avoidance's
sensor ring does work for them) and those that have none (``alone``).

Each tick's time, less the cost of a call whose robots all idle (measured on a copy
of the world with every robot's delay set far ahead), is fitted by least squares to
``ns_alone * n_alone + ns_crowd * n_crowd`` over the ticks of each swarm size. The
"who is in a crowd" count is worked out here from the robots' cells with numpy, not
by the kernel.

Beside it, :func:`phases`: what a robot-tick of the jam is made of (the robots'
states, the bodies within reach, readings per CollisionDetection; CPU ns of one
call of each part of the reading, timed in a compiled loop over the jam's robots),
and why point robots' cost doubles as well (the share of robot-ticks spent
searching per swarm size, and the least-squares split of the ns per robot-tick
between searching and other robot-ticks).

Run: ``nice .venv/bin/python bench/bench_crowd.py`` (a few minutes). Machines are
shared: compare the ratios within one run.
"""

from __future__ import annotations

import copy
import json
import math
import sys
import time

import numba as nb
import numpy as np

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.abm.foraging.kernels.bodies import (
    FOOTBOT_TURNS,
    footbot_angle,
    footbot_turn,
    neighbours,
    sense_bodies,
)
from heteroswarm.abm.foraging.kernels.foraging import run_foraging, step
from heteroswarm.abm.foraging.kernels.state import (
    F_HEADING,
    FP_ONE,
    R_DELAY,
    R_STATE,
    R_TX,
    R_TY,
    R_X,
    R_Y,
    SEARCHING,
    STATE_NAMES,
)
from heteroswarm.abm.foraging.simulate import run_world
from heteroswarm.abm.foraging.world import build_world

FOOTBOT_M = 0.085
ROBOTS = (6, 24, 96)


def call_overhead_ns(world, calls: int = 2000) -> float:
    """CPU ns of one ``step`` call whose robots all idle out a delay (the dispatch,
    the loop over robots and the tick's bookkeeping): the median of ``calls``."""
    idle = copy.deepcopy(world)
    idle.state.robots.ints[:, R_DELAY] = FP_ONE * 10 * calls
    s, p, st = idle.kernel_args()
    out = np.empty(calls)
    for k in range(calls):
        t = time.thread_time_ns()
        step(s, p, st)
        out[k] = time.thread_time_ns() - t
    return float(np.median(out))


def crowd_count(ints, reach2: float) -> int:
    """Robots with another robot's centre within sqrt(reach2) cells of theirs."""
    x = ints[:, R_X].astype(np.float64)
    y = ints[:, R_Y].astype(np.float64)
    d2 = (x[:, None] - x[None, :]) ** 2 + (y[:, None] - y[None, :]) ** 2
    np.fill_diagonal(d2, np.inf)
    return int(np.sum(np.any(d2 <= reach2, axis=1)))


def split(n: int, seed: int) -> dict:
    """One cpfa-argos hour with ``n`` foot-bots, tick by tick."""
    cfg = load_config("cpfa-argos", {"robots.count": n, "robots.body_radius_m": FOOTBOT_M})
    w = build_world(cfg, seed)
    s, p, st = w.kernel_args()
    reach = 2.0 * s.body_r + s.sense_range
    over = call_overhead_ns(w)
    ticks = s.ticks
    ns = np.empty(ticks)
    crowd = np.empty(ticks, np.int64)
    for k in range(ticks):
        crowd[k] = crowd_count(st.robots.ints, reach * reach)
        t = time.thread_time_ns()
        step(s, p, st)
        ns[k] = time.thread_time_ns() - t
    alone = n - crowd
    work = ns - over
    a = np.column_stack([alone, crowd]).astype(np.float64)
    (ns_alone, ns_crowd), *_ = np.linalg.lstsq(a, work, rcond=None)
    # the whole run's kernel time, for comparison (one call, no per-tick dispatch)
    w2 = build_world(cfg, seed)
    t = time.thread_time_ns()
    tags = int(run_foraging(*w2.kernel_args()))
    whole = (time.thread_time_ns() - t) / (n * ticks)
    return {"robots": n, "seed": seed, "tags": tags, "crowd_share": float(crowd.sum() / (n * ticks)),
            "ns_alone": float(ns_alone), "ns_crowd": float(ns_crowd),
            "ns_per_robot_tick_stepped": float(work.sum() / (n * ticks)),
            "ns_per_robot_tick_whole": float(whole), "call_overhead_ns": over}


# ------------------------------------------------------------ the phases --
@nb.njit(_nrt=False)
def _census(s, st, out):
    """Per robot: its state, the bodies within reach, and how many readings its
    CollisionDetection would take now (1 + its turns away), in ``out`` (int64[R, 3])."""
    ints, sc = st.robots.ints, st.scratch
    reach = 2.0 * s.body_r + s.sense_range
    for r in range(ints.shape[0]):
        m = neighbours(s, ints, st.bodies, r, reach * reach, sc.ids)
        out[r, 0] = ints[r, R_STATE]
        out[r, 1] = m
        out[r, 2] = 0
        if m == 0:
            continue
        if ints[r, R_STATE] == SEARCHING:
            h = st.robots.floats[r, F_HEADING]
        else:
            h = math.atan2(float(ints[r, R_TY] - ints[r, R_Y]), float(ints[r, R_TX] - ints[r, R_X]))
        sense_bodies(s, ints, st.bodies, r, m, sc)
        d = footbot_turn(s, ints, r, h, m, sc)
        k = 1
        while d != 0.0 and k <= FOOTBOT_TURNS:
            h += d
            d = footbot_turn(s, ints, r, h, m, sc)
            k += 1
        out[r, 2] = k


@nb.njit(_nrt=False)
def _time_part(s, st, part, reps):
    """Call one part of a reading ``reps`` times for every robot of the world (0: the
    bucket lookup of the bodies within reach, 1: their bearings and fans, 2: one
    reading at a heading that changes each call); returns a checksum."""
    ints, sc = st.robots.ints, st.scratch
    reach = 2.0 * s.body_r + s.sense_range
    acc = 0.0
    for r in range(ints.shape[0]):
        m = neighbours(s, ints, st.bodies, r, reach * reach, sc.ids)
        sense_bodies(s, ints, st.bodies, r, m, sc)
        for q in range(reps):
            if part == 0:
                acc += neighbours(s, ints, st.bodies, r, reach * reach, sc.ids)
            elif part == 1:
                acc += sense_bodies(s, ints, st.bodies, r, m, sc)
            else:
                acc += footbot_angle(s, ints, r, 0.01 * q, m, sc)[0]
    return acc


@nb.njit(_nrt=False)
def _run_counting_states(s, p, st, out):
    """The rest of the run, adding each robot-tick's state to ``out`` (int64[5])."""
    while st.server.counters[4] < s.ticks:  # C_TICK
        step(s, p, st)
        for r in range(st.robots.ints.shape[0]):
            out[st.robots.ints[r, R_STATE]] += 1


def _ns_now(fn, *args) -> float:
    t = time.thread_time_ns()
    fn(*args)
    return float(time.thread_time_ns() - t)


def phases(seeds=(0, 1, 2), reps: int = 200) -> dict:
    """The jam's robot-tick, part by part (96 foot-bots, seed 0, at 30 min), and the
    search share behind point robots' doubling (cpfa-argos, 6-96 robots)."""
    cfg = load_config("cpfa-argos", {"robots.count": 96, "robots.body_radius_m": FOOTBOT_M})
    w = build_world(cfg, 0)
    s, p, st = w.kernel_args()
    for _ in range(3600):
        step(s, p, st)
    n = cfg["robots.count"]
    cen = np.zeros((n, 3), np.int64)
    _census(s, st, cen)
    census = {}
    for k, name in enumerate(STATE_NAMES):
        sel = cen[:, 0] == k
        if sel.any():
            census[name] = {"robots": int(sel.sum()), "bodies_within_reach": float(cen[sel, 1].mean()),
                            "readings_per_detection": float(cen[sel & (cen[:, 1] > 0), 2].mean())}
    parts = {}
    for part, name in enumerate(("bodies_within_reach_lookup", "bearings_and_fans", "one_reading")):
        _time_part(s, st, part, 2)  # compiled
        parts[name] = _ns_now(_time_part, s, st, part, reps) / (reps * n)
    shares = {}
    for body in (0.0, FOOTBOT_M):
        for robots in (6, 12, 24, 48, 96):
            c = load_config("cpfa-argos", {"robots.count": robots, "robots.body_radius_m": body})
            counts, ns = np.zeros(5, np.int64), []
            for seed in seeds:
                wd = build_world(c, seed)
                ns.append(_ns_now(run_foraging, *wd.kernel_args()) / (robots * wd.settings.ticks))
                wd = build_world(c, seed)
                _run_counting_states(*wd.kernel_args(), counts)
            shares[f"{'bodies' if body else 'points'} {robots}"] = {
                "search_share": float(counts[1] / counts.sum()), "ns_per_robot_tick": float(np.median(ns))}
    pts = [v for k, v in shares.items() if k.startswith("points")]
    a = np.array([[v["search_share"], 1.0 - v["search_share"]] for v in pts])
    (ns_search, ns_other), *_ = np.linalg.lstsq(a, np.array([v["ns_per_robot_tick"] for v in pts]),
                                                rcond=None)
    return {"jam_census": census, "ns_per_call": parts, "by_swarm": shares,
            "points_ns_searching_robot_tick": float(ns_search), "points_ns_other_robot_tick": float(ns_other)}


def run(seeds=(0, 1, 2)) -> dict:
    run_world(build_world(load_config("cpfa-argos", {"robots.body_radius_m": FOOTBOT_M,
                                                     "duration_s": 60.0}), 0))  # compiled
    return {"rows": [split(n, seed) for n in ROBOTS for seed in seeds], "phases": phases(seeds)}


def format_table(res: dict) -> str:
    lines = ["cpfa-argos with foot-bots, ns per robot-tick: robots alone vs in a crowd "
             "(another body within sensing reach)",
             "  robots seed  tags  crowd share  alone  crowd  stepped  whole run"]
    for r in res["rows"]:
        lines.append(f"  {r['robots']:6d} {r['seed']:4d} {r['tags']:5d} {r['crowd_share']:11.3f} "
                     f"{r['ns_alone']:6.0f} {r['ns_crowd']:6.0f} "
                     f"{r['ns_per_robot_tick_stepped']:8.0f} {r['ns_per_robot_tick_whole']:10.0f}")
    ph = res["phases"]
    lines.append("  the jam (96 foot-bots, seed 0, at 30 min): " + "; ".join(
        f"{k} {v['robots']} (bodies within reach {v['bodies_within_reach']:.1f}, readings per "
        f"detection {v['readings_per_detection']:.2f})" for k, v in ph["jam_census"].items()))
    lines.append("  ns per call: " + ", ".join(f"{k} {v:.0f}" for k, v in ph["ns_per_call"].items()))
    lines.append("  share of robot-ticks searching (ns per robot-tick): " + "; ".join(
        f"{k}: {v['search_share']:.2f} ({v['ns_per_robot_tick']:.0f})" for k, v in ph["by_swarm"].items()))
    lines.append(f"  point robots, least squares over 6-96 robots: a searching robot-tick "
                 f"{ph['points_ns_searching_robot_tick']:.0f} ns, any other "
                 f"{ph['points_ns_other_robot_tick']:.0f} ns")
    return "\n".join(lines)


if __name__ == "__main__":
    seeds = tuple(int(a) for a in sys.argv[1:] if a != "--phases") or (0, 1, 2)
    if "--phases" in sys.argv:
        print(json.dumps(phases(), indent=2), flush=True)
    else:
        print(format_table(run(seeds)), flush=True)
