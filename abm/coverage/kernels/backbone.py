"""The backbone of one state inside numba (paper section 2.2, Theorem 1): the
relays' and the base station's positions, their disk-graph neighbours (grid
buckets of side R) and Gabriel graph, the connectivity check of the state,
and each relay's list of ground agents."""

import math

import numba as nb

from heteroswarm.abm.coverage.kernels.graph import (
    bucket,
    disk_neighbours,
    gabriel_from_neighbours,
    reached_from,
)
from heteroswarm.abm.coverage.kernels.state import C_VIOLATION_STATES, C_VIOLATIONS, PARENT, X, Y


@nb.njit(cache=True, _nrt=False)
def backbone_positions(af, s, bx, by):
    """Relays' positions, then the base station's, into bx, by (m)."""
    nh = s.n_hub
    for i in range(nh):
        bx[i] = af[i, X]
        by[i] = af[i, Y]
    bx[nh] = s.base_x
    by[nh] = s.base_y


@nb.njit(cache=True, _nrt=False)
def count_violations(af, ai, s, nb_start, nb_items, seen, queue):
    """Agents off the network in this state: relays the base cannot reach over R-disk
    links, and ground agents further than R_leaf from their relay."""
    nh = s.n_hub
    reached = reached_from(nh, nh + 1, nb_start, nb_items, seen, queue)
    bad = nh + 1 - reached
    r2 = s.r_leaf * s.r_leaf
    for k in range(nh, s.n):
        i = ai[k, PARENT]
        dx = af[k, X] - af[i, X]
        dy = af[k, Y] - af[i, Y]
        if dx * dx + dy * dy > r2:
            bad += 1
    return bad


@nb.njit(cache=True, _nrt=False, inline="always")
def neighbours(s, st, sc):
    """Backbone positions, grid buckets (the backbone grid and the radio grid) and disk
    neighbours of the state (into
    ``sc.nb_*``); returns the entries written, or minus the entries needed when
    ``sc.nb_items`` cannot hold them (a denser crowd than the world builder made room
    for: the caller makes more, :func:`heteroswarm.abm.coverage.world.World.run`)."""
    m = s.n_hub + 1
    backbone_positions(st.af, s, sc.bx, sc.by)
    bucket(sc.bx, sc.by, m, s.bg_cell, s.bgx, s.bgy, sc.bg_start, sc.bg_items, sc.cell_of)
    bucket(sc.bx, sc.by, m, s.rg_cell, s.rgx, s.rgy, sc.rg_start, sc.rg_items, sc.rcell_of)
    return disk_neighbours(sc.bx, sc.by, m, s.r_backbone, s.bg_cell, s.bgx, s.bgy, sc.bg_start,
                           sc.bg_items, sc.cell_of, sc.nb_start, sc.nb_items)


@nb.njit(cache=True, _nrt=False, inline="always")
def check_connectivity(s, st, sc):
    """Count this state's violations (Theorem 1's invariant) into the counters."""
    bad = count_violations(st.af, st.ai, s, sc.nb_start, sc.nb_items, sc.seen, sc.queue)
    if bad > 0:
        st.counters[C_VIOLATIONS] += bad
        st.counters[C_VIOLATION_STATES] += 1


@nb.njit(cache=True, _nrt=False, inline="always")
def gabriel(s, sc):
    """The backbone's Gabriel graph (within R) into ``sc.gg_*``; returns its edges."""
    return gabriel_from_neighbours(sc.bx, sc.by, s.n_hub + 1, sc.nb_start, sc.nb_items,
                                   sc.gg_start, sc.gg_items)


@nb.njit(cache=True, _nrt=False, inline="always")
def build_leaf_lists(ai, s, leaf_start, leaf_items):
    """CSR lists of each relay's ground agents, ascending."""
    nh = s.n_hub
    for i in range(nh + 1):
        leaf_start[i] = 0
    for k in range(nh, s.n):
        leaf_start[ai[k, PARENT] + 1] += 1
    for i in range(nh):
        leaf_start[i + 1] += leaf_start[i]
    # leaf_start[i] is relay i's cursor while filling, then everything shifts back one
    for k in range(nh, s.n):
        i = ai[k, PARENT]
        leaf_items[leaf_start[i]] = k
        leaf_start[i] += 1
    for i in range(nh, 0, -1):
        leaf_start[i] = leaf_start[i - 1]
    leaf_start[0] = 0


@nb.njit(cache=True, _nrt=False, inline="always")
def nearest_relay(k, s, af, bg_start, bg_items):
    """The relay nearest ground agent k (ties: the lower index): a look in the 3 x 3
    backbone cells around it (cells are at least R_leaf wide and its own relay is within
    R_leaf), else over every relay."""
    nh = s.n_hub
    xk = af[k, X]
    yk = af[k, Y]
    cx = min(max(int(math.floor(xk / s.bg_cell)), 0), s.bgx - 1)
    cy = min(max(int(math.floor(yk / s.bg_cell)), 0), s.bgy - 1)
    best = -1
    bd = math.inf
    for yy in range(max(cy - 1, 0), min(cy + 2, s.bgy)):
        for xx in range(max(cx - 1, 0), min(cx + 2, s.bgx)):
            c = yy * s.bgx + xx
            for e in range(bg_start[c], bg_start[c + 1]):
                j = bg_items[e]
                if j >= nh:
                    continue
                dx = af[j, X] - xk
                dy = af[j, Y] - yk
                d2 = dx * dx + dy * dy
                if d2 < bd or (d2 == bd and j < best):
                    best = j
                    bd = d2
    if best < 0 or bd > s.r_leaf * s.r_leaf:
        for j in range(nh):
            dx = af[j, X] - xk
            dy = af[j, Y] - yk
            d2 = dx * dx + dy * dy
            if d2 < bd:
                best = j
                bd = d2
    return best


@nb.njit(cache=True, _nrt=False, inline="always")
def nearest_relays(s, af, bg_start, bg_items, nearest):
    """Every ground agent's nearest relay into ``nearest[k - n_hub]``."""
    for k in range(s.n_hub, s.n):
        nearest[k - s.n_hub] = nearest_relay(k, s, af, bg_start, bg_items)


@nb.njit(cache=True, _nrt=False, inline="always")
def not_nearest(s, af, ai, nearest):
    """Ground agents served by a relay farther than their nearest one."""
    bad = 0
    for k in range(s.n_hub, s.n):
        i = ai[k, PARENT]
        j = nearest[k - s.n_hub]
        if j != i:
            di = (af[k, X] - af[i, X]) ** 2 + (af[k, Y] - af[i, Y]) ** 2
            dj = (af[k, X] - af[j, X]) ** 2 + (af[k, Y] - af[j, Y]) ** 2
            if di > dj:
                bad += 1
    return bad


@nb.njit(cache=True, _nrt=False, inline="always")
def bucket_leaves(s, af, lg_start, lg_items, lcell):
    """The ground agents in the radio grid (CSR of leaf indices k - n_hub, ascending)."""
    leaf_buckets(s, af, s.rg_cell, s.rgx, s.rgy, lg_start, lg_items, lcell)


@nb.njit(cache=True, _nrt=False, inline="always")
def leaf_buckets(s, af, cell, gx, gy, lg_start, lg_items, lcell):
    """The ground agents in a grid of gx x gy cells of side ``cell`` (m) (CSR of leaf
    indices k - n_hub, ascending; ``lcell``: scratch of one cell per leaf)."""
    nh = s.n_hub
    nl = s.n - nh
    nc = gx * gy
    for c in range(nc + 1):
        lg_start[c] = 0
    for r in range(nl):
        cx = min(max(int(math.floor(af[nh + r, X] / cell)), 0), gx - 1)
        cy = min(max(int(math.floor(af[nh + r, Y] / cell)), 0), gy - 1)
        c = cy * gx + cx
        lcell[r] = c
        lg_start[c + 1] += 1
    for c in range(nc):
        lg_start[c + 1] += lg_start[c]
    for r in range(nl):
        c = lcell[r]
        lg_items[lg_start[c]] = r
        lg_start[c] += 1
    for c in range(nc, 0, -1):
        lg_start[c] = lg_start[c - 1]
    lg_start[0] = 0
