"""What every subcommand of the ``heteroswarm`` command shares: a parser with
one-line errors, the argument types, the world arguments, and the runner
that turns bad input into exit status 2.

Every bad input (unknown config key, value out of range, malformed file,
bad option, an output path that cannot be created or written) ends in one
line on stderr and exit status 2, before any output file is written; Ctrl-C
ends in status 130.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import threading
import time

from heteroswarm.abm.errors import ConfigError, WorkerError

__all__ = [
    "EXIT_BAD_INPUT",
    "Parser",
    "add_replicate_args",
    "add_world_args",
    "compile_notice",
    "jobs",
    "json_line",
    "positive_int",
    "run_parser",
    "seed",
    "tcp_port",
    "warm_world",
]

EXIT_BAD_INPUT = 2
#: Seconds a world's warm-up may take before the command says it is compiling (a
#: warm-up from numba's cache takes well under one).
COMPILE_NOTICE_S = 2.0


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit status 2, and no
    abbreviated options (a typo must not silently pick another option)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):  # noqa: D102 - argparse API
        raise ConfigError(f"{self.prog}: {message}")


def _int(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def positive_int(text: str) -> int:
    """An integer >= 1."""
    v = _int(text, "a positive integer")
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def seed(text: str) -> int:
    """A root seed: an integer >= 0."""
    v = _int(text, "an integer >= 0")
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {v}")
    return v


def tcp_port(text: str) -> int:
    """A TCP port in [0, 65535] (0: any free one)."""
    v = _int(text, "a TCP port number")
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"expected a TCP port in [0, 65535] (0: any free one), got {v}")
    return v


def jobs(text: str) -> int:
    """Worker processes: an integer >= 1, or -1 for every core."""
    v = _int(text, "a positive integer or -1")
    if v == 0 or v < -1:
        raise argparse.ArgumentTypeError(f"expected a positive integer or -1 (all cores), got {v}")
    return v


def add_world_args(p: argparse.ArgumentParser, params: bool = True) -> None:
    """PRESET_OR_TOML, ``--set`` and (optionally) ``--params``."""
    from heteroswarm.abm.fields import preset_names

    p.add_argument("config", metavar="PRESET_OR_TOML",
                   help=f"a preset in data/ ({', '.join(preset_names())}) or a TOML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config field, e.g. --set drone.enabled=false "
                        "--set tags.clusters=[8,8,8,8] --set robots.count=6 (repeatable)")
    if params:
        p.add_argument("--params", metavar="FILE",
                       help="controller parameters: a run directory, best.json, a CSV in "
                            "iAnt-Sim's layout or a TOML [parameters] table")


def add_replicate_args(p: argparse.ArgumentParser, trace_help: str) -> None:
    """The options of a command that runs seeded replicates of a world and writes its
    runs and trace: ``--replicates --seed --jobs --out --trace --json --progress``."""
    p.add_argument("--replicates", type=positive_int, default=10, metavar="N",
                   help="number of replicates (default 10)")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed (default 0)")
    p.add_argument("--jobs", type=jobs, default=1, metavar="J",
                   help="worker processes, -1 for all cores (default 1)")
    p.add_argument("--out", metavar="FILE.parquet|FILE.csv",
                   help="write one row per replicate (Parquet or CSV, by the name)")
    p.add_argument("--trace", metavar="FILE.parquet|FILE.csv", help=trace_help)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: when it is a terminal)")


@contextlib.contextmanager
def compile_notice(what: str, after_s: float | None = None):
    """Say on stderr that ``what`` is being compiled if the block still runs after
    ``after_s`` seconds (default :data:`COMPILE_NOTICE_S`), and when it ends how long
    it took (s); say nothing if it ends sooner.

    numba compiles a world's kernels on the first run after an install or a change
    (a minute or two) and loads them from its cache afterwards: without a word, that
    first run looks hung."""
    lock = threading.Lock()
    state = {"done": False, "shown": False}

    def say():
        with lock:
            if not state["done"]:
                state["shown"] = True
                print(f"heteroswarm: compiling {what} (numba, once after an install or a change; "
                      "later runs load them from its cache) ...", file=sys.stderr, flush=True)

    start = time.monotonic()
    timer = threading.Timer(COMPILE_NOTICE_S if after_s is None else after_s, say)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        with lock:
            state["done"] = True
            if state["shown"]:
                print(f"heteroswarm: {what}: compiled in {time.monotonic() - start:.0f} s",
                      file=sys.stderr, flush=True)


def warm_world(name: str) -> None:
    """Compile (or load) world ``name``'s kernels, with :func:`compile_notice`."""
    from heteroswarm.abm.worlds import get_world

    with compile_notice(f"the {name} kernels"):
        get_world(name).warm()


def run_replicates(args, cfg, simulate):
    """The replicate commands' common part: check ``--out``/``--trace`` before any run,
    run ``simulate`` (a world's) with the command's options, write the tables; the result."""
    from heteroswarm.abm.io import check_table_path

    for opt in ("out", "trace"):
        if getattr(args, opt) is not None:
            check_table_path(getattr(args, opt), opt)
    warm_world(cfg["world"])
    result = simulate(cfg, replicates=args.replicates, seed=args.seed, jobs=args.jobs,
                      trace=args.trace is not None, progress=args.progress)
    result.write(runs=args.out, trace=args.trace)
    return result


def run_parser(parser: argparse.ArgumentParser, argv=None, func=None) -> int:
    """Parse ``argv`` and run the chosen command (``func`` or ``args.func``).

    Bad input ends as one line on stderr and exit status 2; a failed parallel task as one
    line and status 1; Ctrl-C as 130.
    """
    try:
        args = parser.parse_args(argv)
        return (func or args.func)(args)
    except ConfigError as exc:
        print(f"heteroswarm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        if exc.filename is None:  # not about a path (a broken pipe, a socket): a real fault
            raise
        # A path that failed after the checks (check_output_dir/file) passed: still one line.
        print(f"heteroswarm: error: {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except WorkerError as exc:  # a parallel task raised or its worker died: one line, not a hang
        print(f"heteroswarm: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("heteroswarm: interrupted", file=sys.stderr)
        return 130


def json_line(doc) -> str:
    """``doc`` as strict JSON on one line: NaN (a standard error of one replicate) is null."""
    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return None if isinstance(x, float) and not math.isfinite(x) else x

    return json.dumps(clean(doc), allow_nan=False)
