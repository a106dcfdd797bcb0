"""CPFA-ARGoS's pickup (``search.pickup = "argos"``): items at continuous positions,
looked up through buckets (BCLab-UNM/CPFA-ARGoS at 18fc0d9,
``source/CPFA/CPFA_controller.cpp``).

* ``SetHoldingFood`` (lines 553-603): a searching robot that holds nothing
  takes the first item of the food list whose squared distance to its
  position is below FoodDistanceTolerance^2, one item per find, and the item
  leaves the list (which keeps its order). Here: the lowest-indexed item on
  the floor closer than ``pickup_tol2``, each candidate seen with ``p_tag``
  (one uniform each, in index order; always seen in CPFA-ARGoS, p_tag = 1).
* ``SetLocalResourceDensity`` (lines 620-652): ResourceDensity = 1 (the item
  taken) + the items left closer than sqrt(2 SearchRadiusSquared) = sqrt(2 (4
  FoodRadius)^2) to the robot; the site remembered is the robot's position.
  Here the count n = ResourceDensity - 1 (the rules use n + 1), each item
  counted with ``p_neighbour`` (one uniform each, in index order).

The robot's position is its cell's centre; items' positions are in cells
(x_m / cell_m - 0.5, :mod:`heteroswarm.abm.foraging.world`).
"""

from heteroswarm.abm.foraging.kernels.buckets import bucket_axis, sort_ids
from heteroswarm.abm.foraging.kernels.jit import kernel
from heteroswarm.abm.foraging.kernels.motion import perturb
from heteroswarm.abm.foraging.kernels.state import (
    R_CARRY,
    R_FX,
    R_FY,
    R_NEIGH,
    R_PICKED,
    R_STATE,
    R_TX,
    R_TY,
    R_X,
    R_Y,
    RETURNING,
    SCANNING,
)
from heteroswarm.abm.rng import uniform


@kernel
def items_within(s, tags, x, y, r2, ids):
    """The items on the floor closer than sqrt(r2) cells to (x, y), in ascending index
    order, in ``ids``; returns how many."""
    bs = s.item_bucket
    bx = bucket_axis(x, bs, s.inbx)
    by = bucket_axis(y, bs, s.inby)
    xy, taken = tags.xy, tags.taken
    m = 0
    for yy in range(max(by - 1, 0), min(by + 1, s.inby - 1) + 1):
        for xx in range(max(bx - 1, 0), min(bx + 1, s.inbx - 1) + 1):
            b = yy * s.inbx + xx
            for j in range(tags.bstart[b], tags.bstart[b + 1]):
                k = tags.bitems[j]
                if taken[k] == 0:
                    dx = x - xy[k, 0]
                    dy = y - xy[k, 1]
                    if dx * dx + dy * dy < r2:
                        ids[m] = k
                        m += 1
    sort_ids(ids, m)
    return m


@kernel
def carry_home(s, ints, r, item, neighbours, tick, site, wrng):
    """Robot r carries ``item`` home: the find's neighbour count and tick, its site
    (``site``, cells, perturbed by the localisation error), and the way home (through
    the neighbour scan's pause, if it has one). Both pickup rules end here."""
    ints[r, R_CARRY] = item
    ints[r, R_NEIGH] = neighbours
    ints[r, R_PICKED] = tick
    fx, fy = perturb(s, site[0], site[1], s.loc_ax, s.loc_bx, s.loc_ay, s.loc_by, wrng)
    ints[r, R_FX] = fx
    ints[r, R_FY] = fy
    ints[r, R_STATE] = SCANNING if s.scan_cost > 0 else RETURNING
    ints[r, R_TX] = s.nest_x
    ints[r, R_TY] = s.nest_y


@kernel
def argos_take(s, rb, tags, ids, r, k, tick, wrng):
    """Robot r takes item k: count its neighbours (SetLocalResourceDensity), remember
    the site (its own position, perturbed by the localisation error) and head home
    (through the neighbour scan's pause, if it has one)."""
    ints = rb.ints
    tags.taken[k] = 1
    x = ints[r, R_X]
    y = ints[r, R_Y]
    m = items_within(s, tags, float(x), float(y), s.density_r2, ids)
    n = 0
    for _ in range(m):
        if uniform(wrng, 0) < s.p_neighbour:
            n += 1
    carry_home(s, ints, r, k, n, tick, (x, y), wrng)


@kernel(inline="always")
def argos_look(s, rb, tags, ids, r, tick, wrng):
    """SetHoldingFood at robot r's position: True if it found (and took) an item."""
    m = items_within(s, tags, float(rb.ints[r, R_X]), float(rb.ints[r, R_Y]), s.pickup_tol2, ids)
    for a in range(m):
        if uniform(wrng, 0) < s.p_tag:
            argos_take(s, rb, tags, ids, r, ids[a], tick, wrng)
            return True
    return False
