"""``heteroswarm sweep``: a grid of configs with common random numbers,
resumable, with paired on/off comparisons (:mod:`heteroswarm.analysis.sweep`)."""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

from heteroswarm.abm.errors import ConfigError
from heteroswarm.cli.args import jobs, positive_int, seed, warm_world

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand."""
    p = sub.add_parser(
        "sweep", help="run a grid of configs (common random numbers, resumable, paired on/off)",
        description="Run every point of a sweep file's grid (any config keys of any world) "
                    "with the same replicate seeds at every point, in parallel, resumably; "
                    "write runs.parquet (one row per run, a column per swept field), "
                    "summary.parquet/.csv (mean, SE, n per point) and, for an on/off axis, "
                    "paired.parquet/.csv (paired difference and ratio with 95 %% CIs, "
                    "Wilcoxon p).")
    p.add_argument("sweep_file", metavar="SWEEP.toml", help="the sweep file, e.g. data/sweeps/drone.toml")
    p.add_argument("--replicates", type=positive_int, default=None, metavar="N",
                   help="replicates per point (default: the file's)")
    p.add_argument("--seed", type=seed, default=None, metavar="S",
                   help="root seed: replicate i runs from child(S, i) at every point (default: "
                        "the file's)")
    p.add_argument("--jobs", type=jobs, default=1, metavar="J",
                   help="worker processes, -1 for all cores (default 1)")
    p.add_argument("--backend", default="loky", metavar="loky|dask",
                   help="loky: local processes (default); dask: a Dask LocalCluster of J workers")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default sweeps/<name>[-quick]-s<seed>); a rerun "
                        "into it runs only what is missing")
    p.add_argument("--quick", action="store_true",
                   help="the file's [quick] version (fewer points and replicates)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from heteroswarm.abm.io import check_output_dir
    from heteroswarm.abm.worlds import world_of_file
    from heteroswarm.analysis.sweep import BACKENDS, default_out, format_paired, load_sweep, run_sweep

    if args.backend not in BACKENDS:
        raise ConfigError(f"backend = {args.backend!r} is not allowed; expected one of "
                          + ", ".join(repr(b) for b in BACKENDS))
    sweep = load_sweep(args.sweep_file, quick=args.quick)
    root = sweep.seed if args.seed is None else args.seed
    out = check_output_dir(Path(args.out) if args.out else default_out(sweep, root), "--out")
    warm_world(world_of_file(sweep.base))
    res = run_sweep(sweep, out, replicates=args.replicates, seed=args.seed, jobs=args.jobs,
                    backend=args.backend, progress=args.progress,
                    say=functools.partial(print, flush=True))
    n_points = len(res.summary)
    print(f"sweep {sweep.name}: {n_points} points x {int(res.summary['n'].max())} replicates "
          f"(seed {root}); ran {res.ran} point(s) now, {res.reused} from the store")
    if res.paired is not None and len(res.paired):
        print(format_paired(res.paired, sweep, limit=40))
    files = ["runs.parquet", "summary.parquet", "summary.csv"]
    if res.paired is not None:
        files += ["paired.parquet", "paired.csv"]
    print(f"outputs in {out}/: " + ", ".join(files) + " (points/ holds each point's rows)")
    return 0
