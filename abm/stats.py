"""Summary statistics shared by the worlds, the GA and the analysis.

No numba here: importing this compiles nothing.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mean_se", "standard_error"]


def standard_error(values, axis: int = -1):
    """Standard error of the mean along ``axis`` (SD with n - 1, over sqrt(n), as
    ``scipy.stats.sem``); NaN when there are fewer than two values."""
    # numpy, not scipy.stats: importing scipy.stats costs every command ~1.3 s of CPU
    values = np.asarray(values, dtype=float)
    n = values.shape[axis]
    if n < 2:
        return np.full(np.delete(values.shape, axis % values.ndim), np.nan)[()]
    return np.std(values, axis=axis, ddof=1) / np.sqrt(n)


def mean_se(values) -> dict:
    """``{"mean", "se", "n"}`` of a 1-D sample (se is NaN for n < 2)."""
    v = np.ravel(np.asarray(values, dtype=float))
    return {"mean": float(np.mean(v)), "se": float(standard_error(v)), "n": int(v.size)}
