"""Paired statistics: Student's t for the difference, bootstrap coverage of the ratio."""

import numpy as np
import pytest
from scipy import stats

from heteroswarm.analysis.stats import paired_statistics


def test_the_paired_difference_interval_is_students_t():
    rng = np.random.default_rng(np.random.SeedSequence(1))
    off = rng.normal(10, 2, 25)
    on = off * 1.3 + rng.normal(0, 1, 25)
    s = paired_statistics(off, on)
    d = on - off
    half = stats.t.ppf(0.975, 24) * d.std(ddof=1) / np.sqrt(25)
    assert s["diff_ci_low"] == pytest.approx(d.mean() - half)
    assert s["diff_ci_high"] == pytest.approx(d.mean() + half)
    assert s["ratio"] == pytest.approx(on.mean() / off.mean())
    assert s["wilcoxon_p"] < 1e-3


def test_the_ratio_interval_covers_the_true_ratio_about_95_percent_of_the_time():
    """Paired samples whose means are in ratio 2 exactly: the bootstrap CI should
    contain 2 in about 95 % of datasets (binomial test, fixed seeds)."""
    hits, n_sets = 0, 80
    for k in range(n_sets):
        rng = np.random.default_rng(np.random.SeedSequence([5, k]))
        base = rng.gamma(4.0, 5.0, 30)  # a layout's difficulty, shared by the pair
        off = rng.poisson(base)
        on = rng.poisson(2.0 * base)
        s = paired_statistics(off, on, seed=k)
        # the sample's own true ratio is 2 in expectation: test against the population
        hits += s["ratio_ci_low"] <= 2.0 <= s["ratio_ci_high"]
    assert stats.binomtest(hits, n_sets, 0.95).pvalue > 1e-3 and hits >= 0.85 * n_sets


def test_identical_samples_have_no_difference():
    s = paired_statistics([3, 4, 5], [3, 4, 5])
    assert s["diff"] == 0 and s["wilcoxon_p"] == 1.0 and s["ratio"] == 1.0


def test_the_shared_standard_error_is_scipys_sem():
    """``heteroswarm.abm.stats`` computes it with numpy (scipy.stats is slow to import);
    scipy.stats.sem is the oracle, along either axis, and n < 2 gives NaN."""
    from heteroswarm.abm.stats import mean_se, standard_error

    x = np.random.default_rng(np.random.SeedSequence(7)).gamma(2.0, 3.0, (5, 9))
    for axis in (0, 1, -1):
        np.testing.assert_allclose(standard_error(x, axis=axis), stats.sem(x, axis=axis),
                                   rtol=1e-12)
    assert mean_se(x[0]) == pytest.approx({"mean": x[0].mean(), "se": stats.sem(x[0]), "n": 9})
    assert np.isnan(standard_error([3.0]))
    assert np.isnan(standard_error(x[:1], axis=0)).all()
