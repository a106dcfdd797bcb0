"""Obstacle edges near an agent inside numba (paper section 3.1, eq. conob): the
candidate segments of a grid cell, the clearance a step must keep, the
straight-move filter and the ray fan's repulsion. Shared by the control laws,
the motion filters and the evader (:mod:`~heteroswarm.abm.coverage.kernels.laws`,
:mod:`~heteroswarm.abm.coverage.kernels.motion`)."""

import math

import numba as nb

from heteroswarm.abm.coverage.kernels.geometry import motion_hit, point_segment_dist2
from heteroswarm.abm.coverage.kernels.sensing import ray_fan, repulsion


@nb.njit(cache=True, _nrt=False, inline="always")
def seg_candidates(x, y, s, sg_start, sg_items, walls_only, cand):
    """Segments within laser range of the grid cell holding (x, y), into ``cand``;
    returns how many. Walls are rows 0-3 of the segment array."""
    cx = min(max(int(math.floor(x / s.sg_cell)), 0), s.sgx - 1)
    cy = min(max(int(math.floor(y / s.sg_cell)), 0), s.sgy - 1)
    c = cy * s.sgx + cx
    nc = 0
    for q in range(sg_start[c], sg_start[c + 1]):
        seg = sg_items[q]
        if walls_only and seg >= 4:
            continue
        cand[nc] = seg
        nc += 1
    return nc


@nb.njit(cache=True, _nrt=False)
def required_clearance(x, y, segs, cand, nc, clearance):
    """min(clearance, the current distance to the nearest candidate edge), squared."""
    best = clearance * clearance
    for c in range(nc):
        q = cand[c]
        d2 = point_segment_dist2(x, y, segs[q, 0], segs[q, 1], segs[q, 2], segs[q, 3])
        if d2 < best:
            best = d2
    return best


@nb.njit(cache=True, _nrt=False)
def clear_path(x, y, ex, ey, segs, cand, nc, req2):
    """The straight move x -> e crosses no candidate edge and ends >= sqrt(req2) from all."""
    dx = ex - x
    dy = ey - y
    for c in range(nc):
        q = cand[c]
        if motion_hit(x, y, dx, dy, segs[q, 0], segs[q, 1], segs[q, 2], segs[q, 3]) <= 1.0:
            return False
        if point_segment_dist2(ex, ey, segs[q, 0], segs[q, 1], segs[q, 2], segs[q, 3]) < req2:
            return False
    return True


@nb.njit(cache=True, _nrt=False)
def line_filter(x, y, tx, ty, segs, cand, nc, req2):
    """Fraction s in [0, 1] of the straight move x -> t that stays clear of the edges."""
    dx = tx - x
    dy = ty - y
    sc = 1.0
    for c in range(nc):
        q = cand[c]
        h = motion_hit(x, y, dx, dy, segs[q, 0], segs[q, 1], segs[q, 2], segs[q, 3])
        if h < sc:
            sc = h
    if sc < 1.0:
        sc *= 0.999
    for _ in range(12):
        if clear_path(x, y, x + sc * dx, y + sc * dy, segs, cand, nc, req2):
            return sc
        sc *= 0.5
    return 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def obstacle_accel(x, y, c0, s0, s, eta, fan, segs, cand, nc):
    """Repulsion of eq. (conob) sensed by the ray fan of an agent at (x, y) with heading
    cosine and sine (c0, s0) (m/s^2)."""
    if nc == 0:
        return 0.0, 0.0
    rho, gx, gy = ray_fan(x, y, c0, s0, fan, s.laser_range, segs, cand, nc)
    if rho == math.inf:
        return 0.0, 0.0
    return repulsion(rho, gx, gy, eta, s.laser_min, s.laser_range)
