"""Run seeded replicates of a foraging world and gather tidy results.

``simulate(config, replicates, seed, jobs)`` runs replicate i from the
SeedSequence child i of ``seed`` (so results do not depend on ``jobs``), in
parallel with joblib's loky backend when ``jobs != 1``, and returns one row
per replicate (:data:`RUN_COLUMNS`) plus, on request, a per-tick trace of
every agent (:data:`TRACE_COLUMNS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from abm.foraging.config import Config
from abm.foraging.kernels.foraging import run_foraging
from abm.foraging.kernels.state import (
    C_DELIVERIES,
    C_LOG,
    D_TICK,
    L_SOURCE,
    SOURCE_DRONE,
    SOURCE_ROBOT,
    STATE_NAMES,
    T_STATE,
    T_X,
    T_Y,
)
from abm.foraging.world import World, build_world, tick_count
from abm.seeding import as_seed_sequence, child
from abm.stats import standard_error

#: Columns of the per-replicate table, with units.
RUN_COLUMNS = {
    "seed": "root seed of the whole simulate call (entropy of its SeedSequence)",
    "replicate": "replicate index; its SeedSequence is child(seed, replicate)",
    "config_hash": "12 hex digits identifying the resolved config and parameters",
    "name": "config name",
    "controller": "rule set of the robots (iant13 or cpfa7)",
    "layout": "tag layout",
    "clusters": "pile sizes of the layout, e.g. '8,8,8,8'",
    "drone": "whether the drone flew",
    "error_model": "sensor error model",
    "robots": "number of ground robots",
    "tags_total": "tags in the arena",
    "duration_s": "simulated time, s",
    "tags_collected": "tags delivered to the nest",
    "tags_per_hour": "tags_collected per hour of simulated time, 1/h",
    "first_delivery_s": "time of the first delivery, s (NaN if none)",
    "delivery_times_s": "time of each delivery, s (list)",
    "robot_pheromones": "pheromone waypoints laid by robots",
    "drone_waypoints": "waypoints laid by the drone",
}

#: Columns of the trace table (``--trace``).
TRACE_COLUMNS = {
    "replicate": "replicate index",
    "tick": "tick index (0-based; the state after that tick)",
    "time_s": "(tick + 1) * tick_s, s",
    "agent": "robot or drone",
    "agent_id": "robot index (0 for the drone)",
    "x_m": "position of the cell centre (robots) or of the drone, m from the arena's corner",
    "y_m": "likewise, m",
    "state": "departing, searching, returning (robots) or flying (drone)",
}


@dataclass(frozen=True)
class RunOutcome:
    """What one run yields, before it is turned into table rows."""

    tags_collected: int
    delivery_ticks: np.ndarray  # int64, tick of each delivery
    robot_pheromones: int
    drone_waypoints: int


def run_world(world: World) -> RunOutcome:
    """Run a freshly built world to its end (in place) and summarise it."""
    run_foraging(*world.kernel_args())
    n = int(world.counters[C_DELIVERIES])
    src = world.plog[: world.counters[C_LOG], L_SOURCE]
    return RunOutcome(
        tags_collected=n,
        delivery_ticks=world.deliv[:n, D_TICK].copy(),
        robot_pheromones=int(np.sum(src == SOURCE_ROBOT)),
        drone_waypoints=int(np.sum(src == SOURCE_DRONE)),
    )


def run_once(config: Config, seed, layout_seed=None) -> RunOutcome:
    """Build and run one world: the unit of work of a GA evaluation."""
    return run_world(build_world(config, seed, layout_seed=layout_seed))


def warm_kernels() -> None:
    """Compile (or load from numba's cache) the kernels once in this process.

    Called before fanning out to workers so that the compiled code is on
    disk before they start, and by benchmarks to time start-up.
    """
    from abm.foraging.config import load_config

    cfg = load_config(None, {"duration_s": 1.0, "tick_s": 0.5, "drone.enabled": True})
    run_world(build_world(cfg, 0))
    run_world(build_world(cfg.with_overrides({"controller": "cpfa7"}), 0))


def _row(config: Config, root_entropy: int, replicate: int, out: RunOutcome) -> dict:
    c = config
    duration = tick_count(c) * c["tick_s"]
    times = (out.delivery_ticks + 1) * c["tick_s"]
    sizes = c["tags.clusters"] if c["tags.layout"] == "clusters" else None
    return {
        "seed": root_entropy,
        "replicate": replicate,
        "config_hash": c.config_hash(),
        "name": c["name"],
        "controller": c["controller"],
        "layout": c["tags.layout"],
        "clusters": ",".join(str(x) for x in sizes) if sizes else "",
        "drone": bool(c["drone.enabled"]),
        "error_model": c["error.model"],
        "robots": int(c["robots.count"]),
        "tags_total": int(c["tags.count"]),
        "duration_s": float(duration),
        "tags_collected": out.tags_collected,
        "tags_per_hour": out.tags_collected / (duration / 3600.0),
        "first_delivery_s": float(times[0]) if len(times) else math.nan,
        "delivery_times_s": [float(t) for t in times],
        "robot_pheromones": out.robot_pheromones,
        "drone_waypoints": out.drone_waypoints,
    }


def _trace_frame(world: World, replicate: int) -> pd.DataFrame:
    tr = world.trace
    ticks, nrob = tr.shape[0], tr.shape[1]
    cell, dt = world.cell_m, world.tick_s
    tick = np.repeat(np.arange(ticks), nrob)
    robots = pd.DataFrame({
        "replicate": replicate,
        "tick": tick,
        "time_s": (tick + 1) * dt,
        "agent": "robot",
        "agent_id": np.tile(np.arange(nrob), ticks),
        "x_m": (tr[:, :, T_X].ravel() + 0.5) * cell,
        "y_m": (tr[:, :, T_Y].ravel() + 0.5) * cell,
        "state": np.asarray(STATE_NAMES)[tr[:, :, T_STATE].ravel()],
    })
    frames = [robots]
    if world.settings.drone_on:
        frames.append(pd.DataFrame({
            "replicate": replicate,
            "tick": np.arange(ticks),
            "time_s": (np.arange(ticks) + 1) * dt,
            "agent": "drone",
            "agent_id": 0,
            "x_m": (world.trace_drone[:, 0].astype(np.float64) + 0.5) * cell,
            "y_m": (world.trace_drone[:, 1].astype(np.float64) + 0.5) * cell,
            "state": "flying",
        }))
    df = pd.concat(frames, ignore_index=True)
    df["agent"] = df["agent"].astype("category")
    df["state"] = pd.Categorical(df["state"], categories=[*STATE_NAMES, "flying"])
    return df


def _replicate(config: Config, root: np.random.SeedSequence, i: int, trace: bool):
    world = build_world(config, child(root, i), trace=trace)
    out = run_world(world)
    return _row(config, int(root.entropy), i, out), (_trace_frame(world, i) if trace else None)


@dataclass
class SimulationResult:
    """Per-replicate rows and, if recorded, the trace."""

    runs: pd.DataFrame
    trace: pd.DataFrame | None
    config: Config
    seed: int

    def summary(self) -> dict:
        """Mean and standard error of tags collected and tags per hour."""
        return summarize(self.runs)

    def provenance(self) -> dict:
        """The config, root seed, versions and commit behind these results."""
        from abm.io import provenance

        return provenance(self.config, self.seed)

    def write(self, runs=None, trace=None) -> None:
        """Write the runs and/or the trace (Parquet or CSV by the name), with provenance."""
        from abm.io import write_table

        meta = self.provenance()
        if runs is not None:
            write_table(self.runs, runs, meta)
        if trace is not None:
            if self.trace is None:
                raise ValueError("no trace was recorded: simulate(..., trace=True)")
            write_table(self.trace, trace, meta)


def summarize(runs: pd.DataFrame) -> dict:
    """Mean and standard error per metric (tags collected, tags per hour)."""
    out: dict = {"replicates": int(len(runs))}
    for col in ("tags_collected", "tags_per_hour"):
        v = runs[col].to_numpy(dtype=float)
        out[col] = {"mean": float(np.mean(v)), "se": float(standard_error(v))}
    return out


def simulate(config: Config, replicates: int = 10, seed=0, jobs: int = 1,
             trace: bool = False, progress: bool | None = None) -> SimulationResult:
    """Run ``replicates`` seeded replicates of ``config``.

    ``seed``: non-negative int (or SeedSequence); ``jobs``: worker processes
    (-1 for all cores); ``trace``: also record every agent per tick;
    ``progress``: a tqdm bar on stderr (None: only on a terminal).
    """
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    if replicates < 1:
        raise ValueError(f"replicates must be at least 1, got {replicates}")
    root = as_seed_sequence(seed)
    warm_kernels()
    idx = range(replicates)
    bar = tqdm(total=replicates, desc=f"simulate {config['name']}", unit="run",
               disable=None if progress is None else not progress, leave=False)
    results = []
    if jobs == 1:
        for i in idx:
            results.append(_replicate(config, root, i, trace))
            bar.update()
    else:
        par = Parallel(n_jobs=jobs, backend="loky", return_as="generator")
        for res in par(delayed(_replicate)(config, root, i, trace) for i in idx):
            results.append(res)
            bar.update()
    bar.close()
    runs = pd.DataFrame([r[0] for r in results], columns=list(RUN_COLUMNS))
    tr = pd.concat([r[1] for r in results], ignore_index=True) if trace else None
    return SimulationResult(runs=runs, trace=tr, config=config, seed=int(root.entropy))
