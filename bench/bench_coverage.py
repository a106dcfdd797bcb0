"""Benchmarks of the coverage kernel (issue 8): agent-steps per second on the
presets, the cost per agent-step from 20 to 200 agents, the speed floor of this
kind of step measured on the same machine, the speed-up over the plain-Python
reference, and the compile and start-up times.

Timings are of the kernel alone (the world is built before the clock starts),
one core, no trace; medians over seeds. Run with ``make bench``.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from common import startup  # noqa: E402

from heteroswarm.abm.coverage.config import load_config  # noqa: E402
from heteroswarm.abm.coverage.reference import run_reference  # noqa: E402
from heteroswarm.abm.coverage.simulate import warm_kernels  # noqa: E402
from heteroswarm.abm.coverage.world import build_world  # noqa: E402

TARGETS = {
    "pursuit_evasion_agent_steps_per_s": 1e6,
    "large_agent_steps_per_s": 5e5,
    "scaling_200_over_20": 1.5,
}
SCALING_AGENTS = (20, 40, 80, 120, 200)
#: issue 17: the kernel at >= this share of the shared floor, measured in the same run
FLOOR_SHARE = 0.6


def kernel_seconds(cfg, seeds) -> list[float]:
    """Seconds of the kernel alone (``World.run``: it also makes the neighbour lists
    longer where a crowd needs it) for each seed's freshly built world."""
    out = []
    for seed in seeds:
        w = build_world(cfg, seed)
        t = time.perf_counter()
        w.run()
        out.append(time.perf_counter() - t)
    return out


def agent_steps(cfg) -> int:
    """Agents x steps of one run."""
    return cfg.agents * cfg.steps


def throughput(cfg, seeds, rounds: int = 3) -> float:
    """Agent-steps per second of the kernel: the median over seeds of each seed's
    fastest of ``rounds`` runs (the least disturbed by other work on the machine)."""
    seeds = list(seeds)
    best = np.min([kernel_seconds(cfg, seeds) for _ in range(rounds)], axis=0)
    return agent_steps(cfg) / float(np.median(best))


#: The scaling series' horizon: pursuit-evasion's own (s). A larger team starts in a
#: larger bunch that takes longer to spread (the 200-agent team about 100 s, the
#: 20-agent one about 10 s), and that bunch's receivers hear other relays, so its QoS
#: checks cost more per agent-step: over 120 s the series compares mostly start-up
#: at 200 agents with mostly spread-out work at 20 (kept as a second series).
SCALING_S = 600.0
#: The second series' horizon (s): the mission's start-up only.
STARTUP_S = 120.0


def scaled_world(agents: int, duration_s: float = SCALING_S):
    """pursuit-evasion at the same density: N/4 relays, N/2 sensors, N/4 manipulators,
    the workspace, target and obstacle scaled by sqrt(N / 20); ``duration_s``: s."""
    f = math.sqrt(agents / 20.0)
    side = 100.0 * f
    obstacle = [[x * f, y * f] for x, y in [[45, 12], [70, 16], [72, 40], [50, 36]]]
    return load_config("pursuit-evasion", {
        "team.relays": agents // 4, "team.sensors": agents // 2,
        "team.manipulators": agents - agents // 4 - agents // 2,
        "workspace.width_m": side, "workspace.height_m": side,
        "target.x_m": 60.0 * f, "target.y_m": 65.0 * f, "team.start_radius_m": 10.0 * f,
        "obstacles.large": obstacle, "duration_s": duration_s})


def scaling(duration_s: float = SCALING_S) -> dict:
    """Nanoseconds per agent-step as the team grows at constant density, over
    ``duration_s`` (s) of the mission (the median of three seeds)."""
    out = {}
    for n in SCALING_AGENTS:
        cfg = scaled_world(n, duration_s)
        sec = float(np.median(kernel_seconds(cfg, range(3))))
        out[str(n)] = 1e9 * sec / agent_steps(cfg)
    return out


def floor_script() -> Path | None:
    """The shared floor kernel ``shared/tools/limit_coverage.py``: from
    ``$HETEROSWARM_COVERAGE_FLOOR``, else the nearest ``shared/tools`` above this
    repository (``../shared`` of the main checkout, ``../../shared`` of a worktree)."""
    env = os.environ.get("HETEROSWARM_COVERAGE_FLOOR")
    if env:
        return Path(env)
    for d in Path(__file__).resolve().parents:
        p = d / "shared" / "tools" / "limit_coverage.py"
        if p.is_file():
            return p
    return None


def speed_floor(rounds: int = 2) -> dict[str, float]:
    """Agent-steps per second of the shared floor kernel at each team size it prints
    (``agents=N steps=S agent_steps_per_s=R``), the best of ``rounds`` runs of it in a
    new process (one core; its numba cache makes the later runs compile-free)."""
    script = floor_script()
    if script is None:
        return {}
    best: dict[str, float] = {}
    for _ in range(rounds):
        text = subprocess.check_output([sys.executable, str(script)], text=True)
        for m in re.finditer(r"agents=(\d+) steps=\d+ agent_steps_per_s=([0-9.eE+-]+)", text):
            best[m[1]] = max(best.get(m[1], 0.0), float(m[2]))
    return best


def reference_speedup(steps: int = 150) -> dict:
    """Kernel vs the plain-Python reference on a short pursuit-evasion run."""
    cfg = load_config("pursuit-evasion", {"duration_s": steps * 0.1})
    tk = float(np.median(kernel_seconds(cfg, range(3))))
    t = time.perf_counter()
    run_reference(build_world(cfg, 0))
    tr = time.perf_counter() - t
    n = agent_steps(cfg)
    return {"kernel_agent_steps_per_s": n / tk, "reference_agent_steps_per_s": n / tr,
            "speedup": tr / tk}


#: the closing table's four treatments: (team.kind, radio.power_control)
TEAMS = (("heterogeneous", True), ("heterogeneous", False), ("homogeneous", True),
         ("homogeneous", False))


def run() -> dict:
    """Every figure of this section (bench/run.py collects it). The shared floor runs
    before and after the kernel's timings (the best of both counts), so a ratio to it
    compares runs on the same machine within the same minutes."""
    warm_kernels()
    floor = speed_floor(1)
    large = load_config("coverage-large")
    teams = {f"{kind}, power control {'on' if pc else 'off'}": throughput(
        load_config("pursuit-evasion", {"team.kind": kind, "radio.power_control": pc}),
        range(5)) for kind, pc in TEAMS}
    res: dict = {
        "pursuit_evasion_agent_steps_per_s": teams["heterogeneous, power control on"],
        "teams_agent_steps_per_s": teams,
        "large_agent_steps_per_s": throughput(large, range(3)),
        "ns_per_agent_step_vs_agents": scaling(),
        "ns_per_agent_step_vs_agents_startup": scaling(STARTUP_S),
        "reference": reference_speedup(),
    }
    for n, v in speed_floor(1).items():
        floor[n] = max(floor.get(n, 0.0), v)
    res["floor_agent_steps_per_s"] = floor
    res["floor_script"] = str(floor_script())
    res.update(startup("heteroswarm.abm.coverage.simulate"))
    sc = res["ns_per_agent_step_vs_agents"]
    res["scaling_200_over_20"] = sc["200"] / sc["20"]
    su = res["ns_per_agent_step_vs_agents_startup"]
    res["startup_200_over_20"] = su["200"] / su["20"]
    # the kernel over the shared floor at the floor's team sizes: 20 agents is
    # pursuit-evasion itself, 200 the scaled world of the scaling series
    if floor:
        res["ratio_to_floor"] = {"20": res["pursuit_evasion_agent_steps_per_s"] / floor["20"],
                                 "200": (1e9 / sc["200"]) / floor["200"]}
        res["teams_ratio_to_floor"] = {k: v / floor["20"] for k, v in teams.items()}
        res["pursuit_evasion_floor_share"] = res["ratio_to_floor"]["20"]
        TARGETS["pursuit_evasion_floor_share"] = FLOOR_SHARE
    res["targets"] = {k: {"target": t, "measured": res[k],
                          "met": res[k] <= t if k.startswith("scaling") else res[k] >= t}
                      for k, t in TARGETS.items() if k in res}
    return res


def format_table(res: dict) -> str:
    """The section's figures as printed lines."""
    lines = ["coverage kernel (one core)",
             f"  pursuit-evasion  {res['pursuit_evasion_agent_steps_per_s']:.3g} agent-steps/s",
             f"  coverage-large   {res['large_agent_steps_per_s']:.3g} agent-steps/s",
             "  ns per agent-step vs agents: " + ", ".join(
                 f"{k}: {v:.0f}" for k, v in res["ns_per_agent_step_vs_agents"].items())
             + f"  (200/20: {res['scaling_200_over_20']:.2f}; {SCALING_S:.0f} s)",
             f"  the same over the first {STARTUP_S:.0f} s only (start-up): " + ", ".join(
                 f"{k}: {v:.0f}" for k, v in res["ns_per_agent_step_vs_agents_startup"].items())
             + f"  (200/20: {res['startup_200_over_20']:.2f})"]
    for k, v in res["teams_agent_steps_per_s"].items():
        share = res.get("teams_ratio_to_floor", {}).get(k, math.nan)
        lines.append(f"  pursuit-evasion, {k}: {v:.3g} agent-steps/s, {share:.2f} of the floor")
    if not res["floor_agent_steps_per_s"]:
        lines.append("  shared floor shared/tools/limit_coverage.py not found: no ratios")
    for n, v in res["floor_agent_steps_per_s"].items():
        lines.append(f"  shared floor at {n} agents: {v:.3g} agent-steps/s (same run); "
                     f"kernel / floor {res['ratio_to_floor'][n]:.2f}")
    r = res["reference"]
    lines.append(f"  vs reference: {r['speedup']:.0f}x (reference "
                 f"{r['reference_agent_steps_per_s']:.3g} agent-steps/s)")
    lines.append(f"  first-call compile {res['first_call_compile_s']:.1f} s, "
                 f"cached start-up {res['cached_startup_s']:.1f} s")
    for k, t in res["targets"].items():
        lines.append(f"  target {k}: {t['target']:g} -> {t['measured']:.3g} "
                     f"{'met' if t['met'] else 'NOT met'}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_table(run()))
