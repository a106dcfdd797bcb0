"""The paper's headline claim (Theorem 1, Corollary 1) as the run enforces it
(abm/coverage/kernels/step.py): after every step the relays and the base form one
connected R disk graph and every sensor and manipulator is within range of its
relay. Checked by the kernel's own counter and, independently, from the trace
with scipy.sparse.csgraph; under random seeds, random gains and adversarial
starts (every link stretched to its limit, everybody racing apart), and for the
presets with both teams and power control on and off."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import cdist

from heteroswarm.abm.coverage.config import load_config, ranges
from heteroswarm.abm.coverage.gains import GAINS
from heteroswarm.abm.coverage.kernels.state import C_VIOLATIONS
from heteroswarm.abm.coverage.world import build_world

#: the trace stores float32 positions: distances carry ~1e-5 m of rounding
TRACE_TOL = 1e-4


def trace_violations(w):
    """Violations counted from the trace alone (positions after each step)."""
    s = w.settings
    nh, n = s.n_hub, s.n
    bad = 0
    for t in range(w.tr_f.shape[0]):
        pos = w.tr_f[t, :n, :2].astype(np.float64)
        nodes = np.vstack([pos[:nh], [s.base_x, s.base_y]])
        adj = cdist(nodes, nodes) <= s.r_backbone + TRACE_TOL
        _, lab = connected_components(csr_matrix(adj), directed=False)
        bad += int(np.sum(lab != lab[nh]))
        # the relay a ground agent is assigned to in the next step is checked against
        # its position now; assignments change only within range (Algorithm 1)
        parent = w.tr_i[t, nh:n, 1].astype(int)
        d = np.hypot(*(pos[nh:] - pos[parent]).T)
        bad += int(np.sum(d > s.r_leaf + TRACE_TOL))
    return bad


def adversarial_start(cfg, rng):
    """Relays in a random tree from the base with every edge just inside the range,
    ground agents just inside range on the far side, everybody at full speed apart."""
    r = ranges(cfg.values, cfg.gains)
    nh, n = (cfg.agents if cfg.mesh else cfg["team.relays"]), cfg.agents
    base = np.array([cfg["base.x_m"], cfg["base.y_m"]])
    pos = np.zeros((n, 2))
    vel = np.zeros((n, 2))
    heads = np.zeros(n)
    anchors = [base]
    edge = r["backbone"] * (1.0 - 1e-12)
    for i in range(nh):
        a = anchors[rng.integers(len(anchors))]
        ang = rng.uniform(0, 2 * math.pi)
        pos[i] = a + edge * np.array([math.cos(ang), math.sin(ang)])
        vel[i] = cfg["relay.max_speed_m_s"] * np.array([math.cos(ang), math.sin(ang)])
        heads[i] = ang
        anchors.append(pos[i])
    parents = rng.integers(0, nh, n - nh)
    for k in range(nh, n):
        ang = rng.uniform(0, 2 * math.pi)
        pos[k] = pos[parents[k - nh]] + r["leaf"] * (1.0 - 1e-12) * np.array([math.cos(ang), math.sin(ang)])
        vmax = cfg["sensor.max_speed_m_s"]
        vel[k] = vmax * np.array([math.cos(ang), math.sin(ang)])
        heads[k] = ang
    return {"positions": pos, "velocities": vel, "headings": heads, "parents": parents}


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2**32 - 1),
       kind=st.sampled_from(["heterogeneous", "homogeneous", "short_links"]),
       pc=st.booleans(), random_gains=st.booleans())
def test_no_link_breaks_from_adversarial_starts(seed, kind, pc, random_gains):
    rng = np.random.default_rng(seed)
    cfg = load_config("pursuit-evasion", {
        "team.kind": kind, "radio.power_control": pc, "duration_s": 15.0,
        "workspace.width_m": 400.0, "workspace.height_m": 400.0, "base.x_m": 200.0,
        "base.y_m": 200.0, "target.x_m": 200.0, "target.y_m": 330.0,
        "obstacles.large": [[230.0, 180.0], [250.0, 185.0], [245.0, 215.0]]})
    if random_gains:
        vec = GAINS.random(rng)
        vec[GAINS.index("rest_fraction")] = max(vec[GAINS.index("rest_fraction")], 0.3)
        cfg = cfg.with_gains(vec)
    start = adversarial_start(cfg, rng)
    # a tree that leaves the workspace is no start at all
    assume(min(start["positions"].min(), 400.0 - start["positions"].max()) >= 1.0)
    w = build_world(cfg, int(seed % 1000), trace=True, initial=start)
    w.run()
    assert w.counters[C_VIOLATIONS] == 0
    assert trace_violations(w) == 0


@pytest.mark.parametrize("seed", range(6))
def test_random_seeds_and_random_gains_keep_the_network_connected(seed):
    rng = np.random.default_rng(100 + seed)
    cfg = load_config("pursuit-evasion", {"duration_s": 120.0}).with_gains(GAINS.random(rng))
    w = build_world(cfg, seed, trace=True)
    w.run()
    assert w.counters[C_VIOLATIONS] == 0 and trace_violations(w) == 0


# short_links runs on pursuit-evasion only (test time; the adversarial starts cover it)
@pytest.mark.parametrize(("preset", "kind"), [
    (p, k) for p in ("pursuit-evasion", "coverage-large")
    for k in ("heterogeneous", "homogeneous", "short_links")
    if p == "pursuit-evasion" or k != "short_links"])
@pytest.mark.parametrize("pc", [True, False])
def test_the_presets_never_lose_connectivity(preset, kind, pc):
    cfg = load_config(preset, {"team.kind": kind, "radio.power_control": pc})
    w = build_world(cfg, 0)
    w.run()
    assert w.counters[C_VIOLATIONS] == 0


def test_the_check_sees_a_broken_link():
    """The counter is not blind: a start with one relay out of range counts it at once."""
    cfg = load_config("pursuit-evasion", {"duration_s": 0.3})
    w = build_world(cfg, 0, trace=True)
    w.af[0, :2] = (90.0, 90.0)  # far from everybody
    w.run()
    assert w.counters[C_VIOLATIONS] >= 1
    assert trace_violations(w) >= 1
