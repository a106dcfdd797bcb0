"""Benchmarks of evolution (issue 3): evaluation throughput with 1 and 2 workers, the
loop's per-generation overhead outside evaluation, and the projected wall time of a
paper-scale GA (``iant2013`` on ``iant-sim``: 100 individuals x 100 generations x 8
evaluations, then 1000 post-evaluations per genome).

Measured on whatever machine runs ``make bench``; nothing is asserted. Run alone with
``python bench/bench_evolve.py``.
"""

from __future__ import annotations

import io
import os
import statistics
import tempfile
import time
from pathlib import Path

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.abm.seeding import as_seed_sequence
from heteroswarm.evolve.foraging import ForagingObjective
from heteroswarm.evolve.loop import evolve, generation_tasks, initial_population
from heteroswarm.evolve.parallel import Evaluator
from heteroswarm.evolve.presets import ga_preset

TARGETS = {
    "speedup_2_workers": 1.8,
    "paper_scale_projected_min": 10.0,
    "coverage_ga_projected_min": 10.0,
    "coverage_speedup_2_workers": 1.8,
}

#: The coverage GA of the issue: population x generations x evaluations, and the
#: post-evaluation runs per genome it is projected with.
COVERAGE_GA = {"population": 50, "generations": 30, "evaluations": 4, "post_evaluations": 100}


def coverage_ga() -> dict:
    """The coverage GA on pursuit-evasion (its gains): evaluations per second with 1 and
    2 workers over whole 50 x 4 generations (best of two interleaved rounds), and the
    projected wall time of 50 x 30 x 4 with 2 workers, post-evaluation included (up to
    6 candidates and 3 genomes, best, mean and default, x 100 runs)."""
    from heteroswarm.abm.coverage.config import load_config as load_coverage
    from heteroswarm.evolve.coverage import CoverageObjective

    objective = CoverageObjective(load_coverage("pursuit-evasion"))
    objective.warm()
    c = COVERAGE_GA
    rounds = [(evaluation_throughput(objective, 1, c["population"], c["evaluations"], 1),
               evaluation_throughput(objective, 2, c["population"], c["evaluations"], 1))
              for _ in range(2)]
    one = max(r[0]["evals_per_s"] for r in rounds)
    two = max(r[1]["evals_per_s"] for r in rounds)
    runs = c["population"] * c["generations"] * c["evaluations"] + 9 * c["post_evaluations"]
    projected = runs / two
    return {"evals_per_s_1_worker": one, "evals_per_s_2_workers": two,
            "speedup_2_workers": two / one, "runs": runs, "projected_wall_s": projected,
            "projected_wall_min": projected / 60.0}


def evaluation_throughput(objective, jobs: int, population: int = 100, evaluations: int = 8,
                          generations: int = 3) -> dict:
    """World runs per second over whole generations (after one untimed warm-up
    generation): the fastest of ``generations``."""
    root = as_seed_sequence(1)
    genomes = initial_population(objective, population, root)
    with Evaluator("loky", jobs=jobs) as ev:
        ev.evaluate(objective, generation_tasks(root, 0, genomes, evaluations))
        walls, overheads = [], []
        for g in range(1, generations + 1):
            tasks = generation_tasks(root, g, genomes, evaluations)
            t = time.perf_counter()
            ev.evaluate(objective, tasks)
            walls.append(time.perf_counter() - t)
            overheads.append(ev.last_stats.overhead_fraction)
    runs = population * evaluations
    # The fastest generation: the least disturbed by other work on a shared machine.
    return {"evals_per_s": runs / min(walls),
            "overhead_fraction": statistics.median(overheads)}


def loop_overhead(population: int = 100, genes: int = 13, evaluations: int = 8,
                  generations: int = 100) -> dict:
    """The loop's own time per generation (variation, seeds, statistics, hall of fame,
    run-dir files and checkpoint), over a whole paper-shaped GA. The objective is DEAP's
    sphere, which costs almost nothing, so what is left is the loop; it depends on the
    shapes (population, genes, evaluations, generations), not on the world."""
    from heteroswarm.evolve.objective import BenchmarkObjective

    ga = ga_preset("iant2013").replace(population=population, generations=generations,
                                       evaluations=evaluations, post_evaluations=1)
    with tempfile.TemporaryDirectory() as tmp:
        res = evolve(BenchmarkObjective("sphere", genes), ga, 0, jobs=1,
                     run_dir=Path(tmp) / "run", progress=False, stream=io.StringIO())
    loop = [t["loop_s"] + t.get("write_s", 0.0) for t in res.state.timings]
    return {"mean_ms": 1e3 * statistics.fmean(loop), "first_ms": 1e3 * loop[1],
            "last_ms": 1e3 * loop[-1], "total_s": sum(loop)}


def paper_scale(objective, jobs: int = 2, generations: int = 4) -> dict:
    """Run the iant2013 GA on the world for a few generations (with run-dir I/O and the
    full post-evaluation) and project 100 generations: start-up + 100 measured
    evaluation times + the loop's time over a 100-generation run + post-evaluation."""
    ga = ga_preset("iant2013").replace(generations=generations)
    with tempfile.TemporaryDirectory() as tmp, Evaluator("loky", jobs=jobs) as ev:
        t0 = time.perf_counter()
        res = evolve(objective, ga, 0, evaluator=ev, run_dir=Path(tmp) / "run",
                     progress=False, stream=io.StringIO())
        total = time.perf_counter() - t0
    tim = res.state.timings
    steady = tim[1:]  # generation 0 includes starting the workers
    eval_s = statistics.median(t["eval_s"] for t in steady)
    gen_wall = statistics.median(t["wall_s"] + t.get("write_s", 0.0) for t in steady)
    startup = max(0.0, tim[0]["wall_s"] - gen_wall)
    post = max(0.0, total - sum(t["wall_s"] + t.get("write_s", 0.0) for t in tim))
    loop = loop_overhead()
    full = ga_preset("iant2013").generations
    projected = startup + full * eval_s + loop["total_s"] + post
    return {
        "generation_wall_s": gen_wall,
        "generation_eval_s": eval_s,
        "loop_overhead_ms_per_generation": loop["mean_ms"],
        "loop_overhead_ms_generation_1": loop["first_ms"],
        "loop_overhead_ms_generation_100": loop["last_ms"],
        "loop_overhead_fraction": loop["mean_ms"] / 1e3 / (eval_s + loop["mean_ms"] / 1e3),
        "startup_s": startup,
        "post_evaluation_s": post,
        "measured_generations": generations,
        "projected_wall_s": projected,
        "projected_wall_min": projected / 60.0,
    }


def run() -> dict:
    objective = ForagingObjective(load_config("iant-sim"))
    objective.warm()
    load = os.getloadavg()[0]
    # Interleaved, best of two rounds each, so that a burst of other load on the
    # machine does not land on one side of the comparison only.
    rounds = [(evaluation_throughput(objective, 1), evaluation_throughput(objective, 2))
              for _ in range(2)]
    one = max((r[0] for r in rounds), key=lambda r: r["evals_per_s"])
    two = max((r[1] for r in rounds), key=lambda r: r["evals_per_s"])
    scale = paper_scale(objective, jobs=2)
    return {
        "preset": "iant-sim (90 x 90 cells, 6 robots, 256 tags, 6750 ticks)",
        "cpus": os.cpu_count(),
        "load_average_at_start": load,
        "evals_per_s_1_worker": one["evals_per_s"],
        "evals_per_s_2_workers": two["evals_per_s"],
        "speedup_2_workers": two["evals_per_s"] / one["evals_per_s"],
        "idle_overhead_fraction_2_workers": two["overhead_fraction"],
        "paper_scale_iant2013": scale,
        "coverage_pursuit_evasion": coverage_ga(),
        "targets": TARGETS,
    }


def format_table(res: dict) -> str:
    s = res["paper_scale_iant2013"]
    rows = [
        ("machine", (f"{res['cpus']} CPUs, load average {res['load_average_at_start']:.2f} "
                    "at start (other work lowers the speed-up)")),
        ("evaluations/s, 1 worker (iant-sim)", f"{res['evals_per_s_1_worker']:.0f} runs/s"),
        ("evaluations/s, 2 workers", f"{res['evals_per_s_2_workers']:.0f} runs/s"),
        ("speed-up, 2 workers (target >= 1.8)", f"{res['speedup_2_workers']:.2f}x"),
        ("idle/overhead share of worker time, 2 workers (joblib's batching)",
         f"{100 * res['idle_overhead_fraction_2_workers']:.1f}%"),
        ("loop overhead per generation (outside evaluation, with run-dir I/O)",
         (f"{s['loop_overhead_ms_per_generation']:.1f} ms mean "
          f"({s['loop_overhead_ms_generation_1']:.0f} ms at generation 1, "
          f"{s['loop_overhead_ms_generation_100']:.0f} ms at 100; "
          f"{100 * s['loop_overhead_fraction']:.1f}% of a generation)")),
        ("paper-scale generation (100 x 8 runs, 2 workers)", f"{s['generation_wall_s']:.2f} s"),
        ("post-evaluation (up to 6 candidates + 2 genomes x 1000 runs)",
         f"{s['post_evaluation_s']:.1f} s"),
        ("projected iant2013 on iant-sim, 100 x 100 x 8 (target <= 10 min)",
         f"{s['projected_wall_min']:.1f} min"),
        ("coverage GA (pursuit-evasion): evaluations/s, 1 and 2 workers",
         (f"{res['coverage_pursuit_evasion']['evals_per_s_1_worker']:.1f} and "
          f"{res['coverage_pursuit_evasion']['evals_per_s_2_workers']:.1f} runs/s "
          f"({res['coverage_pursuit_evasion']['speedup_2_workers']:.2f}x; target >= 1.8)")),
        ("projected coverage GA, 50 x 30 x 4 + post-evaluation (target <= 10 min)",
         f"{res['coverage_pursuit_evasion']['projected_wall_min']:.1f} min"),
    ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


if __name__ == "__main__":
    result = run()
    print(format_table(result))
