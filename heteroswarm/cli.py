"""The ``heteroswarm`` command: thin glue from arguments to the packages.

Every bad input (unknown config key, value out of range, malformed file,
bad option) ends in one line on stderr and exit status 2, before any output
file is written.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from abm.errors import ConfigError

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit status 2, and no
    abbreviated options (a typo must not silently pick another option)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):  # noqa: D102 - argparse API
        raise ConfigError(f"{self.prog}: {message}")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {v}")
    return v


def _jobs(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer or -1, got {text!r}") from None
    if v == 0 or v < -1:
        raise argparse.ArgumentTypeError(f"expected a positive integer or -1 (all cores), got {v}")
    return v


def _add_world_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", metavar="PRESET_OR_TOML",
                   help="a preset in data/ (testbed, iant-sim, cpfa-argos) or a TOML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config field, e.g. --set drone.enabled=false "
                        "--set tags.clusters=[8,8,8,8] --set robots.count=6 (repeatable)")
    p.add_argument("--params", metavar="FILE",
                   help="controller parameters: a run directory, best.json, a CSV in "
                        "iAnt-Sim's layout or a TOML [parameters] table")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="heteroswarm",
                     description="Heterogeneous robot teams: simulate, evolve, export, plot.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser("simulate", help="run seeded replicates of a foraging world",
                         description="Run N seeded replicates of a foraging world and report "
                                     "tags collected (mean ± standard error).")
    _add_world_args(sim)
    sim.add_argument("--replicates", type=_positive_int, default=10, metavar="N",
                     help="number of replicates (default 10)")
    sim.add_argument("--seed", type=_seed, default=0, metavar="S", help="root seed (default 0)")
    sim.add_argument("--jobs", type=_jobs, default=1, metavar="J",
                     help="worker processes, -1 for all cores (default 1)")
    sim.add_argument("--out", metavar="FILE.parquet", help="write one row per replicate")
    sim.add_argument("--trace", metavar="FILE.parquet",
                     help="write every robot's and the drone's position and state per tick")
    sim.add_argument("--json", action="store_true", help="print the summary as JSON")
    sim.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="progress bar on stderr (default: when it is a terminal)")
    sim.set_defaults(func=cmd_simulate)

    from evolve.command import register as register_evolve
    from evolve.demo import register as register_demo

    register_evolve(sub)
    register_demo(sub)

    exp = sub.add_parser("export", help="export evolved parameters for the robots",
                         description="Write a run's (or a parameter file's) parameters as a C "
                                     "header for the firmware, the serial 'parameters,...' "
                                     "line, the iAnt server's plist, or JSON with provenance.")
    exp.add_argument("source", metavar="RUN_DIR_OR_PARAMS_FILE",
                     help="a run directory (its best.json) or a .json/.csv/.toml parameter file")
    exp.add_argument("--format", required=True, metavar="header|line|plist|json",
                     help="output format")
    exp.add_argument("--out", metavar="FILE", help="write here (atomically) instead of stdout")
    exp.set_defaults(func=cmd_export)

    cfg = sub.add_parser("config", help="print the resolved config as TOML",
                         description="Print a preset or TOML file with overrides applied, "
                                     "validated and with every default filled in.")
    _add_world_args(cfg)
    cfg.set_defaults(func=cmd_config)
    return parser


def _load(args):
    from abm.config import load_config

    return load_config(args.config, args.overrides, args.params)


def cmd_config(args) -> int:
    cfg = _load(args)
    sys.stdout.write(f"# config_hash = {cfg.config_hash()}\n{cfg.to_toml()}")
    return 0


def cmd_export(args) -> int:
    from robots_firmware.export import export

    text = export(args.source, args.format, args.out)
    if args.out:
        print(f"wrote {args.out} ({args.format})")
    else:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


def cmd_simulate(args) -> int:
    from abm.simulate import provenance, simulate, write_parquet

    cfg = _load(args)
    for opt in ("out", "trace"):
        path = getattr(args, opt)
        if path is not None and Path(path).is_dir():
            raise ConfigError(f"--{opt} {path} is a directory; give a file name")
    result = simulate(cfg, replicates=args.replicates, seed=args.seed, jobs=args.jobs,
                      trace=args.trace is not None, progress=args.progress)
    meta = provenance(cfg, result.seed)
    if args.out:
        write_parquet(result.runs, args.out, meta)
    if args.trace:
        write_parquet(result.trace, args.trace, meta)
    summary = result.summary()
    if args.json:
        print(json.dumps({"config": cfg["name"], "config_hash": cfg.config_hash(),
                          "controller": cfg["controller"], "drone": cfg["drone.enabled"],
                          "seed": result.seed, "tags_total": cfg["tags.count"], **summary,
                          "out": args.out, "trace": args.trace}))
    else:
        print(format_summary(cfg, summary, result.seed))
        if args.out:
            print(f"runs:  {args.out} ({len(result.runs)} rows)")
        if args.trace:
            print(f"trace: {args.trace} ({len(result.trace)} rows)")
    return 0


def format_summary(cfg, summary: dict, seed: int) -> str:
    """The human-readable summary of a simulate call."""
    layout = cfg["tags.layout"]
    if layout == "clusters":
        layout = "clusters " + "+".join(str(c) for c in cfg["tags.clusters"])
    head = (f"{cfg['name']} [{cfg.config_hash()}]: {cfg['controller']}, {cfg['robots.count']} "
            f"robots, {cfg['tags.count']} tags ({layout}), drone "
            f"{'on' if cfg['drone.enabled'] else 'off'}; {summary['replicates']} replicates, "
            f"seed {seed}")
    tc, th = summary["tags_collected"], summary["tags_per_hour"]
    return (f"{head}\n  tags collected  {tc['mean']:8.2f} ± {tc['se']:.2f}\n"
            f"  tags per hour   {th['mean']:8.2f} ± {th['se']:.2f}")


def run_parser(parser: argparse.ArgumentParser, argv=None, func=None) -> int:
    """Parse ``argv`` and run the chosen command (``func`` or ``args.func``).

    Bad input ends as one line on stderr and exit status 2; Ctrl-C as 130.
    """
    try:
        args = parser.parse_args(argv)
        return (func or args.func)(args)
    except ConfigError as exc:
        print(f"heteroswarm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("heteroswarm: interrupted", file=sys.stderr)
        return 130


def main(argv=None) -> int:
    return run_parser(build_parser(), argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
