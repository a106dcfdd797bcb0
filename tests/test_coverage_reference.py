"""The numba kernel (abm/coverage/kernels/step.py) and the plain-Python reference
(abm/coverage/reference.py) make identical runs from the same world and draws:
trajectories, modes, assignments, SINRs, powers, Gabriel links, coverage counts
and event counters, step for step, for a few hundred steps per case."""

import numpy as np
import pytest

from heteroswarm.abm.coverage.config import load_config
from heteroswarm.abm.coverage.kernels.state import (
    C_CAPTURE_STEP,
    C_CAUGHT,
    C_FOLLOWER,
    C_HANDOVERS,
    C_QOS,
    C_QOS_CUT,
    C_TARGET_STEP,
    C_TRANSFERS,
    M_DISABLED,
    M_HOLD,
    M_MANIPULATE,
    M_PURSUIT,
    MODE_NAMES,
    X,
    Y,
)
from heteroswarm.abm.coverage.reference import run_reference
from heteroswarm.abm.coverage.world import build_world

SMALL = {"duration_s": 30.0, "team.relays": 4, "team.sensors": 6, "team.manipulators": 3,
         "workspace.width_m": 70.0, "workspace.height_m": 70.0, "target.x_m": 40.0,
         "target.y_m": 45.0, "obstacles.large": [[25.0, 20.0], [40.0, 18.0], [38.0, 32.0]]}

CASES = {
    "heterogeneous": {},
    "homogeneous": {"team.kind": "homogeneous"},
    "short-links": {"team.kind": "short_links"},
    "qos-return": {"radio.qos": "return"},
    "no-handover": {"consensus.nearest_handover": False, "radio.qos": "none"},
    "no-power-control": {"radio.power_control": False},
    "additive-iid": {"radio.shadowing": "additive", "radio.shadowing_decorrelation_m": 0.0},
    "relays-fly-over": {"relay.avoid_obstacles": False, "consensus.enabled": False},
    "no-shadowing": {"radio.shadowing_sigma_db": 0.0, "evader.enabled": False},
}

COUNTER_NAMES = ("violations", "violation_states", "transfers", "qos", "below", "receiver_steps",
                 "caught", "capture_step", "target_step", "relay_evader_step", "relay_target_step",
                 "follower", "stalled", "handovers", "not_nearest", "qos_cut")


def compare(cfg, seed, initial=None):
    kernel = build_world(cfg, seed, trace=True, initial=initial)
    ref = run_reference(build_world(cfg, seed, trace=True, initial=initial))
    kernel.run()
    nh, n = kernel.n_hub, cfg.agents
    assert np.array_equal(kernel.tr_f, np.array(ref.positions, dtype=np.float32))
    assert np.array_equal(kernel.tr_i[:, :, 0], np.array(ref.modes))
    assert np.array_equal(kernel.tr_i[:, :n, 1], np.array(ref.parents))
    assert np.array_equal(kernel.tr_sinr[:, nh:], np.array(ref.sinrs, dtype=np.float32))
    assert np.array_equal(kernel.tr_power, np.array(ref.powers, dtype=np.float32))
    assert np.array_equal(kernel.curves, np.array(ref.curves))
    for t, edges in enumerate(ref.edges):
        k = kernel.tr_edges[t, :kernel.tr_ne[t]]
        assert sorted(map(tuple, k.tolist())) == edges
    assert dict(zip(COUNTER_NAMES, kernel.counters.tolist())) == ref.counters
    for a in range(n):  # the final state, exactly (float64)
        assert (kernel.af[a, X], kernel.af[a, Y]) == (ref.agents[a].x, ref.agents[a].y)
    return kernel


#: the variants of one rule each run one seed (test time); the main cases two
ONE_SEED = ("short-links", "qos-return", "no-handover")


@pytest.mark.parametrize(("case", "seed"), [(c, s) for c in CASES for s in (0, 1)
                                            if s == 0 or c not in ONE_SEED])
def test_kernel_equals_reference(case, seed):
    cfg = load_config("pursuit-evasion", {**SMALL, **CASES[case]})
    w = compare(cfg, seed)
    # the rules the case is about did something (the mesh has no receivers)
    c = w.counters
    assert c[C_TRANSFERS] + c[C_QOS] + c[C_HANDOVERS] + c[C_QOS_CUT] > 0 or w.settings.mesh


def event_start(cfg, caught=False):
    """Starts that force the rare events: a sensor behind the evader facing it (pursuit,
    capture), a manipulator facing D (manipulation, hold), a sensor 25 m from its relay
    (follower mode); or, with ``caught``, a manipulator at the evader's side."""
    w = build_world(cfg, 0)
    pos = w.af[:, [X, Y]].copy()
    heads = w.af[:, 4].copy()
    nh = cfg["team.relays"]
    tx, ty = w.target
    ev = (tx + 3.0, ty)
    pos[:nh] = [[tx - 12.0, ty - 8.0], [tx - 25.0, ty - 20.0], [tx - 38.0, ty - 30.0],
                [tx - 5.0, ty + 12.0]][:nh]
    sens, man = nh, nh + cfg["team.sensors"]
    parents = np.zeros(cfg.agents - nh, np.int64)
    parents[1] = 2
    pos[sens + 1] = pos[2] + (-25.0 * 0.6, -25.0 * 0.8)  # 25 m out: relay 2 follows
    if caught:
        pos[sens] = (tx - 20.0, ty)  # nobody near the evader
        pos[man] = (ev[0] + 0.3, ev[1] + 0.9)
        heads[man] = 1.5
    else:
        pos[sens] = (ev[0] - 4.5, ev[1])
        heads[sens] = 0.0
        pos[man] = (tx - 3.0, ty)
        heads[man] = 0.0
    for k in range(nh, cfg.agents):  # keep everybody else near relay 0
        if k not in (sens, sens + 1, man):
            pos[k] = pos[0] + (3.0 + 0.5 * k, -2.0)
    return {"positions": pos, "headings": heads, "parents": parents, "evader": ev}


def test_kernel_equals_reference_through_capture_manipulation_and_following():
    cfg = load_config("pursuit-evasion", {**SMALL, "target.region_radius_m": 0.0,
                                          "radio.power_control": False})
    w = compare(cfg, 3, initial=event_start(cfg))
    seen = set(np.unique(w.tr_i[:, :, 0]))
    assert {M_PURSUIT, M_MANIPULATE, M_HOLD} <= seen, sorted(MODE_NAMES[m] for m in seen)
    assert w.counters[C_CAPTURE_STEP] >= 0 and w.counters[C_TARGET_STEP] >= 0
    assert w.counters[C_FOLLOWER] > 0


def test_kernel_equals_reference_when_the_evader_catches_a_manipulator():
    cfg = load_config("pursuit-evasion", {**SMALL, "target.region_radius_m": 0.0,
                                          "radio.power_control": False})
    w = compare(cfg, 3, initial=event_start(cfg, caught=True))
    assert w.counters[C_CAUGHT] >= 1 and M_DISABLED in set(np.unique(w.tr_i[:, :, 0]))


def test_a_changed_gain_is_detected():
    cfg = load_config("pursuit-evasion", SMALL)
    kernel = build_world(cfg, 0, trace=True)
    ref = run_reference(build_world(cfg, 0, trace=True), steps=100)
    kernel.gains[1] *= 1.01  # relay damping
    kernel.run()
    assert not np.array_equal(kernel.tr_f[:100], np.array(ref.positions, dtype=np.float32))


def test_the_single_step_entry_follows_the_reference_step_by_step():
    """World.step (the kernel's single-step entry) driven one step at a time: after
    each step the state equals the reference's, exactly (float64)."""
    cfg = load_config("pursuit-evasion", SMALL)
    steps = 60
    ref = run_reference(build_world(cfg, 2, trace=True), steps=steps)
    w = build_world(cfg, 2)
    for t in range(steps):
        w.step()
        want = np.array(ref.positions[t])[:cfg.agents, :2]
        assert np.array_equal(w.af[:, [X, Y]], want), t
        assert list(w.ai[:, 3]) == ref.modes[t][:cfg.agents], t
        assert list(w.ai[cfg["team.relays"]:, 2]) == ref.parents[t][cfg["team.relays"]:], t
    assert w.t == steps
    with pytest.raises(ValueError, match="steps are left"):
        w.step(cfg.steps)
