"""Host-in-the-loop: one robot of the paper's test-bed world takes its
decisions from the firmware on a simulated Arduino, over serial, while the
world (movement, tags, server, the other robot, the drone) stays in Python
(abm.foraging.reference). It collects exactly the tags, at exactly the ticks, that the
numba kernel gives for the same seed."""

from __future__ import annotations

import numpy as np
import pytest

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.abm.foraging.kernels.foraging import run_foraging
from heteroswarm.abm.foraging.kernels.state import C_DELIVERIES
from heteroswarm.abm.foraging.reference import StreamDecider, run_reference
from heteroswarm.abm.foraging.world import build_world
from heteroswarm.abm.rng import PCG32
from heteroswarm.robots_firmware.serial_decider import SerialDecider, robot_parameters
from heteroswarm.robots_firmware.testing import SimulatedBoard

ROBOT = 0  # the robot whose controller runs on the (simulated) Arduino


def worlds(controller, seed, over=None):
    """Two identical worlds (kernel, reference) holding the robot's float32 set."""
    cfg = load_config("testbed", {"controller": controller, **(over or {})})
    kernel_world = build_world(cfg, seed, trace=True)
    ref_world = build_world(cfg, seed, trace=True)
    robot_set = robot_parameters(cfg.rule_set, kernel_world.params)
    kernel_world.params[:] = robot_set
    ref_world.params[:] = robot_set
    return cfg, kernel_world, ref_world


def kernel_run(world):
    run_foraging(*world.kernel_args())
    deliveries = [tuple(int(v) for v in row) for row in world.deliv[: world.counters[C_DELIVERIES]]]
    return deliveries, np.asarray(world.trace)


def hil_run(board, cfg, world, seed32=None):
    """The reference world with ROBOT's decisions taken by the firmware."""
    rs = cfg.rule_set
    n = world.rrng.shape[0]
    deciders = [StreamDecider(rs, world.params, PCG32(int(world.rrng[i, 0]), int(world.rrng[i, 1])))
                for i in range(n)]
    fw = SerialDecider(board.link, rs, world.params,
                       int(world.decision_seeds[ROBOT]) if seed32 is None else seed32)
    deciders[ROBOT] = fw
    ref = run_reference(world, deciders)
    return ref.deliveries, np.array(ref.trace, dtype=np.int32), fw.calls


@pytest.mark.parametrize("controller, seed, over", [
    ("iant13", 3, {"duration_s": 1200.0}),              # the paper's controller, 20 minutes
    ("cpfa7", 5, {"duration_s": 900.0, "tags.clusters": [8, 8, 8, 8]}),
])
def test_firmware_robot_collects_what_the_kernel_collects(firmware_build, controller, seed, over):
    cfg, kernel_world, ref_world = worlds(controller, seed, over)
    want, want_trace = kernel_run(kernel_world)
    with SimulatedBoard("uno") as board:
        got, trace, calls = hil_run(board, cfg, ref_world)
    mine = [d for d in want if d[1] == ROBOT]
    assert len(mine) >= 3 and calls > 500  # the firmware robot really foraged
    assert got == want  # the same tags at the same ticks, for both robots
    assert np.array_equal(trace, want_trace)


def test_a_differently_seeded_firmware_robot_diverges(firmware_build):
    """The comparison can fail: the firmware seeded with another number does not
    reproduce the kernel's run."""
    cfg, kernel_world, ref_world = worlds("iant13", 3, {"duration_s": 600.0})
    _, want_trace = kernel_run(kernel_world)
    with SimulatedBoard("uno") as board:
        _, trace, _ = hil_run(board, cfg, ref_world, seed32=int(ref_world.decision_seeds[ROBOT]) ^ 1)
    assert not np.array_equal(trace, want_trace)
