"""``heteroswarm demo``: the toolkit's main job on the default, end to end.

1. A short GA (the ``default`` preset, 20 individuals x 10 generations x 8
   evaluations) on the paper's test bed with the drone off, on all cores:
   the ground robots' parameters are evolved in the ABM without the drone,
   as in the paper (Bezzo et al. section 4: "evolved in an agent-based
   model ... guided by genetic algorithms").
2. The test-bed comparison (Fig. 3b) with those evolved parameters: one
   cluster of 32 and four clusters of 8 tags, drone off and on, the same
   replicate seeds for both (:func:`analysis.compare.drone_comparison`).

Outputs under ``--out`` (default ``demo-output/``): ``evolve/`` (the run
directory, see :mod:`evolve.rundir`), ``comparison.parquet`` (one row per
replicate) and ``comparison.csv`` (the printed table). Running the demo
again reuses a finished ``evolve/`` with the same settings (or resumes an
interrupted one) instead of evolving again.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from abm.errors import ConfigError

__all__ = ["add_arguments", "main", "register", "run"]

DEMO_GA = {"population": 20, "generations": 10, "evaluations": 8, "post_evaluations": 200}


def add_arguments(p: argparse.ArgumentParser) -> None:
    from heteroswarm.cli import _jobs, _positive_int, _seed

    p.add_argument("--out", default="demo-output", metavar="DIR",
                   help="where the run directory and the comparison go (default demo-output)")
    p.add_argument("--seed", type=_seed, default=0, metavar="S", help="root seed (default 0)")
    p.add_argument("--jobs", type=_jobs, default=-1, metavar="J",
                   help="worker processes, -1 for all cores (default)")
    p.add_argument("--population", type=_positive_int, default=DEMO_GA["population"],
                   metavar="P", help=f"GA population (default {DEMO_GA['population']})")
    p.add_argument("--generations", type=_positive_int, default=DEMO_GA["generations"],
                   metavar="G", help=f"GA generations (default {DEMO_GA['generations']})")
    p.add_argument("--evaluations", type=_positive_int, default=DEMO_GA["evaluations"],
                   metavar="E", help=f"runs per individual (default {DEMO_GA['evaluations']})")
    p.add_argument("--post-evaluations", dest="post_evaluations", type=_positive_int,
                   default=DEMO_GA["post_evaluations"], metavar="N",
                   help=f"fresh runs of the best genome (default {DEMO_GA['post_evaluations']})")
    p.add_argument("--replicates", type=_positive_int, default=50, metavar="N",
                   help="replicates per treatment of the comparison (default 50)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal)")


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``demo`` subcommand to heteroswarm.cli's subparsers."""
    p = subparsers.add_parser(
        "demo", help="the main job on the default: evolve on the test bed, then compare "
                     "drone off and on",
        description="Evolve the ground robots' parameters on the paper's test bed (short GA, "
                    "all cores), then simulate the test bed with and without the drone "
                    "(1 x 32 and 4 x 8 tags) with the evolved parameters.")
    add_arguments(p)
    p.set_defaults(func=run)
    return p


def _evolve_step(args, out: Path):
    from abm.config import load_config
    from evolve.loop import evolve
    from evolve.objective import ForagingObjective
    from evolve.parallel import Evaluator
    from evolve.presets import ga_preset
    from evolve.rundir import RunDirectory

    world = load_config("testbed", {"drone.enabled": False})
    objective = ForagingObjective(world)
    ga = ga_preset("default").replace(population=args.population, generations=args.generations,
                                      evaluations=args.evaluations,
                                      post_evaluations=args.post_evaluations)
    run_dir = out / "evolve"
    resume = RunDirectory(run_dir).is_run()
    if resume:
        try:
            RunDirectory(run_dir).load_for_resume(objective, ga, args.seed)
        except ConfigError as exc:
            raise ConfigError(f"{run_dir} holds another demo run ({exc}); remove it or give "
                              "--out a new directory") from None
    else:
        RunDirectory(run_dir).check_new()
    print(f"1/2 evolving the iant13 parameters on the test bed (drone off): {ga.population} "
          f"individuals x {ga.generations} generations x {ga.evaluations} runs, seed "
          f"{args.seed}" + (" (reusing the run in " + str(run_dir) + ")" if resume else ""),
          flush=True)
    with Evaluator("loky", jobs=args.jobs) as ev:
        result = evolve(objective, ga, args.seed, evaluator=ev, run_dir=run_dir, resume=resume,
                        progress=args.progress)
    return world, result, run_dir


def run(args) -> int:
    """The demo, from parsed arguments; returns the exit status."""
    from abm.io import atomic_write_text
    from abm.simulate import provenance, write_parquet
    from analysis.compare import comparison_table, drone_comparison, format_comparison

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"out = {str(out)!r} is a file; expected a directory")
    world, result, run_dir = _evolve_step(args, out)
    if result.interrupted is not None:
        return 128 + int(result.interrupted)
    best = result.state.post["best"]
    f = best["fitness"]
    print(f"   best genome: {f['mean']:.2f} ± {f['se']:.2f} tags per 30-minute run "
          f"({f['n']} fresh runs); random genomes average "
          f"{result.logbook[0]['avg']:.2f} in generation 0", flush=True)
    evolved = world.with_parameters(best["genome"]).with_overrides({"drone.enabled": True})
    print(f"2/2 the test bed with and without the drone, evolved parameters, "
          f"{args.replicates} replicates per treatment", flush=True)
    runs = drone_comparison(evolved, replicates=args.replicates, seed=args.seed, jobs=args.jobs)
    table = comparison_table(runs)
    write_parquet(runs, out / "comparison.parquet", provenance(evolved, args.seed))
    atomic_write_text(out / "comparison.csv", table.to_csv(index=False))
    print()
    print(format_comparison(table))
    print()
    print(f"outputs: {run_dir}/ (best.json, best_parameters.csv, generations.parquet, "
          f"evaluations.parquet)\n         {out / 'comparison.parquet'} (one row per "
          f"replicate), {out / 'comparison.csv'} (the table)")
    return 0


def main(argv=None) -> int:
    """Run the demo alone, with heteroswarm.cli's error handling (exit 2 on bad input)."""
    from heteroswarm.cli import _Parser, run_parser

    parser = _Parser(prog="heteroswarm demo", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run_parser(parser, argv, func=run)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
