"""``heteroswarm evolve``: argument wiring from the command line to :func:`heteroswarm.evolve.loop.evolve`.

Every bad input is a one-line ConfigError (exit status 2) raised before any
run directory is created or touched, and before any cluster is contacted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from heteroswarm.abm.errors import ConfigError
from heteroswarm.cli.args import compile_notice, jobs, json_line, seed

__all__ = ["default_out", "register", "run"]


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``evolve`` subcommand to ``subparsers``."""
    from heteroswarm.evolve.presets import POST_EVALUATIONS_RULE

    p = subparsers.add_parser(
        "evolve", help="evolve controller parameters with a GA",
        description="Evolve the controller's parameters on a world with a GA (DEAP operators, "
                    "our loop): parallel on all cores or on a Dask/Ray cluster, checkpointed "
                    "after every generation, resumable; the result is the same whatever the "
                    "backend and number of workers.")
    p.add_argument("config", metavar="PRESET_OR_TOML", nargs="?",
                   help="a preset in data/ (testbed, iant-sim, cpfa-argos) or a TOML file; "
                        "optional with --resume (the run's own config is used)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a world config field, e.g. --set tags.clusters=[8,8,8,8]")
    p.add_argument("--ga", metavar="NAME", default=None,
                   help="GA preset: iant2013 (the original: 100 x 100 x 8, independent "
                        "assortment, no elitism) or default (uniform crossover, one elite)")
    p.add_argument("--population", type=_int, metavar="P", help="individuals per generation")
    p.add_argument("--generations", type=_int, metavar="G",
                   help="generations, the random initial one included")
    p.add_argument("--evaluations", type=_int, metavar="E",
                   help="runs per individual per generation (fitness: their mean)")
    p.add_argument("--elites", type=_int, metavar="K", help="genomes copied unchanged")
    p.add_argument("--post-evaluations", dest="post_evaluations", type=_int, metavar="N",
                   help="after the last generation, runs of each candidate for the best, the "
                        "best and the mean genome on fresh seeds (default: "
                        f"{POST_EVALUATIONS_RULE}; a resume keeps the run's). It shows its "
                        "progress; Ctrl-C during it keeps the generations, and --resume "
                        "RUN_DIR --post-evaluations N post-evaluates a run again without "
                        "evolving")
    p.add_argument("--jobs", type=jobs, default=None, metavar="J",
                   help="worker processes, -1 for all cores (default -1)")
    p.add_argument("--backend", default="loky", metavar="loky|dask|ray",
                   help="loky: local processes (default); dask: a distributed scheduler "
                        "(--scheduler) or a LocalCluster; ray: Ray's joblib backend")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler (tcp://host:8786) or Ray address")
    p.add_argument("--seed", type=seed, default=None, metavar="S", help="root seed (default 0)")
    p.add_argument("--out", metavar="RUN_DIR",
                   help="new run directory (default runs/<name>-<ga>-s<seed>-<time>)")
    p.add_argument("--resume", metavar="RUN_DIR",
                   help="continue an interrupted (or extend a finished) run")
    p.add_argument("--initial", metavar="FILE",
                   help="start from a known parameter set (a parameter file or run directory; "
                        "all or some parameters): the first generation is it and its mutants")
    p.add_argument("--team-design", dest="team_design", action="store_true",
                   help="coverage worlds: also evolve how many of the N agents are relays, "
                        "sensors and manipulators (N fixed)")
    p.add_argument("--gene", dest="genes", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="coverage worlds: search gene NAME only in [LOW, HIGH] (inside its "
                        "schema bounds; repeatable)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: on a terminal; otherwise one line "
                        "per generation)")
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    p.set_defaults(func=run)
    return p


def default_out(config, ga_name: str, seed: int) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{config['name']}-{ga_name}-s{seed}-{stamp}"


def parse_genes(items) -> dict[str, tuple[float, float]]:
    """``["relay_spring=0.1:5"]`` -> {"relay_spring": (0.1, 5.0)}, or a one-line error."""
    out = {}
    for item in items:
        name, sep, rng = item.partition("=")
        low, sep2, high = rng.partition(":")
        try:
            if not (sep and sep2):
                raise ValueError
            out[name.strip()] = (float(low), float(high))
        except ValueError:
            raise ConfigError(f"--gene {item!r}: expected NAME=LOW:HIGH, e.g. "
                              "relay_spring=0.1:5") from None
    return out


def _settings(args):
    """(objective, GA settings, seed, run dir, resume) from the arguments, all validated."""
    from heteroswarm.abm.worlds import load as load_config
    from heteroswarm.evolve.objective import objective_for
    from heteroswarm.evolve.parallel import BACKENDS
    from heteroswarm.evolve.presets import default_post_evaluations, ga_preset
    from heteroswarm.evolve.rundir import RunDirectory

    if args.backend not in BACKENDS:
        raise ConfigError(f"backend = {args.backend!r} is not allowed; expected one of "
                          + ", ".join(BACKENDS))
    if args.scheduler is not None and args.backend == "loky":
        raise ConfigError("--scheduler is only used with --backend dask or ray")
    if args.scheduler is not None and args.jobs is not None:
        raise ConfigError("--jobs cannot be combined with --scheduler: the cluster's workers "
                          "decide the parallelism")
    given = {k: getattr(args, k) for k in ("population", "generations", "evaluations",
                                            "elites", "post_evaluations")}
    if args.resume is not None:
        if args.out is not None:
            raise ConfigError("--out cannot be combined with --resume (the run stays where it is)")
        run = RunDirectory(args.resume)
        stored_ga, stored_seed, _ = run.read_settings()
        if args.ga is not None and ga_preset(args.ga).name != stored_ga.name:
            raise ConfigError(f"resume = {args.resume!r}: the run used --ga {stored_ga.name}, "
                              f"not {args.ga}")
        ga = stored_ga.replace(**given)
        seed = stored_seed if args.seed is None else args.seed
        if args.config is None:
            if args.overrides:
                raise ConfigError("--set needs PRESET_OR_TOML; with --resume alone the run's "
                                  "own config is used")
            config = run.load_config()
        else:
            config = load_config(args.config, args.overrides)
        # the objective's options as the run stored them, unless given again
        stored = run.read_settings()[2]
        team = args.team_design or bool(stored.get("team_design", False))
        genes = parse_genes(args.genes) or {k: tuple(v) for k, v in
                                            stored.get("genes", {}).items()}
        return objective_for(config, team, genes), ga, seed, run.path, True
    if args.config is None:
        raise ConfigError("PRESET_OR_TOML is required (a preset in data/ or a TOML file), "
                          "unless --resume RUN_DIR is given")
    config = load_config(args.config, args.overrides)
    ga = ga_preset(args.ga or "default").replace(**given)
    if args.post_evaluations is None:  # proportionate to the GA it follows
        ga = ga.replace(post_evaluations=default_post_evaluations(ga.generations,
                                                                  ga.evaluations))
    seed = 0 if args.seed is None else args.seed
    out = Path(args.out) if args.out is not None else default_out(config, ga.name, seed)
    return objective_for(config, args.team_design, parse_genes(args.genes)), ga, seed, out, False


def run(args) -> int:
    from heteroswarm.abm.io import check_output_dir
    from heteroswarm.evolve.loop import evolve
    from heteroswarm.evolve.parallel import Evaluator
    from heteroswarm.evolve.rundir import FINISHED, open_run

    objective, ga, seed, run_dir, resume = _settings(args)
    n_jobs = -1 if args.jobs is None else args.jobs
    initial = None if args.initial is None else objective.genome_from_file(args.initial)
    # Validate the directory (and a checkpoint) before connecting to anything.
    opened = open_run(run_dir, objective, ga, seed, resume, initial)
    if opened.mode == FINISHED:
        n = opened.state.post["best"]["scores"].size
        print(f"{run_dir}: already complete ({opened.state.generation} generations, "
              f"post-evaluated on {n} runs per genome); give a larger --generations to "
              "extend it, or another --post-evaluations to post-evaluate it again")
        return 0
    check_output_dir(run_dir, "--resume" if resume else "--out")
    with Evaluator(backend=args.backend, jobs=n_jobs, scheduler=args.scheduler) as ev:
        print(f"evolve {objective.name} [{objective.config.config_hash()}]: {ga.name} GA, "
              f"{ga.population} x {ga.generations} x {ga.evaluations}, seed {seed}, "
              f"{ev.describe()}; run directory {run_dir}", file=sys.stderr, flush=True)
        with compile_notice(f"the {objective.config['world']} kernels"):
            objective.warm()
        result = evolve(objective, ga, seed, evaluator=ev, run_dir=run_dir, resume=resume,
                        progress=args.progress, initial=initial)
    if result.interrupted is not None:
        return 128 + int(result.interrupted)
    post = result.state.post
    best, mean, default = post["best"], post["mean"], post.get("default")
    if args.json:
        doc = {"run_dir": str(run_dir), "generations": result.state.generation,
               "seed": result.state.seed, "best": best["fitness"],
               "mean_genome": mean["fitness"],
               "parameters": dict(zip(objective.names, map(float, best["genome"])))}
        if default is not None:
            doc["default_genome"] = default["fitness"]
        print(json_line(doc))
    else:
        unit = objective.unit

        def line(label, f):
            return (f"{label:<15}{f['mean']:.4g} ± {f['se']:.2g} {unit} over {f['n']} fresh "
                    "runs\n")

        print(line("best genome:", best["fitness"]) + line("mean genome:", mean["fitness"])
              + (line("default genome:", default["fitness"]) if default is not None else "")
              + f"run directory: {run_dir} (best.json, best_parameters.csv, "
              "generations.parquet, evaluations.parquet)")
    return 0
