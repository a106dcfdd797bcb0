"""The paper's test-bed comparison (Bezzo et al. section 4.3, Fig. 3b):
tags collected per hour with and without the drone, for one cluster of 32
and four clusters of 8.

Each treatment runs the same replicate seeds (common random numbers), so
drone on and off meet the same tag layouts.
"""

from __future__ import annotations

import pandas as pd

from abm.foraging.config import Config
from abm.foraging.simulate import simulate, summarize

LAYOUTS = {"1 x 32": [32], "4 x 8": [8, 8, 8, 8]}


def drone_comparison(config: Config, replicates: int = 20, seed: int = 0, jobs: int = 1,
                     layouts: dict[str, list[int]] | None = None) -> pd.DataFrame:
    """Run every layout with the drone off and on; return all replicate rows.

    ``config`` gives the world and parameters (normally the ``testbed``
    preset); the layouts replace its ``tags.clusters``. Rows carry a
    ``treatment`` column ("1 x 32", ...) beside the usual run columns.
    """
    frames = []
    for name, clusters in (layouts or LAYOUTS).items():
        for drone in (False, True):
            cfg = config.with_overrides({"tags.layout": "clusters", "tags.clusters": clusters,
                                         "drone.enabled": drone})
            runs = simulate(cfg, replicates=replicates, seed=seed, jobs=jobs).runs
            runs.insert(0, "treatment", name)
            frames.append(runs)
    return pd.concat(frames, ignore_index=True)


def comparison_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard error of tags per hour per treatment, drone off/on, and the ratio."""
    rows = []
    for name, grp in runs.groupby("treatment", sort=False):
        off = summarize(grp[~grp["drone"]])
        on = summarize(grp[grp["drone"]])
        off_mean, on_mean = off["tags_per_hour"]["mean"], on["tags_per_hour"]["mean"]
        rows.append({
            "treatment": name,
            "replicates": off["replicates"],
            "off_mean": off_mean, "off_se": off["tags_per_hour"]["se"],
            "on_mean": on_mean, "on_se": on["tags_per_hour"]["se"],
            "ratio": on_mean / off_mean if off_mean > 0 else float("nan"),
            "first_off_s": float(grp.loc[~grp["drone"], "first_delivery_s"].mean()),
            "first_on_s": float(grp.loc[grp["drone"], "first_delivery_s"].mean()),
        })
    return pd.DataFrame(rows)


def format_comparison(table: pd.DataFrame) -> str:
    """The comparison as a small text table (tags per hour, mean ± SE; mean
    time of the first delivery)."""
    lines = [f"{'tags per hour':<14}{'drone off':>16}{'drone on':>16}{'on/off':>9}"
             f"{'first delivery off / on':>26}"]
    for r in table.itertuples():
        lines.append(f"{r.treatment:<14}{r.off_mean:>9.1f} ± {r.off_se:<4.1f}"
                     f"{r.on_mean:>9.1f} ± {r.on_se:<4.1f}{r.ratio:>9.2f}"
                     f"{r.first_off_s:>15.0f} s / {r.first_on_s:.0f} s")
    return "\n".join(lines)
