"""The drone (DESIGN.md section 3): a closed lawnmower loop flown at constant
speed, and a camera that sees the roundels of clusters in a disk below it and
has the server lay a non-decaying waypoint for each detection."""

import math

import numpy as np

from heteroswarm.abm.foraging.kernels.buckets import sort_ids
from heteroswarm.abm.foraging.kernels.jit import kernel
from heteroswarm.abm.foraging.kernels.layouts import iround
from heteroswarm.abm.foraging.kernels.pheromones import add_pheromone
from heteroswarm.abm.foraging.kernels.state import (
    C_REPORTS_LEFT,
    DR_OFFSET,
    DR_SEG,
    DR_X,
    DR_Y,
    SOURCE_DRONE,
)
from heteroswarm.abm.rng import normal, uniform


@kernel
def move_drone(s, dr):
    """Fly ``drone_speed`` cells along the closed lawnmower loop."""
    path, seg_len, dstate = dr.path, dr.seg_len, dr.state
    nseg = seg_len.shape[0]
    seg = np.int64(dstate[DR_SEG])
    off = dstate[DR_OFFSET] + s.drone_speed
    while off > seg_len[seg]:
        off -= seg_len[seg]
        seg = (seg + 1) % nseg
    dstate[DR_SEG] = seg
    dstate[DR_OFFSET] = off
    frac = off / seg_len[seg]
    dstate[DR_X] = path[seg, 0] + frac * (path[seg + 1, 0] - path[seg, 0])
    dstate[DR_Y] = path[seg, 1] + frac * (path[seg + 1, 1] - path[seg, 1])


@kernel
def drone_look(s, dr, sv, ids, tick, wrng):
    """Detect roundels in the camera disk; lay a waypoint for each detection.

    A roundel at distance r <= Xi is seen with probability exp(-r^2 / 2 phi^2)
    (the paper's Gaussian field, 1 at the centre; one uniform per roundel in
    the disk); the waypoint goes at the drone's reported (noisy: two normals)
    position and never decays. Roundels are tried in index order; only the
    buckets near the drone are searched (``ids``: scratch, int64[M]).
    """
    dstate = dr.state
    px = dstate[DR_X]
    py = dstate[DR_Y]
    bs = s.bucket_size
    bx = np.int64(math.floor((px + 0.5) / bs))
    by = np.int64(math.floor((py + 0.5) / bs))
    reach = np.int64(math.ceil(s.view_radius / bs))
    m = 0
    for yy in range(max(by - reach, 0), min(by + reach, s.nby - 1) + 1):
        for xx in range(max(bx - reach, 0), min(bx + reach, s.nbx - 1) + 1):
            b = yy * s.nbx + xx
            for j in range(dr.bstart[b], dr.bstart[b + 1]):
                ids[m] = dr.bitems[j]
                m += 1
    sort_ids(ids, m)
    r2max = s.view_radius * s.view_radius
    roundels, reports = dr.roundels, dr.reports
    for a in range(m):
        k = ids[a]
        if reports[k] >= s.max_reports:
            continue
        dx = roundels[k, 0] - px
        dy = roundels[k, 1] - py
        r2 = dx * dx + dy * dy
        if r2 > r2max:
            continue
        if uniform(wrng, 0) < math.exp(-r2 / (2.0 * s.phi * s.phi)):
            qx = px
            qy = py
            if s.drone_sigma > 0.0:
                qx += s.drone_sigma * normal(wrng, 0)
                qy += s.drone_sigma * normal(wrng, 0)
            wx = min(max(iround(qx), 0), s.width - 1)
            wy = min(max(iround(qy), 0), s.height - 1)
            add_pheromone(sv, wx, wy, s.waypoint_weight, 0, tick, SOURCE_DRONE)
            reports[k] += 1
            sv.counters[C_REPORTS_LEFT] -= 1
