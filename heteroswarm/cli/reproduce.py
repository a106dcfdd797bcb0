"""``heteroswarm reproduce``: the paper's experiments, figures and report
(:mod:`heteroswarm.analysis.reproduce`)."""

from __future__ import annotations

import argparse
import functools

from heteroswarm.cli.args import jobs, seed, warm_world


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "reproduce", help="run the paper's experiments: a figure per claim and report.md",
        description="Run the paper's experiments (the test bed with and without the drone, "
                    "the GA, and what the built worlds allow), write a figure per claim (PNG "
                    "and PDF) with its data (Parquet) and report.md with the paper's claims "
                    "beside ours. A rerun reuses the finished experiments.")
    p.add_argument("--quick", action="store_true",
                   help="the same code paths with fewer replicates and generations (minutes)")
    p.add_argument("--out", default="reproduction", metavar="DIR",
                   help="output directory (default reproduction)")
    p.add_argument("--jobs", type=jobs, default=-1, metavar="J",
                   help="worker processes, -1 for all cores (default)")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed (default 0)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from heteroswarm.abm.io import check_output_dir
    from heteroswarm.analysis.experiment import Settings
    from heteroswarm.analysis.reproduce import claims_table, reproduce

    check_output_dir(args.out, "--out")
    say = functools.partial(print, flush=True)
    try:
        for world in ("foraging", "coverage"):  # the paper's two halves
            warm_world(world)
        res = reproduce(args.out, Settings(quick=args.quick, seed=args.seed, jobs=args.jobs),
                        say=say, progress=args.progress)
    except KeyboardInterrupt:
        say(f"interrupted: the finished experiments are kept in {args.out}; run the same "
            "command again to continue")
        return 130
    say("")
    say(claims_table(res.claims))
    say("")
    figures = [str(p) for o in res.outcomes.values() for p in o.figures if p.suffix == ".png"]
    say(f"report: {res.report}\nfigures: {', '.join(figures)}\nwall time {res.wall_s:.0f} s")
    return 0
