"""The portable random generator shared by the kernel, the Python reference
and the robot firmware (DESIGN.md section 4).

PCG32 (O'Neill 2014, XSH-RR 64/32; the ``pcg32_srandom_r`` seeding of the
reference C library), with two derived draws chosen so that a 32-bit float
machine (the AVR) reproduces them:

* ``uniform``: ``(u32 >> 8) * 2**-24``, a multiple of 2**-24 in [0, 1), exact
  in both float32 and float64;
* ``normal``: Box-Muller from two uniforms, ``sqrt(-2 ln(1 - u1))`` times
  ``cos(2 pi u2)``; the cosine is evaluated after an exact quarter-turn range
  reduction on the integer bits of ``u2`` so that float32 keeps ~1e-7
  absolute accuracy. Always exactly two 32-bit draws per normal, no caching.

A stream's state is two uint64 words (state, increment) kept in a row of a
``uint64[:, 2]`` array, so the kernel carries many streams in one array.

Seeding: every stream comes from a ``numpy.random.SeedSequence``
(:func:`stream_from_seedseq`); a robot's decision stream comes from one
64-bit integer (:func:`decision_stream`), which is what the firmware's
``seed,<n>`` command takes. 64 bits because a paper-scale GA seeds about
480 000 robot streams: 32-bit seeds would collide about 27 times (birthday
bound n(n-1)/2 / 2**32), 64-bit ones with probability about 6e-9.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

MULT = 6364136223846793005
MASK64 = (1 << 64) - 1
#: PCG sequence selector for robot decision streams (firmware ``seed,<n>``).
DECISION_STREAM = 0x68657465  # "hete"

_MULT = np.uint64(MULT)
_U8 = np.uint64(8)
_U18 = np.uint64(18)
_U27 = np.uint64(27)
_U59 = np.uint64(59)
_U32 = np.uint64(32)
_INV24 = 1.0 / 16777216.0
_INV22 = 1.0 / 4194304.0
_HALF_PI = 0.5 * math.pi


# ---------------------------------------------------------------- seeding --
def pcg32_seed(initstate: int, initseq: int) -> tuple[int, int]:
    """(state, inc) of PCG32 seeded as ``pcg32_srandom_r(initstate, initseq)``."""
    inc = ((initseq << 1) | 1) & MASK64
    state = (inc) & MASK64  # state = 0; step()
    state = (state + initstate) & MASK64
    state = (state * MULT + inc) & MASK64
    return state, inc


def stream_from_seedseq(ss: np.random.SeedSequence) -> tuple[int, int]:
    """A PCG32 stream (state, inc) drawn from a SeedSequence (128 bits)."""
    w = [int(x) for x in ss.generate_state(4, dtype=np.uint32)]
    return pcg32_seed(w[0] | (w[1] << 32), w[2] | (w[3] << 32))


def decision_seed_from_seedseq(ss: np.random.SeedSequence) -> int:
    """A 64-bit robot decision seed (what the firmware's ``seed,<n>`` takes):
    words 0 and 1 of ``ss.generate_state(2, uint32)``, word 0 the low half,
    which is also ``ss.generate_state(1, uint64)[0]``."""
    w = ss.generate_state(2, dtype=np.uint32)
    return int(w[0]) | (int(w[1]) << 32)


def decision_stream(seed: int) -> tuple[int, int]:
    """The decision stream of a robot seeded with the integer ``seed`` in
    [0, 2**64): PCG32 with initstate = seed, initseq = DECISION_STREAM."""
    # bool and float are refused, not truncated: a seed is an exact integer
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"decision seed must be an integer in [0, 2**64), got {seed!r}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"decision seed must be in [0, 2**64), got {seed}")
    return pcg32_seed(int(seed), DECISION_STREAM)


def streams_array(streams) -> np.ndarray:
    """Pack (state, inc) pairs into the kernel's ``uint64[n, 2]`` layout."""
    arr = np.zeros((len(streams), 2), dtype=np.uint64)
    for i, (s, inc) in enumerate(streams):
        arr[i, 0] = np.uint64(s)
        arr[i, 1] = np.uint64(inc)
    return arr


# ------------------------------------------------------------ numba draws --
@nb.njit(cache=True, inline="always")
def next_u32(st, i):
    """Advance stream ``i`` of ``st`` (uint64[n, 2]) and return a uint32."""
    old = st[i, 0]
    st[i, 0] = old * _MULT + st[i, 1]
    xs = np.uint32(((old >> _U18) ^ old) >> _U27)
    rot = np.uint32(old >> _U59)
    return np.uint32((xs >> rot) | (xs << ((np.uint32(32) - rot) & np.uint32(31))))


@nb.njit(cache=True, inline="always")
def uniform(st, i):
    """A float in [0, 1), a multiple of 2**-24 (one 32-bit draw)."""
    return (next_u32(st, i) >> np.uint32(8)) * _INV24


@nb.njit(cache=True, inline="always")
def randint(st, i, n):
    """An integer in [0, n) by the multiply-shift map (one 32-bit draw)."""
    return np.int64((np.uint64(next_u32(st, i)) * np.uint64(n)) >> _U32)


@nb.njit(cache=True)
def _cos_turns24(k):
    """cos(2 pi k / 2**24) for an integer k in [0, 2**24), by quarter turns."""
    q = k >> 22
    a = (k & 0x3FFFFF) * _INV22 * _HALF_PI
    if q == 0:
        return math.cos(a)
    elif q == 1:
        return -math.sin(a)
    elif q == 2:
        return -math.cos(a)
    return math.sin(a)


@nb.njit(cache=True)
def normal(st, i):
    """A standard normal draw (Box-Muller, exactly two 32-bit draws)."""
    u1 = 1.0 - uniform(st, i)  # in (0, 1]
    k = np.int64(next_u32(st, i) >> np.uint32(8))
    return math.sqrt(-2.0 * math.log(u1)) * _cos_turns24(k)


# ---------------------------------------------------------- pure Python ---
class PCG32:
    """The same generator in plain Python (reference implementation, tests)."""

    __slots__ = ("state", "inc")

    def __init__(self, state: int, inc: int):
        self.state = int(state) & MASK64
        self.inc = int(inc) & MASK64

    @classmethod
    def from_seed(cls, initstate: int, initseq: int) -> "PCG32":
        return cls(*pcg32_seed(initstate, initseq))

    def next_u32(self) -> int:
        old = self.state
        self.state = (old * MULT + self.inc) & MASK64
        xs = (((old >> 18) ^ old) >> 27) & 0xFFFFFFFF
        rot = old >> 59
        return ((xs >> rot) | (xs << ((32 - rot) & 31))) & 0xFFFFFFFF

    def uniform(self) -> float:
        return (self.next_u32() >> 8) * _INV24

    def randint(self, n: int) -> int:
        return (self.next_u32() * n) >> 32

    def normal(self) -> float:
        u1 = 1.0 - self.uniform()
        k = self.next_u32() >> 8
        q = k >> 22
        a = (k & 0x3FFFFF) * _INV22 * _HALF_PI
        if q == 0:
            c = math.cos(a)
        elif q == 1:
            c = -math.sin(a)
        elif q == 2:
            c = -math.cos(a)
        else:
            c = math.sin(a)
        return math.sqrt(-2.0 * math.log(u1)) * c
