"""Failures inside parallel work end as one clear line, never a hang: an objective
that raises or a worker that dies inside Evaluator.evaluate and inside a sweep, a
Dask scheduler without workers; a sweep stopped with Ctrl-C resumes to the result
of an uninterrupted one."""

import signal
import subprocess
import sys
import textwrap
import time

import distributed
import numpy as np
import pandas as pd
import pytest
from support.failing import DIE_AT, RAISE_AT, FailingSphere, FailingWalk

from heteroswarm.abm import worlds
from heteroswarm.abm.errors import ConfigError, WorkerError
from heteroswarm.analysis.sweep import load_sweep, run_sweep
from heteroswarm.evolve.parallel import Evaluator

TASKS = [(np.array([x, 0.0, 0.0]), [1, 2], [3]) for x in (0.1, 0.5, 0.95, 0.2)]


@pytest.mark.parametrize("jobs", [1, 2])
def test_an_objective_that_raises_is_one_line_naming_it(jobs):
    with pytest.raises(WorkerError) as exc, Evaluator("loky", jobs) as ev:
        ev.evaluate(FailingSphere("raise"), TASKS)
    assert str(exc.value) == ("evaluating FailingSphere failed: ArithmeticError: the sphere has "
                              "a hole here")


@pytest.mark.timeout(120)
def test_a_worker_that_dies_inside_evaluate_is_one_line_and_the_evaluator_closes():
    with pytest.raises(WorkerError, match=r"^evaluating FailingSphere failed: a worker process "
                                          r"died \(TerminatedWorkerError"), Evaluator("loky", 2) as ev:
        ev.evaluate(FailingSphere("die"), TASKS)
    # the pool is usable again after a death: a fresh evaluator gets the sphere's values
    with Evaluator("loky", 2) as ev:
        scores = ev.evaluate(FailingSphere("die", above=2.0), TASKS)
    assert [s[0] for s in scores] == pytest.approx([-(x * x) for x, *_ in (t[0] for t in TASKS)])


@pytest.mark.timeout(120)
def test_a_dask_scheduler_without_workers_is_a_one_line_error_within_the_timeout():
    with distributed.LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address=None) as cluster:
        t0 = time.monotonic()
        with pytest.raises(ConfigError) as exc, Evaluator("dask", scheduler=cluster.scheduler_address,
                                                          connect_timeout_s=2.0):
            pass
        assert time.monotonic() - t0 < 30  # a bound, not a measurement
    assert str(exc.value) == (f"scheduler = '{cluster.scheduler_address}' has no workers (none "
                              "joined within 2 s); start dask workers for it first")


@pytest.fixture
def failing(tmp_path):
    worlds.register_world("walk", FailingWalk())
    (tmp_path / "walk.toml").write_text('world = "walk"\n[walk]\nwalkers = 5\n')
    yield tmp_path
    worlds.unregister_world("walk")


def walk_sweep(d, steps):
    f = d / "s.toml"
    f.write_text(textwrap.dedent(f"""
        [sweep]
        base = "walk.toml"
        replicates = 2
        metrics = ["msd_m2"]
        [grid]
        "walk.steps" = {steps}
    """))
    return load_sweep(f)


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_point_that_raises_stops_the_sweep_with_one_line_and_keeps_the_finished_points(failing, jobs):
    sw = walk_sweep(failing, [5, RAISE_AT] if jobs == 1 else [5, 6, RAISE_AT])
    with pytest.raises(WorkerError) as exc:
        run_sweep(sw, failing / "o", jobs=jobs, progress=False)
    msg = str(exc.value)
    assert "\n" not in msg and "ValueError: the walkers fell off the line after 13 steps" in msg
    assert msg.endswith(f"the points finished so far are kept in {failing / 'o' / 'points'}")
    if jobs == 1:  # in order: the point before the failing one was stored
        assert len(list((failing / "o" / "points").glob("*.parquet"))) == 1


@pytest.mark.timeout(120)
def test_a_worker_that_dies_in_a_sweep_is_one_line_not_a_hang(failing):
    with pytest.raises(WorkerError, match=r"a point failed: a worker process died \(TerminatedWorkerError"):
        run_sweep(walk_sweep(failing, [5, DIE_AT]), failing / "o", jobs=2, progress=False)


SPEC = """
    [sweep]
    name = "stop"
    base = "testbed"
    replicates = 2
    seed = 3
    metrics = ["tags_per_hour"]
    [set]
    "robots.count" = 6
    [grid]
    # in order (one job): the interrupt, sent as the first point's file appears, lands
    # while the long second point runs (about 1.5 s), with compiled kernels or not
    duration_s = [400.0, 150000.0, 410.0, 420.0, 430.0, 440.0]
"""


@pytest.mark.timeout(300)
def test_a_sweep_stopped_with_ctrl_c_resumes_to_the_uninterrupted_result(tmp_path, cli_env):
    spec = tmp_path / "s.toml"
    spec.write_text(textwrap.dedent(SPEC))
    cmd = [sys.executable, "-m", "heteroswarm.cli", "sweep", str(spec), "--out", str(tmp_path / "o"),
           "--no-progress"]
    proc = subprocess.Popen(cmd, env=cli_env, cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    points = tmp_path / "o" / "points"
    deadline = time.monotonic() + 240
    while not (points.is_dir() and any(points.glob("*.parquet"))) and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().endswith("heteroswarm: interrupted"), err
    kept = len(list(points.glob("*.parquet")))
    assert 1 <= kept < 6 and not (tmp_path / "o" / "runs.parquet").exists()
    again = subprocess.run(cmd, env=cli_env, cwd=tmp_path, capture_output=True, text=True, timeout=240)
    assert again.returncode == 0, again.stderr
    assert f"ran {6 - kept} point(s) now, {kept} from the store" in again.stdout
    whole = run_sweep(load_sweep(spec), tmp_path / "whole", progress=False)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "o" / "runs.parquet"), whole.runs)
