"""The paper's experiments, as :class:`analysis.reproduce.Experiment` s.

* :class:`Collection`: the test bed's collection rate with and without the
  drone, one cluster of 32 and four of 8 (paper section 4.3, Fig. 3b).
* :class:`GACurves`: the GA that evolves the robots' parameters (paper
  section 4; iAnt-Sim's GA at paper scale, ``iant2013`` on ``iant-sim``).

Sizes: the full run uses paper-scale settings (at least 30 replicates per
treatment; the GA at 100 x 100 x 8); ``quick`` the same code paths, smaller.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from analysis.experiment import Claim, Experiment, Settings

__all__ = ["EXPERIMENTS", "Collection", "GACurves", "paired_ratio"]


def _fmt(mean: float, se: float, n: int, digits: int = 1) -> str:
    return f"{mean:.{digits}f} ± {se:.{digits}f} (n = {n})"


def paired_ratio(off: np.ndarray, on: np.ndarray, seed: int = 0,
                 confidence: float = 0.95) -> dict[str, float]:
    """mean(on) / mean(off) over paired replicates, with a paired bootstrap CI (BCa,
    ``scipy.stats.bootstrap``) and the Wilcoxon signed-rank p-value of on - off."""
    off = np.asarray(off, dtype=float)
    on = np.asarray(on, dtype=float)
    ratio = on.mean() / off.mean() if off.mean() > 0 else float("nan")
    low = high = float("nan")
    if len(off) >= 3 and off.mean() > 0 and np.ptp(np.concatenate([off, on])) > 0:
        res = stats.bootstrap((off, on), lambda a, b: np.mean(b) / np.mean(a), paired=True,
                              vectorized=False, n_resamples=2000, confidence_level=confidence,
                              rng=np.random.default_rng(seed))
        low, high = (float(v) for v in res.confidence_interval)
    diff = on - off
    p = float(stats.wilcoxon(diff).pvalue) if np.any(diff != 0) else 1.0
    return {"ratio": float(ratio), "ci_low": low, "ci_high": high, "wilcoxon_p": p,
            "n": int(len(off))}


class Collection(Experiment):
    """Tags per hour on the test bed, drone off and on (common replicate seeds)."""

    name = "fig1_collection"
    title = "Tags collected per hour with and without the drone (paper Fig. 3b)"
    layouts = {"1 x 32": [32], "4 x 8": [8, 8, 8, 8]}

    @staticmethod
    def replicates(settings: Settings) -> int:
        return 10 if settings.quick else 50

    def configs(self):
        from abm.foraging.config import load_config

        base = load_config("testbed")
        return {(name, drone): base.with_overrides({"tags.layout": "clusters",
                                                    "tags.clusters": clusters,
                                                    "drone.enabled": drone})
                for name, clusters in self.layouts.items() for drone in (False, True)}

    def key(self, settings):
        return {"config_hashes": sorted(c.config_hash() for c in self.configs().values()),
                "seed": settings.seed, "replicates": self.replicates(settings)}

    def run(self, settings, out, say):
        from abm.foraging.config import load_config
        from analysis.compare import comparison_table, drone_comparison

        n = self.replicates(settings)
        say(f"  test bed, {n} replicates per treatment, drone off and on")
        runs = drone_comparison(load_config("testbed"), replicates=n, seed=settings.seed,
                                jobs=settings.jobs, layouts=self.layouts)
        table = comparison_table(runs)
        paired = []
        for name, grp in runs.groupby("treatment", sort=False):
            off = grp[~grp.drone].sort_values("replicate").tags_per_hour.to_numpy()
            on = grp[grp.drone].sort_values("replicate").tags_per_hour.to_numpy()
            paired.append({"treatment": name, **paired_ratio(off, on, settings.seed)})
        table = table.merge(pd.DataFrame(paired).drop(columns="ratio"), on="treatment")
        return {"table": table, "runs": runs}

    def figure(self, tables):
        from analysis.figures import collection_bars

        return collection_bars(tables["table"])

    def claims(self, tables):
        out = []
        for r in tables["table"].itertuples():
            out.append(Claim(
                claim=f"the drone more than doubles the collection rate ({r.treatment})",
                paper="ratio > 2 (3 replicates)",
                ours=(f"ratio {r.ratio:.2f} [95 % CI {r.ci_low:.2f}, {r.ci_high:.2f}]; off "
                      f"{_fmt(r.off_mean, r.off_se, r.replicates)}, on "
                      f"{_fmt(r.on_mean, r.on_se, r.replicates)} tags/h"),
                holds=bool(r.ratio > 2.0),
                note=f"Wilcoxon p = {r.wilcoxon_p:.2g}"))
        return out


class GACurves(Experiment):
    """The robots' GA (iAnt-Sim 2013's, on its world): fitness per generation."""

    name = "fig5_ga"
    title = "GA fitness per generation: best and mean ± SD"

    @staticmethod
    def ga(settings: Settings):
        from evolve.presets import ga_preset

        if settings.quick:
            return ga_preset("iant2013").replace(population=12, generations=4, evaluations=2,
                                                 post_evaluations=20)
        return ga_preset("iant2013").replace(post_evaluations=200)

    @staticmethod
    def world(settings: Settings):
        from abm.foraging.config import load_config

        return load_config("iant-sim", {"duration_s": 600.0} if settings.quick else None)

    def key(self, settings):
        return {"config_hashes": [self.world(settings).config_hash()],
                "ga": self.ga(settings).as_dict(), "seed": settings.seed}

    def run(self, settings, out, say):
        from evolve.foraging import ForagingObjective
        from evolve.loop import evolve
        from evolve.rundir import load_run

        ga, world = self.ga(settings), self.world(settings)
        run_dir = Path(out) / "ga-foraging"
        say(f"  foraging GA: {ga.name} on iant-sim, {ga.population} x {ga.generations} x "
            f"{ga.evaluations}, run directory {run_dir}")
        result = evolve(ForagingObjective(world), ga, settings.seed, jobs=settings.jobs,
                        run_dir=run_dir, resume=None, progress=False)
        if result.interrupted is not None:
            raise KeyboardInterrupt
        run = load_run(run_dir)
        gens = run.generations.assign(run="foraging (iant2013, iant-sim)",
                                      unit="tags collected per run")
        first = run.evaluations[run.evaluations.generation == 0].fitness.to_numpy()
        best = result.state.post["best"]["scores"]
        post = pd.DataFrame({"run": "foraging (iant2013, iant-sim)",
                             "genome": ["random (generation 0)"] * len(first)
                             + ["evolved best"] * len(best),
                             "score": np.concatenate([first, best])})
        return {"generations": gens, "scores": post}

    def figure(self, tables):
        from analysis.figures import ga_curves

        gens = tables["generations"]
        runs = {label: grp for label, grp in gens.groupby("run", sort=False)}
        units = {label: grp.unit.iloc[0] for label, grp in gens.groupby("run", sort=False)}
        return ga_curves(runs, units)

    def claims(self, tables):
        out = []
        for label, grp in tables["scores"].groupby("run", sort=False):
            rnd = grp[grp.genome == "random (generation 0)"].score.to_numpy()
            best = grp[grp.genome == "evolved best"].score.to_numpy()
            test = stats.mannwhitneyu(best, rnd, alternative="greater")
            out.append(Claim(
                claim=f"the GA evolves better parameters than random ones ({label})",
                paper="evolved parameters (no value given)",
                ours=(f"best {_fmt(best.mean(), stats.sem(best), len(best))} vs random "
                      f"{_fmt(rnd.mean(), stats.sem(rnd), len(rnd))}"),
                holds=bool(test.pvalue < 0.01), note=f"Mann-Whitney p = {test.pvalue:.2g}"))
        return out


#: The experiments in the report's order.
EXPERIMENTS = [Collection, GACurves]
