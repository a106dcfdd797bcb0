"""``heteroswarm demo``: the main job on the default (:mod:`heteroswarm.analysis.demo`)."""

from __future__ import annotations

import argparse
import functools

from heteroswarm.cli.args import jobs, positive_int, seed, warm_world

__all__ = ["add_arguments", "register", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    from heteroswarm.analysis.demo import DEMO_GA

    p.add_argument("--out", default="demo-output", metavar="DIR",
                   help="where the run directory and the comparison go (default demo-output)")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed (default 0)")
    p.add_argument("--jobs", type=jobs, default=-1, metavar="J",
                   help="worker processes, -1 for all cores (default)")
    p.add_argument("--population", type=positive_int, default=DEMO_GA["population"],
                   metavar="P", help=f"GA population (default {DEMO_GA['population']})")
    p.add_argument("--generations", type=positive_int, default=DEMO_GA["generations"],
                   metavar="G", help=f"GA generations (default {DEMO_GA['generations']})")
    p.add_argument("--evaluations", type=positive_int, default=DEMO_GA["evaluations"],
                   metavar="E", help=f"runs per individual (default {DEMO_GA['evaluations']})")
    p.add_argument("--post-evaluations", dest="post_evaluations", type=positive_int,
                   default=DEMO_GA["post_evaluations"], metavar="N",
                   help=f"fresh runs of the best genome (default {DEMO_GA['post_evaluations']})")
    p.add_argument("--replicates", type=positive_int, default=50, metavar="N",
                   help="replicates per treatment of the comparison (default 50)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal)")


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``demo`` subcommand."""
    p = subparsers.add_parser(
        "demo", help="the main job on the default: evolve on the test bed, then compare "
                     "drone off and on",
        description="Evolve the ground robots' parameters on the paper's test bed (short GA, "
                    "all cores), then simulate the test bed with and without the drone "
                    "(1 x 32 and 4 x 8 tags) with the evolved parameters.")
    add_arguments(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from heteroswarm.abm.io import check_output_dir
    from heteroswarm.analysis.demo import run_demo

    check_output_dir(args.out, "--out")
    warm_world("foraging")
    res = run_demo(args.out, seed=args.seed, jobs=args.jobs, replicates=args.replicates,
                   progress=args.progress, say=functools.partial(print, flush=True),
                   population=args.population, generations=args.generations,
                   evaluations=args.evaluations, post_evaluations=args.post_evaluations)
    interrupted = res.evolution.interrupted
    return 0 if interrupted is None else 128 + int(interrupted)
