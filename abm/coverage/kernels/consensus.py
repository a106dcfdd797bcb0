"""Algorithm 1 of the paper (heterogeneous local consensus), inside numba.

One pass over relays i = 0..N_c-1, for one kind of ground agent at a time
(sensors, then manipulators), on the relays' Gabriel neighbours C_c^i:

* A-hat = the neighbours j with n_j <= n_i; tau = floor((n_i + sum n_j) / (|A-hat| + 1)).
* Special case: if exactly the neighbours other than one k have n_j = n_i and
  n_k <= n_i - 2, move floor((n_i - n_k) / 2) to k. (The paper prints
  n_k + (n_k + n_i)/2, which overshoots: n_i = 5, n_k = 1 would give 4 and 2;
  we read it as (n_i - n_k)/2.)
* Otherwise move tau - n_j to each j of A-hat (none when it is negative).
* Remainder (our addition): while some neighbour j has n_j <= n_i - 2, move one
  more to the emptiest such j. Without it a relay with a remainder can keep a
  gap of 2 for ever (n = 4 beside two neighbours with 2: tau = 2, nothing
  moves); with it a pass ends with every neighbour gap <= 1 where geometry
  allows, as quantized consensus does (Kashyap, Basar, Srikant 2007).

A move takes the agent of relay i, of that kind, closest to relay j among
those inside j's disk B(x_j, R) (closest first; ties: lower index); when
there is none the move does not happen. Counts follow the moves that
happen, so their sum is conserved. Each unit moves from a count to one at
least 2 lower, so sum n^2 falls and the pass terminates. With the QoS
constraint a move also needs the agent *quiet* for j: no relay other than j
within R_s of it, so that under j it hears no interference at all (the
paper's interference set) and j's power alone decides its SINR, and no agent of
another relay within R_s of j (so j may raise its power for it and hurt nobody).

:func:`handover_pass` is the paper's assignment rule (section 2: "each sensor
and manipulator is connected to a specific communication relay based on the
minimum euclidean distance") reconciled with Algorithm 1's balance: an agent
whose nearest relay j is not its own i goes to j when i has left B_c (the
connection is lost otherwise) or when n_j < n_i (the counts stay within one
of each other where they were); else it swaps with an agent of j whose
nearest relay is i (the counts do not change). Both need the agent quiet for
its new relay when the QoS constraint is on.
"""

import math

import numba as nb


@nb.njit(cache=True, _nrt=False, inline="always")
def cell_range(x, c, g):
    """The cells c - 1 .. c + 1 of the one holding coordinate x (clamped as the buckets
    are) along an axis of g cells of side c: (first, last + 1)."""
    k = min(max(int(math.floor(x / c)), 0), g - 1)
    return max(k - 1, 0), min(k + 2, g)


@nb.njit(cache=True, _nrt=False, inline="always")
def quiet_for(p, j, n_hub, n, px, py, parent, q2, grid=None):
    """Whether agent p may be served by relay j without interference (always, for
    q2 <= 0): no relay other than j within sqrt(q2) of p, and no agent of another relay
    within sqrt(q2) of j (so that j may raise its power for p and hurt nobody).

    ``grid``: None (every agent is scanned), or the step's buckets ``(cell, gx, gy,
    rg_start, rg_items, lg_start, lg_items, ccell, cgx, cgy, cg_start, cg_items)``: a grid
    of cells >= sqrt(q2) wide (m, cells; the backbone nodes' CSR and the ground agents'
    CSR of k - n_hub), then one of cells >= R wide with the ground agents (for
    :func:`_move_one`), so that only the 3 x 3 cells around p and j are scanned. The
    answer is the same."""
    if q2 <= 0.0:
        return True
    if grid is None:
        for m in range(n_hub):
            if m == j:
                continue
            dx = px[p] - px[m]
            dy = py[p] - py[m]
            if dx * dx + dy * dy <= q2:
                return False
        for m in range(n_hub, n):
            if m == p or parent[m] == j:
                continue
            dx = px[m] - px[j]
            dy = py[m] - py[j]
            if dx * dx + dy * dy <= q2:
                return False
        return True
    cell, gx, gy, rg_start, rg_items, lg_start, lg_items = grid[:7]
    x0, x1 = cell_range(px[p], cell, gx)
    y0, y1 = cell_range(py[p], cell, gy)
    for yy in range(y0, y1):
        for xx in range(x0, x1):
            c = yy * gx + xx
            for e in range(rg_start[c], rg_start[c + 1]):
                m = rg_items[e]
                if m >= n_hub or m == j:
                    continue
                dx = px[p] - px[m]
                dy = py[p] - py[m]
                if dx * dx + dy * dy <= q2:
                    return False
    x0, x1 = cell_range(px[j], cell, gx)
    y0, y1 = cell_range(py[j], cell, gy)
    for yy in range(y0, y1):
        for xx in range(x0, x1):
            c = yy * gx + xx
            for e in range(lg_start[c], lg_start[c + 1]):
                m = n_hub + lg_items[e]
                if m == p or parent[m] == j:
                    continue
                dx = px[m] - px[j]
                dy = py[m] - py[j]
                if dx * dx + dy * dy <= q2:
                    return False
    return True


@nb.njit(cache=True, _nrt=False)
def _move_one(i, j, kind, n_hub, n, px, py, parent, kinds, r2, q2, grid):
    """Reassign i's agent of ``kind`` closest to relay j (ties: the lower index), inside
    j's disk and quiet for j; -1 if none. With ``grid`` (see :func:`quiet_for`, cells
    >= sqrt(r2) wide) only the 3 x 3 cells around j are scanned."""
    best = -1
    bestd = 0.0
    if grid is None:
        for p in range(n_hub, n):
            if parent[p] != i or kinds[p] != kind:
                continue
            dx = px[p] - px[j]
            dy = py[p] - py[j]
            d = dx * dx + dy * dy
            if (d <= r2 and (best < 0 or d < bestd)
                    and quiet_for(p, j, n_hub, n, px, py, parent, q2, grid)):
                best = p
                bestd = d
    else:
        cell, gx, gy, cg_start, cg_items = grid[7:]
        x0, x1 = cell_range(px[j], cell, gx)
        y0, y1 = cell_range(py[j], cell, gy)
        for yy in range(y0, y1):
            for xx in range(x0, x1):
                c = yy * gx + xx
                for e in range(cg_start[c], cg_start[c + 1]):
                    p = n_hub + cg_items[e]
                    if parent[p] != i or kinds[p] != kind:
                        continue
                    dx = px[p] - px[j]
                    dy = py[p] - py[j]
                    d = dx * dx + dy * dy
                    if (d <= r2 and (best < 0 or d < bestd or (d == bestd and p < best))
                            and quiet_for(p, j, n_hub, n, px, py, parent, q2, grid)):
                        best = p
                        bestd = d
    if best >= 0:
        parent[best] = j
    return best


@nb.njit(cache=True, _nrt=False)
def _give(i, j, amount, kind, n_hub, n, px, py, parent, kinds, r2, counts, q2, grid):
    moved = 0
    for _ in range(amount):
        if _move_one(i, j, kind, n_hub, n, px, py, parent, kinds, r2, q2, grid) < 0:
            break
        counts[i] -= 1
        counts[j] += 1
        moved += 1
    return moved


@nb.njit(cache=True, _nrt=False)
def consensus_pass(kind, n_hub, n, px, py, parent, kinds, gg_start, gg_items, r, counts,
                   snap, blocked, quiet=0.0, grid=None):
    """One pass of Algorithm 1 for agents of ``kind`` (in place on ``parent``).

    ``px``, ``py``: positions of every agent (relays first); ``gg_*``: the backbone
    Gabriel adjacency (node n_hub, the base station, is skipped); ``counts``,
    ``snap``, ``blocked``: scratch of n_hub + 1 entries; ``quiet`` (m): a moved agent
    has no other relay this close (0: no such rule); ``grid``: the step's buckets
    (:func:`quiet_for`; None: every agent is scanned). Returns the moves made.
    """
    r2 = r * r
    q2 = quiet * quiet
    for i in range(n_hub):
        counts[i] = 0
    for p in range(n_hub, n):
        if kinds[p] == kind:
            counts[parent[p]] += 1
    moves = 0
    for i in range(n_hub):
        ni = counts[i]
        total = ni
        nhat = 0
        for a in range(gg_start[i], gg_start[i + 1]):
            j = gg_items[a]
            if j < n_hub:
                snap[j] = counts[j]
                if counts[j] <= ni:
                    total += counts[j]
                    nhat += 1
        if nhat == 0:
            continue
        tau = total // (nhat + 1)
        special = -1
        for a in range(gg_start[i], gg_start[i + 1]):
            k = gg_items[a]
            if k >= n_hub or snap[k] > ni or snap[k] > ni - 2:
                continue
            others_equal = True
            for b in range(gg_start[i], gg_start[i + 1]):
                j = gg_items[b]
                if j != k and j < n_hub and snap[j] <= ni and snap[j] != ni:
                    others_equal = False
                    break
            if others_equal:
                special = k
                break
        if special >= 0:
            moves += _give(i, special, (ni - snap[special]) // 2, kind, n_hub, n, px, py,
                           parent, kinds, r2, counts, q2, grid)
        else:
            for a in range(gg_start[i], gg_start[i + 1]):
                j = gg_items[a]
                if j < n_hub and snap[j] <= ni and tau - snap[j] > 0:
                    moves += _give(i, j, tau - snap[j], kind, n_hub, n, px, py, parent, kinds,
                                   r2, counts, q2, grid)
        # remainder: one at a time to the emptiest neighbour at least 2 below
        for a in range(gg_start[i], gg_start[i + 1]):
            blocked[gg_items[a]] = 0
        while True:
            target = -1
            for a in range(gg_start[i], gg_start[i + 1]):
                j = gg_items[a]
                if (j < n_hub and blocked[j] == 0 and counts[j] <= counts[i] - 2
                        and (target < 0 or counts[j] < counts[target])):
                    target = j
            if target < 0:
                break
            if _give(i, target, 1, kind, n_hub, n, px, py, parent, kinds, r2, counts, q2,
                     grid) == 0:
                blocked[target] = 1
            else:
                moves += 1
    return moves


@nb.njit(cache=True, _nrt=False)
def handover_pass(kind, n_hub, n, px, py, parent, kinds, nearest, r, quiet, counts,
                  grid=None):
    """Nearest-relay handovers of the agents of ``kind`` (in place on ``parent``; see the
    module docstring), in index order. ``nearest[p - n_hub]``: agent p's nearest relay
    (-1: none known); ``r``: the link range R_c; ``quiet`` as in :func:`consensus_pass`;
    ``counts``: scratch of n_hub entries; ``grid`` as in :func:`quiet_for`. Returns the
    reassignments (a swap counts two)."""
    q2 = quiet * quiet
    r2 = r * r
    for i in range(n_hub):
        counts[i] = 0
    for p in range(n_hub, n):
        if kinds[p] == kind:
            counts[parent[p]] += 1
    moves = 0
    for p in range(n_hub, n):
        if kinds[p] != kind:
            continue
        i = parent[p]
        j = nearest[p - n_hub]
        if j < 0 or j == i or not quiet_for(p, j, n_hub, n, px, py, parent, q2, grid):
            continue
        dx = px[p] - px[i]
        dy = py[p] - py[i]
        if dx * dx + dy * dy > r2 or counts[j] < counts[i]:
            parent[p] = j
            counts[i] -= 1
            counts[j] += 1
            moves += 1
            continue
        for q in range(n_hub, n):
            if (kinds[q] == kind and parent[q] == j and nearest[q - n_hub] == i
                    and quiet_for(q, i, n_hub, n, px, py, parent, q2, grid)):
                parent[p] = j
                parent[q] = i
                moves += 2
                break
    return moves
