"""Statistics of the analysis stage: paired comparisons of two treatments over
common random seeds (the drone on/off, power control on/off, team kinds)."""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

__all__ = ["paired_statistics"]


def paired_statistics(off, on, seed: int = 0, confidence: float = 0.95) -> dict[str, float]:
    """Paired comparison of two samples over common seeds (``off[i]`` and ``on[i]``
    from the same replicate seed).

    The mean difference with a t interval; the ratio of the means with a paired
    bootstrap interval (BCa, 9999 resamples, ``scipy.stats.bootstrap``,
    seeded from ``SeedSequence(seed)``; percentile where BCa is undefined);
    a two-sided Wilcoxon signed-rank p-value (1 when every difference is 0).
    """
    off = np.asarray(off, dtype=float)
    on = np.asarray(on, dtype=float)
    n = len(off)
    d = on - off
    out = {"n": n, "off_mean": float(off.mean()) if n else math.nan,
           "on_mean": float(on.mean()) if n else math.nan,
           "diff": float(d.mean()) if n else math.nan}
    out["diff_ci_low"] = out["diff_ci_high"] = math.nan
    if n >= 2:
        lo, hi = stats.t.interval(confidence, n - 1, loc=d.mean(), scale=stats.sem(d)) \
            if np.std(d) > 0 else (d.mean(), d.mean())
        out["diff_ci_low"], out["diff_ci_high"] = float(lo), float(hi)
    out["ratio"] = out["on_mean"] / out["off_mean"] if n and out["off_mean"] > 0 else math.nan
    out["ratio_ci_low"] = out["ratio_ci_high"] = math.nan
    if n >= 3 and out["off_mean"] > 0 and (np.ptp(off) > 0 or np.ptp(on) > 0):
        def ratio(x, y, axis=-1):
            return np.mean(y, axis=axis) / np.mean(x, axis=axis)

        rng = np.random.default_rng(np.random.SeedSequence(seed))
        ci = None
        for method in ("BCa", "percentile"):
            with np.errstate(divide="ignore", invalid="ignore"):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    res = stats.bootstrap((off, on), ratio, paired=True, vectorized=True,
                                          n_resamples=9999, confidence_level=confidence,
                                          method=method, rng=rng)
            ci = res.confidence_interval
            if np.isfinite(ci.low) and np.isfinite(ci.high):
                break
        out["ratio_ci_low"], out["ratio_ci_high"] = float(ci.low), float(ci.high)
    if n >= 1 and np.any(d != 0):
        out["wilcoxon_p"] = float(stats.wilcoxon(d).pvalue)
    else:
        out["wilcoxon_p"] = 1.0 if n else math.nan
    return out
