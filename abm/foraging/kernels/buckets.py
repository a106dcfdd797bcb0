"""Grid buckets for lookups by position: which roundels the drone's camera may
see, which items lie near a robot, which robots lie near another.

Static points (roundels, items) go in CSR buckets: bucket b holds
``items[starts[b]:starts[b + 1]]``, in ascending index order. Bucket (i, j)
covers cells [i size - 0.5, (i + 1) size - 0.5) along x (likewise y); points
beyond the grid go to its edge buckets.
"""

import math

import numpy as np

from heteroswarm.abm.foraging.kernels.jit import kernel


@kernel(inline="always")
def sort_ids(ids, m):
    """Sort ``ids[:m]`` ascending in place (insertion sort: the candidates of one
    look are few), so they are visited in index order whatever the buckets hold."""
    for a in range(1, m):
        v = ids[a]
        c = a - 1
        while c >= 0 and ids[c] > v:
            ids[c + 1] = ids[c]
            c -= 1
        ids[c + 1] = v


@kernel(inline="always")
def bucket_axis(v, size, n):
    """The bucket index along one axis of coordinate ``v`` (cells), clipped to [0, n)."""
    b = np.int64(math.floor((v + 0.5) / size))
    return min(max(b, 0), n - 1)


@kernel
def fill_buckets(xy, size, nbx, nby, starts, items):
    """Fill the CSR buckets ``starts`` (int64[nbx nby + 1]) and ``items`` (int64[N])
    with the points ``xy`` (float64[N, 2], cells) on a grid of ``size`` cells."""
    starts[:] = 0
    n = xy.shape[0]
    for k in range(n):
        b = bucket_axis(xy[k, 1], size, nby) * nbx + bucket_axis(xy[k, 0], size, nbx)
        starts[b + 1] += 1
    for b in range(nbx * nby):
        starts[b + 1] += starts[b]
    for k in range(n):  # ascending k: each bucket's items in index order
        b = bucket_axis(xy[k, 1], size, nby) * nbx + bucket_axis(xy[k, 0], size, nbx)
        items[starts[b]] = k
        starts[b] += 1
    for b in range(nbx * nby, 0, -1):  # the fill moved each start to the next one's
        starts[b] = starts[b - 1]
    starts[0] = 0
