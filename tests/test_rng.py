"""The portable generator: PCG32 reference vectors, numba == Python, distributions."""

import math

import numpy as np
import pytest
from scipy import stats

from abm import rng


def test_pcg32_matches_the_reference_library_vectors():
    """pcg32_srandom_r(42, 54) gives the reference pcg32-demo output, in numba and Python."""
    expected = [0xA15C02B7, 0x7B47F409, 0xBA1D3330, 0x83D2F293, 0xBFA4784B, 0xCBED606E]
    s = rng.pcg32_seed(42, 54)
    st = rng.streams_array([s])
    py = rng.PCG32(*s)
    assert [int(rng.next_u32(st, 0)) for _ in range(6)] == expected
    assert [py.next_u32() for _ in range(6)] == expected


def test_numba_and_python_draws_are_bit_identical():
    """uniform, normal and randint agree exactly between the kernel and the reference."""
    s = rng.decision_stream(123456789)
    st = rng.streams_array([s])
    py = rng.PCG32(*s)
    for _ in range(3000):
        assert rng.uniform(st, 0) == py.uniform()
        assert rng.normal(st, 0) == py.normal()
        assert rng.randint(st, 0, 17) == py.randint(17)


def test_uniform_is_a_multiple_of_2_pow_minus_24_in_unit_interval():
    st = rng.streams_array([rng.decision_stream(7)])
    u = np.array([rng.uniform(st, 0) for _ in range(20000)])
    assert u.min() >= 0.0 and u.max() < 1.0
    assert np.all(u * 2**24 == np.floor(u * 2**24))
    assert stats.kstest(u, "uniform").pvalue > 1e-3


def test_normal_is_standard_normal():
    """Box-Muller with quarter-turn reduction: KS test against N(0, 1), fixed seed."""
    st = rng.streams_array([rng.decision_stream(99)])
    z = np.array([rng.normal(st, 0) for _ in range(40000)])
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(z.mean()) < 0.03 and abs(z.std() - 1) < 0.02


def test_normal_uses_exactly_two_draws():
    s = rng.decision_stream(5)
    a = rng.PCG32(*s)
    b = rng.PCG32(*s)
    a.normal()
    b.next_u32()
    b.next_u32()
    assert a.state == b.state


def test_cos_reduction_matches_plain_cosine():
    """The quarter-turn reduction computes cos(2 pi k / 2**24) to float64 accuracy."""
    for k in [0, 1, 2**22 - 1, 2**22, 2**23 + 12345, 2**24 - 1, 3 * 2**22 + 7]:
        assert rng._cos_turns24(k) == pytest.approx(math.cos(2 * math.pi * k / 2**24), abs=1e-15)


def test_decision_seed_range():
    with pytest.raises(ValueError):
        rng.decision_stream(2**32)
