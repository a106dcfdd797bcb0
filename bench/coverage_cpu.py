"""The coverage kernel over the shared floor by thread CPU time, both in this process
and interleaved (floor, kernel, floor), for a machine that other work shares: wall
clock there charges each side for the other jobs' time slices, thread CPU time less so.

pursuit-evasion at its preset length (heterogeneous team, power control on unless
``--off``), seeds 0-4, the fastest of three runs per seed, the median over seeds;
the floor ``shared/tools/limit_coverage.py`` at 20 agents, the best of five runs,
before and after. Run as ``.venv/bin/python bench/coverage_cpu.py [--off]``; not a
section of ``make bench`` (whose figures are wall clock, bench/bench_coverage.py).
"""

from __future__ import annotations

import importlib.util
import sys
import time

import numpy as np
from bench_coverage import floor_script

from heteroswarm.abm.coverage.config import load_config
from heteroswarm.abm.coverage.simulate import warm_kernels
from heteroswarm.abm.coverage.world import build_world

#: the floor's world (shared/tools/limit_coverage.py's main)
WIDTH, RS, RC = 100.0, 12.0, 30.0


def floor_rate(run, agents: int = 20, steps: int = 6000, rounds: int = 5) -> float:
    """Agent-steps per CPU second of the floor kernel ``run``, the best of ``rounds``."""
    best = np.inf
    for _ in range(rounds):
        t = time.thread_time()
        run(agents, steps, WIDTH, RS, RC, RS / 10.0, 1)
        best = min(best, time.thread_time() - t)
    return agents * steps / best


def kernel_rate(cfg, seeds=range(5), rounds: int = 3) -> float:
    """Agent-steps per CPU second of ``World.run`` (world built before the clock)."""
    per_seed = []
    for seed in seeds:
        best = np.inf
        for _ in range(rounds):
            w = build_world(cfg, seed)
            t = time.thread_time()
            w.run()
            best = min(best, time.thread_time() - t)
        per_seed.append(best)
    return cfg.agents * cfg.steps / float(np.median(per_seed))


def main() -> int:
    script = floor_script()
    if script is None:
        print("coverage_cpu: shared/tools/limit_coverage.py not found "
              "(set HETEROSWARM_COVERAGE_FLOOR)", file=sys.stderr)
        return 2
    spec = importlib.util.spec_from_file_location("limit_coverage", script)
    floor = importlib.util.module_from_spec(spec)
    sys.modules["limit_coverage"] = floor  # numba's cache finds it by this name
    spec.loader.exec_module(floor)
    warm_kernels()
    floor.run(3, 5, WIDTH, RS, RC, RS / 10.0, 1)  # compile
    pc = "--off" not in sys.argv[1:]
    before = floor_rate(floor.run)
    k = kernel_rate(load_config("pursuit-evasion", {"radio.power_control": pc}))
    after = floor_rate(floor.run)
    f = max(before, after)
    print(f"pursuit-evasion, heterogeneous, power control {'on' if pc else 'off'}: "
          f"{k:.3g} agent-steps per CPU second; floor at 20 agents {f:.3g} "
          f"({before:.3g} before, {after:.3g} after); kernel / floor {k / f:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
