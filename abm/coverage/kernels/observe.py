"""What the agents see and what a step records, inside numba (paper sections
3.3-3.5): fields of view and relay cameras (detections), the events of a step
(capture, caught manipulators, D reached), the coverage stamps and the trace.
A generalist (the homogeneous team) watches for the evader as a sensor does and
for D as a manipulator does."""

import math

import numba as nb
import numpy as np

from heteroswarm.abm.coverage.kernels.raster import stamp_disk, stamp_sector
from heteroswarm.abm.coverage.kernels.sensing import (
    NEAR_HALF,
    OUTSIDE,
    disk_detection,
    in_sector,
    sector_detection,
)
from heteroswarm.abm.coverage.kernels.state import (
    BICYCLE,
    BODY,
    C_CAPTURE_STEP,
    C_CAUGHT,
    C_RELAY_EVADER_STEP,
    C_RELAY_TARGET_STEP,
    C_TARGET_STEP,
    CT,
    E_CAPTURED,
    E_MODE,
    E_X,
    E_Y,
    GENERALIST,
    KIND,
    M_CAPTURED,
    M_DISABLED,
    M_HOLD,
    M_MANIPULATE,
    M_PURSUIT,
    MANIPULATOR,
    MODE,
    PARENT,
    SEEN_D,
    SENSOR,
    SINR,
    ST,
    TH,
    TRACK,
    VX,
    VY,
    V,
    X,
    Y,
)
from heteroswarm.abm.rng import uniform


@nb.njit(cache=True, _nrt=False, inline="always")
def sense(t, s, st):
    """Fields of view and relay cameras; detection draws from each agent's stream."""
    af = st.af
    ai = st.ai
    ev = st.ev
    counters = st.counters
    astreams = st.astreams
    nh = s.n_hub
    ev_on = s.evader_on and ev[E_CAPTURED] == 0.0
    if not s.ground_team:
        for b in range(nh):
            if ev_on and counters[C_RELAY_EVADER_STEP] < 0:
                pr = disk_detection(ev[E_X], ev[E_Y], af[b, X], af[b, Y], s.relay_view,
                                    s.relay_sigma)
                if pr > 0.0 and uniform(astreams, b) < pr:
                    counters[C_RELAY_EVADER_STEP] = t
            if counters[C_RELAY_TARGET_STEP] < 0:
                pr = disk_detection(s.target_x, s.target_y, af[b, X], af[b, Y], s.relay_view,
                                    s.relay_sigma)
                if pr > 0.0 and uniform(astreams, b) < pr:
                    counters[C_RELAY_TARGET_STEP] = t
    for k in range(0 if s.mesh else nh, s.n):
        kind = ai[k, KIND]
        if kind == SENSOR or kind == GENERALIST:
            if not ev_on:
                ai[k, TRACK] = 0
            else:
                where = in_sector(ev[E_X], ev[E_Y], af[k, X], af[k, Y], af[k, CT], af[k, ST],
                                  s.view_cos, s.view_min, s.view_range)
                if ai[k, TRACK] == 1:
                    if where == OUTSIDE:
                        ai[k, TRACK] = 0
                elif where != OUTSIDE:
                    pr = sector_detection(ev[E_X], ev[E_Y], af[k, X], af[k, Y], af[k, CT],
                                          af[k, ST], s.view_min, s.view_range, s.view_sigma)
                    if uniform(astreams, k) < pr:
                        ai[k, TRACK] = 1
        if kind == MANIPULATOR or kind == GENERALIST:
            # a manipulator's TRACK, a generalist's SEEN_D: it has seen D
            col = TRACK if kind == MANIPULATOR else SEEN_D
            if ai[k, col] == 1 or ai[k, MODE] == M_DISABLED or ai[k, MODE] == M_HOLD:
                continue
            where = in_sector(s.target_x, s.target_y, af[k, X], af[k, Y], af[k, CT], af[k, ST],
                              s.view_cos, s.view_min, s.view_range)
            if where != OUTSIDE:
                pr = sector_detection(s.target_x, s.target_y, af[k, X], af[k, Y], af[k, CT],
                                      af[k, ST], s.view_min, s.view_range, s.view_sigma)
                if uniform(astreams, k) < pr:
                    ai[k, col] = 1


@nb.njit(cache=True, _nrt=False, inline="always")
def events(t, s, st):
    """Capture of the evader, manipulators caught, D reached (state after step t)."""
    af = st.af
    ai = st.ai
    ev = st.ev
    counters = st.counters
    nh = s.n_hub
    first = 0 if s.mesh else nh
    if s.evader_on and ev[E_CAPTURED] == 0.0:
        for k in range(first, s.n):
            if (ai[k, KIND] == SENSOR or ai[k, KIND] == GENERALIST) and ai[k, MODE] == M_PURSUIT:
                if in_sector(ev[E_X], ev[E_Y], af[k, X], af[k, Y], af[k, CT], af[k, ST], s.view_cos,
                             s.view_min, s.view_range) == NEAR_HALF:
                    ev[E_CAPTURED] = 1.0
                    ev[E_MODE] = M_CAPTURED
                    counters[C_CAPTURE_STEP] = t
                    break
    if s.evader_on and ev[E_CAPTURED] == 0.0:
        c2 = s.catch_r * s.catch_r
        for k in range(nh, s.n):
            if ai[k, KIND] == MANIPULATOR and ai[k, MODE] != M_DISABLED and ai[k, MODE] != M_HOLD:
                dx = af[k, X] - ev[E_X]
                dy = af[k, Y] - ev[E_Y]
                if dx * dx + dy * dy <= c2:
                    ai[k, MODE] = M_DISABLED
                    ai[k, TRACK] = 0
                    counters[C_CAUGHT] += 1
    g2 = s.grasp_tol * s.grasp_tol
    for k in range(first, s.n):
        if ai[k, KIND] != SENSOR and ai[k, MODE] == M_MANIPULATE:
            dx = af[k, X] + s.reach * af[k, CT] - s.target_x
            dy = af[k, Y] + s.reach * af[k, ST] - s.target_y
            if dx * dx + dy * dy <= g2:
                ai[k, MODE] = M_HOLD
                if counters[C_TARGET_STEP] < 0:
                    counters[C_TARGET_STEP] = t


@nb.njit(cache=True, _nrt=False, inline="always")
def stamp_all(step, s, st, ar):
    """Stamp every ground agent's field of view of the state ``step`` (and, every
    ``camera_every`` states, the relays' camera disks); returns (new cells ever seen,
    cells seen now, new cells ever under a relay camera at a sampled state)."""
    af = st.af
    free = ar.free
    stamp = st.stamp
    rstamp = st.rstamp
    ever = 0
    now = 0
    first = 0 if s.ground_team else s.n_hub
    for k in range(first, s.n):
        e, w = stamp_sector(af[k, X], af[k, Y], af[k, CT], af[k, ST], s.view_half, s.view_cos,
                            s.view_min, s.view_range, s.cell, stamp, free, step)
        ever += e
        now += w
    rever = 0
    if not s.ground_team and step % s.camera_every == 0:
        cam = st.camera
        for b in range(s.n_hub):
            # after the first sample only the rim the disk moved into can hold new cells
            inner = -1.0
            if step > 0:
                dx = af[b, X] - cam[b, 0]
                dy = af[b, Y] - cam[b, 1]
                inner = s.relay_view - math.sqrt(dx * dx + dy * dy)
            e, w = stamp_disk(af[b, X], af[b, Y], s.relay_view, s.cell, rstamp, free, step, inner)
            rever += e
            cam[b, 0] = af[b, X]
            cam[b, 1] = af[b, Y]
    return ever, now, rever


@nb.njit(cache=True, _nrt=False)
def record(t, s, st, tr):
    """Write the state after step t into the trace arrays."""
    af = st.af
    ai = st.ai
    ev = st.ev
    tf = tr.f
    ti = tr.i
    tsinr = tr.sinr
    tpower = tr.power
    power = st.power
    n = s.n
    for a in range(n):
        tf[t, a, 0] = af[a, X]
        tf[t, a, 1] = af[a, Y]
        tf[t, a, 2] = af[a, TH]
        if ai[a, BODY] == BICYCLE:
            tf[t, a, 3] = abs(af[a, V])
        else:
            tf[t, a, 3] = math.sqrt(af[a, VX] * af[a, VX] + af[a, VY] * af[a, VY])
        ti[t, a, 0] = ai[a, MODE]
        ti[t, a, 1] = ai[a, PARENT]
        tsinr[t, a] = af[a, SINR] if a >= s.n_hub else np.nan
    tf[t, n, 0] = ev[E_X]
    tf[t, n, 1] = ev[E_Y]
    tf[t, n, 2] = 0.0
    tf[t, n, 3] = 0.0
    ti[t, n, 0] = int(ev[E_MODE])
    ti[t, n, 1] = -1
    for j in range(s.n_hub):
        tpower[t, j] = power[j]


@nb.njit(cache=True, _nrt=False)
def record_edges(t, s, sc, tr):
    """Write the backbone's Gabriel edges of step t into the trace (-1: the base)."""
    nh = s.n_hub
    gg_start = sc.gg_start
    gg_items = sc.gg_items
    edges = tr.edges
    c = 0
    for i in range(nh + 1):
        for e in range(gg_start[i], gg_start[i + 1]):
            j = gg_items[e]
            if j > i and c < edges.shape[1]:
                edges[t, c, 0] = i if i < nh else -1
                edges[t, c, 1] = j if j < nh else -1
                c += 1
    tr.ne[t] = c
