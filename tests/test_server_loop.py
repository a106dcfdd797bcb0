"""The whole loop: one robot's controller on the firmware under simavr, a
Python iPod bridge carrying its finds, laying decisions and nest visits to
the iAnt server over TCP, the server handing out pheromones (the drone's
waypoints too), and the simulated arena of the reference world around them.
A run of it collects exactly the tags, at exactly the ticks, that the numba
kernel collects from the same seed, and ends with the kernel's pheromone
list."""

import numpy as np
import pytest

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.abm.foraging.kernels.foraging import run_foraging
from heteroswarm.abm.foraging.kernels.state import C_DELIVERIES, C_PHEROMONES, P_X, P_Y
from heteroswarm.abm.foraging.reference import StreamDecider
from heteroswarm.abm.foraging.world import build_world
from heteroswarm.abm.rng import PCG32
from heteroswarm.robots_firmware.bridge import DroneClient, RobotClient, ServerArena, SimClock
from heteroswarm.robots_firmware.protocol import decimal_to_f32
from heteroswarm.robots_firmware.serial_decider import SerialDecider, robot_parameters
from heteroswarm.robots_firmware.server.journal import TrialDirectory
from heteroswarm.robots_firmware.server.lines import ROBOT_FIELDS
from heteroswarm.robots_firmware.server.run import ServerThread
from heteroswarm.robots_firmware.testing import SimulatedBoard

FIRMWARE_ROBOT = 0


def worlds(controller, seed, over=None):
    """Two identical worlds (kernel, loop) holding the float32 set the robot holds."""
    cfg = load_config("testbed", {"controller": controller, **(over or {})})
    kernel_world, loop_world = build_world(cfg, seed, trace=True), build_world(cfg, seed, trace=True)
    robot_set = robot_parameters(cfg.rule_set, kernel_world.params)
    kernel_world.params[:] = robot_set
    loop_world.params[:] = robot_set
    return cfg, kernel_world, loop_world


def kernel_run(world):
    run_foraging(*world.kernel_args())
    deliveries = [tuple(int(v) for v in row) for row in world.deliv[: world.counters[C_DELIVERIES]]]
    n = world.counters[C_PHEROMONES]
    pheromones = sorted((int(world.ph[k, P_X]), int(world.ph[k, P_Y]), float(world.phw[k]))
                        for k in range(n))
    return deliveries, np.asarray(world.trace), pheromones


def loop_run(tmp_path, cfg, world, deciders, share_world_stream=True):
    """The reference world through the server; (deliveries, trace, pheromones, trial, parameters)."""
    stream = world.wrng.copy()  # the world stream, shared by the arena and the server's roulette
    clock = SimClock(cfg["tick_s"])
    directory, trial = TrialDirectory.open(tmp_path / "trial", cfg, seed=1, parameters=world.params,
                                           dialect="heteroswarm",
                                           roulette=stream if share_world_stream else None)
    with ServerThread(trial, directory.journal, clock) as st:
        clients = [RobotClient(*st.address, mac=f"02:00:00:00:02:{i:02X}")
                   for i in range(world.rs.shape[0])]
        sent = [c.register() for c in clients]
        with DroneClient(*st.address) as drone:
            arena = ServerArena(world, clients, stream, clock, drone, deciders)
            out = arena.run()
        for c in clients:
            c.close()
    directory.close(trial)
    pheromones = sorted((*arena.to_cell(w.x, w.y), w.weight) for w in trial.store.waypoints())
    return out.deliveries, np.array(out.trace, dtype=np.int32), pheromones, trial, sent[FIRMWARE_ROBOT]


def stream_deciders(cfg, world):
    return [StreamDecider(cfg.rule_set, world.params, PCG32(int(world.rrng[i, 0]), int(world.rrng[i, 1])))
            for i in range(world.rrng.shape[0])]


@pytest.mark.parametrize("controller, seed, over", [
    ("iant13", 3, {"duration_s": 1200.0}),              # the paper's controller, 20 minutes
    ("cpfa7", 4, {"duration_s": 900.0, "tags.clusters": [8, 8, 8, 8]}),
])
def test_the_firmware_robot_through_the_server_collects_what_the_kernel_collects(
        firmware_build, tmp_path, controller, seed, over):
    cfg, kernel_world, loop_world = worlds(controller, seed, over)
    want, want_trace, want_pheromones = kernel_run(kernel_world)
    with SimulatedBoard("uno") as board:
        deciders = stream_deciders(cfg, loop_world)
        fw = SerialDecider(board.link, cfg.rule_set, loop_world.params,
                           int(loop_world.decision_seeds[FIRMWARE_ROBOT]))
        deciders[FIRMWARE_ROBOT] = fw
        got, trace, pheromones, trial, sent = loop_run(tmp_path, cfg, loop_world, deciders)
        # what the server sent at registration is what the firmware holds
        name, held = board.link.get_parameters()
        held = dict(zip(cfg.rule_set.names, held))
        assert name == cfg.rule_set.name
        assert [decimal_to_f32(v) for v in sent] == [decimal_to_f32(held[n])
                                                     for n in ROBOT_FIELDS[cfg.rule_set.name]]
    mine = [d for d in want if d[1] == FIRMWARE_ROBOT]
    assert len(mine) >= 3 and fw.calls > 500  # the firmware robot really foraged
    assert got == want  # the same tags at the same ticks, for both robots
    assert np.array_equal(trace, want_trace)
    assert pheromones == want_pheromones  # positions and weights, exactly
    s = trial.summary()
    assert s["tag_events"] == s["tags_found"] >= len(want)
    assert s["tag_queries"] > s["tag_events"]  # tags read again on the floor were asked about
    assert s["drone_waypoints"] >= 1 and s["pheromones_laid"] >= 1 and s["errors"] == 0


def test_a_server_drawing_from_its_own_stream_does_not_reproduce_the_kernel(tmp_path):
    """The comparison can fail: with the roulette on the server's seeded stream
    instead of the world's, the run leaves the kernel's (decisions stay the robots')."""
    cfg, kernel_world, loop_world = worlds("iant13", 3)
    _, want_trace, _ = kernel_run(kernel_world)
    _, trace, _, trial, _ = loop_run(tmp_path, cfg, loop_world, stream_deciders(cfg, loop_world),
                                     share_world_stream=False)
    assert trial.summary()["homes"] > 0
    assert not np.array_equal(trace, want_trace)
