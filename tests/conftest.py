"""Shared fixtures (small worlds that run in milliseconds, the firmware build, GA
runs) and the ``floors`` selection: the tests that the minimum-versions job runs
(``make test-floors``, docs/development/dependencies.md). Helpers the modules
share are in tests/support/."""

import os
import signal
import sys

import pytest
from hypothesis import settings

# Hypothesis' 200 ms deadline is a wall-clock assertion, and the machines are shared
# (a first call that compiles, or a loaded core, exceeds it): no test has one.
settings.register_profile("heteroswarm", deadline=None)
settings.load_profile("heteroswarm")

#: The tests ``-m floors`` selects: together they use every dependency's API the
#: toolkit relies on, at the lowest versions pyproject.toml allows.
FLOORS = {
    "test_analysis_stats.py": None,  # scipy.stats.bootstrap(rng=), wilcoxon, t
    "test_sweep.py": ["test_loky_and_dask_give_the_tables_of_one_process",  # joblib, dask
                      "test_the_summary_is_each_points_mean_se_and_n"],  # pandas groupby/agg
    "test_evolve_operators.py": None,  # DEAP's cxUniform, numpy Generator
    "test_evolve_loop.py": ["test_a_signal_stops_after_the_last_complete_generation_and_resume_finishes_it"],
    "test_simulate.py": ["test_trace_has_every_robot_and_the_drone_every_tick",  # numba: foraging
                         "test_parquet_round_trip_with_provenance"],  # pyarrow
    "test_coverage_simulate.py": ["test_the_summary_reports_means_standard_errors_and_fractions"],  # numba
    "test_coverage_config.py": ["test_cross_field_rules_are_refused_in_one_line"],  # shapely
    "test_csv_outputs.py": ["test_simulate_runs_and_its_three_trace_tables"],  # pandas CSV
    "test_io.py": None,
    "test_toml.py": None,  # tomli-w
    "test_exports.py": None,  # lazy_loader
    "test_worlds.py": ["test_simulate_runs_the_hooks_with_seeded_replicates_and_the_theorys_spread"],  # tqdm, loky
    "test_figures.py": None,  # matplotlib
    "test_failures.py": ["test_a_worker_that_dies_inside_evaluate_is_one_line_and_the_evaluator_closes"],
    "test_support.py": None,  # filelock, pyserial
    "test_evolve_coverage.py": ["test_any_genome_that_breaks_connectivity_ranks_below_every_genome_that_does_not"],  # hypothesis
    "test_server_discovery.py": ["test_the_service_record_is_the_one_the_2015_ipod_browses_for",  # zeroconf
                                 "test_a_browser_in_another_namespace_finds_the_server_and_talks_to_it"],  # ifaddr
    "test_dashboard_web.py": ["test_every_response_carries_the_csp_and_the_page_has_no_inline_code",  # aiohttp
                              "test_a_page_that_stops_reading_never_holds_up_the_robots"],
    "test_dashboard_browser.py": ["test_the_live_page_follows_the_robots"],  # playwright
}


#: The modules that take longest (from a fresh clone, compilation included), longest
#: first: `--dist loadfile` hands modules to the workers in collection order, so starting
#: with these keeps both cores busy to the end instead of one finishing a long module alone.
LONGEST_FIRST = ["test_firmware_decisions.py", "test_cli.py", "test_coverage_reference.py",
                 "test_reproduce.py", "test_evolve_command.py", "test_evolve_coverage.py",
                 "test_sweep.py", "test_docs.py", "test_server_restart.py",
                 "test_dashboard_web.py", "test_post_evaluation.py", "test_plot.py",
                 "test_server_loop.py", "test_host_in_the_loop.py", "test_kernel_reference.py",
                 "test_coverage_cli.py", "test_rng.py", "test_evolve_loop.py"]


def pytest_collection_modifyitems(config, items):
    for item in items:
        names = FLOORS.get(item.path.name, ())
        if names is None or item.originalname in names:
            item.add_marker(pytest.mark.floors)
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order within kept

from heteroswarm.abm.foraging.config import load_config

# A shell starts a background job (`make test &`) with SIGINT ignored, and every child
# inherits that: the tests that interrupt a command with SIGINT need it handled.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
_SIGINT_AT_START = signal.getsignal(signal.SIGINT)


@pytest.fixture(autouse=True)
def _sigint_left_as_found():
    """A test (or what it calls) must leave Ctrl-C's handler as it found it: a leaked
    SIG_IGN is inherited by every child the later tests start, which then cannot be
    interrupted. Fails the leaking test by name, and puts the handler back."""
    yield
    after = signal.getsignal(signal.SIGINT)
    if after is not _SIGINT_AT_START:
        signal.signal(signal.SIGINT, _SIGINT_AT_START)
        pytest.fail(f"SIGINT's handler is {after!r} after this test (and its fixtures' "
                    f"set-up), not {_SIGINT_AT_START!r}")


def _warm_foraging() -> None:
    from heteroswarm.abm.foraging.simulate import warm_kernels

    warm_kernels()


def _warm_coverage() -> None:
    from heteroswarm.abm.coverage.config import load_config as coverage_config
    from heteroswarm.abm.coverage.simulate import run_world
    from heteroswarm.abm.coverage.world import build_world

    # the entry compiles every kernel it can reach; a traced run adds the trace's writers
    run_world(build_world(coverage_config("pursuit-evasion", {"duration_s": 1.0}), 0, trace=True))


#: (module whose presence says the collected tests use the kernels, its warm-up)
_KERNELS = {"foraging": ("heteroswarm.abm.foraging.kernels.foraging", _warm_foraging),
            "coverage": ("heteroswarm.abm.coverage.kernels.step", _warm_coverage)}


@pytest.fixture(scope="session", autouse=True)
def kernels_compiled(request, tmp_path_factory):
    """Both worlds' kernels compiled (or loaded from numba's cache) once per suite run.

    From a fresh clone each world's compilation takes one to one and a half minutes of
    CPU. Under pytest-xdist a worker first compiles whichever world's lock it gets
    without waiting, so two workers compile the two worlds side by side; then it waits
    for the other's lock and loads that world from the cache instead of compiling it
    again. The worker that finishes first builds the firmware (if collected tests need
    it) before it waits, instead of idling. Only the worlds whose kernels the collected
    tests import."""
    from filelock import FileLock, Timeout
    from support.locks import exclusive

    base = tmp_path_factory.getbasetemp().parent
    wanted = [(name, warm) for name, (module, warm) in _KERNELS.items() if module in sys.modules]
    later = []
    for name, warm in wanted:
        lock = FileLock(str(base / f"{name}-kernels.lock"))
        try:
            lock.acquire(timeout=0)
        except Timeout:  # another worker is compiling this world now
            later.append((name, warm))
            continue
        try:
            warm()
        finally:
            lock.release()
    if later and any("firmware_build" in item.fixturenames for item in request.session.items):
        request.getfixturevalue("firmware_build")
    for name, warm in later:
        with exclusive(base / f"{name}-kernels.lock"):
            warm()


@pytest.fixture
def testbed():
    """The paper's test bed preset."""
    return load_config("testbed")


@pytest.fixture
def small_world_config():
    """A 20 x 20 cell world, 3 robots, 5 minutes: fast enough for loops of runs."""
    return load_config("testbed", {"arena.width_m": 1.6, "arena.height_m": 1.6,
                                   "robots.count": 3, "duration_s": 300.0,
                                   "tags.clusters": [8, 4], "tags.min_separation_m": 0.3,
                                   "tags.nest_clearance_m": 0.2})


@pytest.fixture
def cli_env():
    """Environment for running the installed CLI in a subprocess (a copy of ours)."""
    return dict(os.environ)


# -- the firmware tests' builds and simulated boards (robots_firmware.testing) --

@pytest.fixture(scope="session")
def firmware_build(tmp_path_factory):
    """The firmware, harness and host check, built once with make (fails, never
    skips, without the toolchain); the build directory. Under pytest-xdist every
    worker asks; a file lock in the directory the workers' temp dirs share lets one
    build while the others wait (then make finds everything up to date)."""
    from support.locks import exclusive

    from heteroswarm.robots_firmware.testing import build

    with exclusive(tmp_path_factory.getbasetemp().parent / "firmware-build.lock"):
        return build()


@pytest.fixture(scope="module")
def hostcheck(firmware_build):
    """The firmware's portable C parts built for the host."""
    from heteroswarm.robots_firmware.testing import HostCheck

    hc = HostCheck()
    yield hc
    hc.close()


@pytest.fixture(scope="module")
def uno(firmware_build):
    """A simulated Uno running the firmware, shared by a module's tests."""
    from heteroswarm.robots_firmware.testing import SimulatedBoard

    with SimulatedBoard("uno") as board:
        yield board


@pytest.fixture
def fresh_uno(firmware_build, tmp_path):
    """A simulated Uno with its own, blank EEPROM image."""
    from heteroswarm.robots_firmware.testing import SimulatedBoard

    with SimulatedBoard("uno", eeprom=tmp_path / "eeprom.bin") as board:
        yield board


@pytest.fixture(scope="session")
def evolved_runs(tmp_path_factory):
    """Real run directories of a short GA, one per rule set, at
    ``<base>/runs/<rule set>``: {"iant13": path, "cpfa7": path}."""
    import io

    from heteroswarm.evolve.foraging import ForagingObjective
    from heteroswarm.evolve.loop import evolve
    from heteroswarm.evolve.presets import ga_preset

    base = tmp_path_factory.mktemp("evolved")
    ga = ga_preset("default").replace(population=4, generations=2, evaluations=2, post_evaluations=2)
    runs = {}
    for seed, controller in enumerate(("iant13", "cpfa7"), start=7):
        cfg = load_config("testbed", {"duration_s": 300.0, "controller": controller})
        runs[controller] = base / "runs" / controller
        evolve(ForagingObjective(cfg), ga, seed, jobs=1, run_dir=runs[controller],
               progress=False, stream=io.StringIO())
    return runs
