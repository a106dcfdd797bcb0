"""The reproduction end to end (quick, Agg backend): files per experiment, a report whose
numbers are the Parquet files', reuse of finished experiments, and a clean interruption."""

import re

import pandas as pd
import pytest

from heteroswarm.analysis.experiment import Settings
from heteroswarm.analysis.reproduce import experiments, reproduce

QUICK = Settings(quick=True, seed=3, jobs=1)
QUICK_REPLICATES = 10  # per treatment of the collection experiment, quick


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    return out, reproduce(out, QUICK, say=lambda s: None, progress=False)


def test_every_experiment_writes_its_figure_data_and_key(quick_run):
    out, res = quick_run
    names = [e.name for e in experiments()]
    assert list(res.outcomes) == names
    for name in names:
        for ext in ("png", "pdf", "parquet", "json"):
            assert (out / f"{name}.{ext}").is_file(), (name, ext)
    assert (out / "report.md").is_file()


def test_the_reports_numbers_are_the_parquet_files(quick_run):
    out, _ = quick_run
    report = (out / "report.md").read_text()
    table = pd.read_parquet(out / "fig1_collection.parquet")
    for r in table.itertuples():
        row = next(line for line in report.splitlines() if f"({r.treatment})" in line)
        assert f"ratio {r.ratio:.2f} [95 % CI {r.ratio_ci_low:.2f}, {r.ratio_ci_high:.2f}]" in row
        assert f"off {r.off_mean:.1f} ± {r.off_se:.1f} (n = {r.replicates})" in row
        runs = pd.read_parquet(out / "fig1_collection-runs.parquet")
        grp = runs[runs.treatment == r.treatment]
        assert r.on_mean == pytest.approx(grp[grp.drone].tags_per_hour.mean())
        assert r.replicates == QUICK_REPLICATES
    gens = pd.read_parquet(out / "fig5_ga.parquet")
    scores = pd.read_parquet(out / "fig5_ga-scores.parquet")
    best = scores[(scores.genome == "evolved best") & scores.run.str.startswith("foraging")].score
    row = next(line for line in report.splitlines() if "GA evolves" in line)
    assert re.search(rf"best {best.mean():.1f} ± [0-9.]+ \(n = {len(best)}\)", row)
    foraging = gens[gens.run.str.startswith("foraging")]
    assert sorted(foraging.generation.unique()) == [0, 1, 2, 3]
    cov = pd.read_parquet(out / "fig4_coverage-runs.parquet")
    het = cov[cov.team == "heterogeneous"].coverage
    row = next(line for line in report.splitlines() if "average coverage of each team" in line)
    assert f"{100 * het.mean():.1f} ± {100 * het.sem():.1f} %" in row
    curves = pd.read_parquet(out / "fig4_coverage.parquet")
    last = curves[curves.team == "heterogeneous"].sort_values("time_s").iloc[-1]
    assert last["mean"] == pytest.approx(het.mean())  # the curve ends at the final coverage
    sinr = pd.read_parquet(out / "fig2_sinr-runs.parquet")
    on = sinr[sinr.power_control].sinr_below_fraction
    row = next(line for line in report.splitlines() if "power control keeps" in line)
    assert f"{100 * on.mean():.2f} ± {100 * on.sem():.2f} % of receiver-steps" in row
    frames = pd.read_parquet(out / "fig3_snapshots.parquet")
    assert frames.snapshot.nunique() == 3
    for name in ("fig1_collection", "fig2_sinr", "fig3_snapshots", "fig4_coverage", "fig5_ga"):
        assert f"]({name}.png)" in report
    assert "git commit:" in report and "seed: 3" in report


def test_a_rerun_reuses_finished_experiments_and_another_seed_does_not(quick_run, tmp_path):
    out, _ = quick_run

    def data():  # what a rerun must not touch: the tables and the keys (figures are redrawn)
        return {p.name: p.stat().st_mtime_ns for p in out.iterdir()
                if p.suffix in (".parquet", ".json")}

    before = data()
    again = reproduce(out, QUICK, say=lambda s: None, progress=False)
    assert all(o.reused for o in again.outcomes.values())
    assert data() == before
    # another seed over the same finished files (the quickest experiment's) is not reused
    import shutil

    for p in out.glob("fig8_scaling*"):
        shutil.copy2(p, tmp_path / p.name)
    same = reproduce(tmp_path, QUICK, say=lambda s: None, progress=False, only=["fig8_scaling"])
    assert same.outcomes["fig8_scaling"].reused  # the copy alone is reusable
    other = reproduce(tmp_path, Settings(quick=True, seed=4, jobs=1), say=lambda s: None,
                      progress=False, only=["fig8_scaling"])
    assert not other.outcomes["fig8_scaling"].reused


def test_an_interrupted_reproduction_keeps_what_finished(tmp_path, monkeypatch):
    from heteroswarm.analysis import experiments as exps

    def stop(self, settings, out, say):
        raise KeyboardInterrupt

    # the first two experiments stand for all: the second is stopped, the first kept
    two = ["fig1_collection", "fig2_sinr"]
    monkeypatch.setattr(exps.CoverageSinr, "run", stop)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path, QUICK, say=lambda s: None, progress=False, only=two)
    assert (tmp_path / "fig1_collection.json").is_file()
    assert not (tmp_path / "fig2_sinr.json").exists() and not (tmp_path / "report.md").exists()
    monkeypatch.undo()
    res = reproduce(tmp_path, QUICK, say=lambda s: None, progress=False, only=two)
    assert res.outcomes["fig1_collection"].reused and not res.outcomes["fig2_sinr"].reused
    assert (tmp_path / "report.md").is_file()


def test_a_ctrl_c_lost_in_a_finalizer_still_stops_after_the_experiment(tmp_path, monkeypatch):
    # Python drops an exception raised inside __del__ or a weakref callback ("Exception
    # ignored in ..."): a Ctrl-C landing there must still stop the run, not let it finish.
    import signal
    import sys

    from heteroswarm.analysis import reproduce as rp

    ran = []

    class SignalledWhileFinalised:
        def __del__(self):
            signal.raise_signal(signal.SIGINT)  # its KeyboardInterrupt is raised, then dropped

    def run_one(exp, settings, out, say):
        ran.append(exp.name)
        SignalledWhileFinalised()  # collected at once
        return None

    dropped = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: dropped.append(u.exc_type))
    monkeypatch.setattr(rp, "_run_one", run_one)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path, QUICK, say=lambda s: None, progress=False)
    assert dropped == [KeyboardInterrupt]  # the interrupt itself was lost, as in the wild
    assert ran == [experiments()[0].name]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored


def test_the_command_prints_the_claims_table_and_reuses_finished_work(quick_run, cli_env):
    from support.helpers import run_cli

    from heteroswarm.analysis.reproduce import claims_table

    out, res = quick_run
    p = run_cli(["reproduce", "--quick", "--seed", "3", "--jobs", "1", "--out", str(out),
                 "--no-progress"], cli_env, out)
    assert p.returncode == 0, p.stderr
    assert claims_table(res.claims) in p.stdout
    assert f"report: {out / 'report.md'}" in p.stdout
    for name in res.outcomes:
        assert str(out / f"{name}.png") in p.stdout


@pytest.mark.timeout(600)
def test_ctrl_c_exits_130_and_keeps_the_finished_experiments(tmp_path, cli_env):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r"
    proc = subprocess.Popen([sys.executable, "-m", "heteroswarm.cli", "reproduce", "--quick",
                             "--seed", "3", "--jobs", "1", "--out", str(out), "--no-progress"],
                            env=cli_env, cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    first = out / f"{experiments()[0].name}.json"  # the first experiment's key: it finished
    deadline = time.monotonic() + 500
    while not first.is_file() and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert f"interrupted: the finished experiments are kept in {out}" in stdout
    assert first.is_file() and (out / f"{experiments()[0].name}.parquet").is_file()
    assert not (out / "report.md").exists()
