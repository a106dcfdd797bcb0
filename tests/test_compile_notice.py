"""The word a command says while numba compiles a world's kernels: once, on stderr,
only when the warm-up is slow, and timed when it ends."""

import importlib
import time
from pathlib import Path

import pytest

from heteroswarm.cli import args as cli_args
from heteroswarm.cli import main
from heteroswarm.cli.args import compile_notice


def err_lines(capsys):
    return capsys.readouterr().err.splitlines()


def test_a_slow_block_is_announced_once_and_then_timed(capsys):
    with compile_notice("the x kernels", after_s=0.05):
        time.sleep(0.4)
    lines = err_lines(capsys)
    assert len(lines) == 2, lines
    assert lines[0].startswith("heteroswarm: compiling the x kernels (numba")
    assert lines[1] == "heteroswarm: the x kernels: compiled in 0 s"  # 0.4 s, rounded


def test_the_time_it_reports_is_the_block_s_own(capsys):
    with compile_notice("the y kernels", after_s=0.05):
        time.sleep(1.6)
    assert err_lines(capsys)[-1] == "heteroswarm: the y kernels: compiled in 2 s"


def test_a_quick_block_says_nothing_then_or_later(capsys):
    with compile_notice("the x kernels", after_s=0.3):
        pass
    time.sleep(0.5)  # past the delay: the cancelled notice must not come late
    assert capsys.readouterr().err == ""


def test_an_exception_in_the_block_cancels_the_notice(capsys):
    with pytest.raises(RuntimeError):
        with compile_notice("the x kernels", after_s=0.3):
            raise RuntimeError("boom")
    time.sleep(0.5)
    assert capsys.readouterr().err == ""


def slow(monkeypatch, owner, seconds=0.3, then_warm=True):
    """Make ``owner.warm`` take at least ``seconds`` (a first compile, in short);
    ``then_warm=False``: only the wait, for a command stopped before it runs anything
    (no kernels compiled for nothing)."""
    inner = owner.warm

    def warm(*a):
        time.sleep(seconds)
        return inner(*a) if then_warm else None

    monkeypatch.setattr(owner, "warm", warm)


def test_simulate_announces_a_slow_warm_up_of_its_world(monkeypatch, capsys):
    from heteroswarm.abm.worlds import get_world

    monkeypatch.setattr(cli_args, "COMPILE_NOTICE_S", 0.05)
    slow(monkeypatch, get_world("foraging"))
    assert main(["simulate", "testbed", "--set", "duration_s=60", "--replicates", "1",
                 "--no-progress"]) == 0
    out, err = capsys.readouterr()
    assert "tags collected" in out and "compiling" not in out
    assert err.count("heteroswarm: compiling the foraging kernels") == 1, err
    assert "heteroswarm: the foraging kernels: compiled in" in err


def test_evolve_announces_a_slow_warm_up_of_its_objective(monkeypatch, capsys, tmp_path):
    from heteroswarm.evolve.foraging import ForagingObjective

    monkeypatch.setattr(cli_args, "COMPILE_NOTICE_S", 0.05)
    slow(monkeypatch, ForagingObjective)
    assert main(["evolve", "testbed", "--set", "duration_s=60", "--population", "4",
                 "--generations", "1", "--evaluations", "1", "--post-evaluations", "2",
                 "--jobs", "1", "--no-progress", "--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err
    assert err.count("heteroswarm: compiling the foraging kernels") == 1, err


def test_a_warm_cache_says_nothing(capsys):
    """With the kernels compiled (this process has run them), a command is silent
    about compiling."""
    assert main(["simulate", "testbed", "--set", "duration_s=60", "--replicates", "1",
                 "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["simulate", "testbed", "--set", "duration_s=60", "--replicates", "1",
                 "--no-progress"]) == 0
    assert "compiling" not in capsys.readouterr().err


SWEEP = Path(__file__).resolve().parents[1] / "data" / "sweeps" / "drone.toml"  # base: testbed


def stop(*a, **k):  # the command's long job never starts: Ctrl-C
    raise KeyboardInterrupt


@pytest.mark.parametrize("command, module, job, worlds", [
    (["reproduce", "--quick"], "heteroswarm.analysis.reproduce", "reproduce",
     ("foraging", "coverage")),  # the paper's two halves, before the first experiment
    (["sweep", str(SWEEP), "--quick"], "heteroswarm.analysis.sweep", "run_sweep", ("foraging",)),
    (["demo"], "heteroswarm.analysis.demo", "run_demo", ("foraging",)),
], ids=["reproduce", "sweep", "demo"])
def test_a_long_command_announces_the_warm_up_of_its_worlds_before_its_job(
        command, module, job, worlds, monkeypatch, capsys, tmp_path):
    from heteroswarm.abm.worlds import get_world

    monkeypatch.setattr(cli_args, "COMPILE_NOTICE_S", 0.05)
    for world in ("foraging", "coverage"):
        slow(monkeypatch, get_world(world), 0.2, then_warm=False)
    monkeypatch.setattr(importlib.import_module(module), job, stop)
    assert main([*command, "--out", str(tmp_path / "out"), "--no-progress"]) == 130
    err = capsys.readouterr().err
    for world in ("foraging", "coverage"):
        said = err.count(f"heteroswarm: compiling the {world} kernels")
        assert said == (1 if world in worlds else 0), err
