"""The coverage world's step and run loop (paper section 3), compiled.

Each step, from the state at time t (Jacobi: every agent decides from the
same snapshot):

1. backbone graph: disk neighbours (grid buckets of side R), Gabriel graph;
   the connectivity check of this state (relays + base one connected R disk
   graph, every ground agent within R_leaf of its relay; violations counted)
   (:mod:`~heteroswarm.abm.coverage.kernels.backbone`);
2. Algorithm 1 (sensors, then manipulators), then the nearest-relay
   handovers (:mod:`~heteroswarm.abm.coverage.kernels.consensus`);
3. radio: shadowing, power control, every receiver's SINR
   (:mod:`~heteroswarm.abm.coverage.kernels.reception`);
4. sensing: fields of view (evader, target), relay cameras
   (:mod:`~heteroswarm.abm.coverage.kernels.observe`);
5. modes and control laws (:mod:`~heteroswarm.abm.coverage.kernels.laws`);
6. motion under the connectivity constraints and the QoS constraint (relays in
   index order, then the ground agents), obstacle repulsion from the ray fans,
   the evader (:mod:`~heteroswarm.abm.coverage.kernels.motion`);
7. events (capture, caught manipulators, target reached), coverage
   stamping, trace.

The state travels in the bundles of :mod:`~heteroswarm.abm.coverage.kernels.state`
(``s`` settings, ``g`` gains, ``st`` state, ``ar`` arena, ``sc`` scratch,
``tr`` trace), as :func:`heteroswarm.abm.coverage.world.build_world` makes them.
:func:`run_coverage` is :func:`begin`, :func:`step` for t = 0 .. steps - 1
(through :func:`advance`), then :func:`finish`; a test may call them one at a time.
"""

import math

import numba as nb

from heteroswarm.abm.coverage.kernels.backbone import (
    bucket_leaves,
    build_leaf_lists,
    check_connectivity,
    gabriel,
    leaf_buckets,
    nearest_relays,
    neighbours,
    not_nearest,
)
from heteroswarm.abm.coverage.kernels.consensus import consensus_pass, handover_pass
from heteroswarm.abm.coverage.kernels.motion import commit, evader_move, move_leaves, move_relays
from heteroswarm.abm.coverage.kernels.observe import events, record, record_edges, sense, stamp_all
from heteroswarm.abm.coverage.kernels.reception import radio_step
from heteroswarm.abm.coverage.kernels.state import (
    C_BELOW,
    C_HANDOVERS,
    C_NOT_NEAREST,
    C_RECEIVER_STEPS,
    C_TRANSFERS,
    KIND,
    MANIPULATOR,
    PARENT,
    QOS_CONSTRAINT,
    R_SINR_MIN,
    SENSOR,
    SINR,
    X,
    Y,
)


@nb.njit(cache=True, _nrt=False)
def begin(s, st, ar):
    """Stamp the initial state's fields of view: ``curves[0]``; no SINR seen yet."""
    st.results[R_SINR_MIN] = math.inf
    e0, w0, r0 = stamp_all(0, s, st, ar)
    st.curves[0, 0] = e0
    st.curves[0, 1] = w0
    st.curves[0, 2] = r0


@nb.njit(cache=True, _nrt=False, inline="always")
def radio_phase(t, s, st, sc):
    """Step 3: the radio, and the SINR counters of this step."""
    nh = s.n_hub
    if s.n == nh:
        return
    radio_step(t, s, st, sc)
    af = st.af
    results = st.results
    counters = st.counters
    for k in range(nh, s.n):
        sv = af[k, SINR]
        if sv < results[R_SINR_MIN]:
            results[R_SINR_MIN] = sv
        if sv < s.threshold_db:
            counters[C_BELOW] += 1
    counters[C_RECEIVER_STEPS] += s.n - nh


@nb.njit(cache=True, _nrt=False, inline="always")
def assign(s, st, sc, ne):
    """Step 2: Algorithm 1 (sensors, then manipulators) over the Gabriel graph, then the
    nearest-relay handovers; counts the receivers then served by a relay that is not
    their nearest. With the QoS constraint a reassigned agent must be quiet for its new
    relay (no other relay within R_s)."""
    af = st.af
    ai = st.ai
    counters = st.counters
    nh = s.n_hub
    quiet = s.r_s if s.qos == QOS_CONSTRAINT else 0.0
    px = af[:, X]
    py = af[:, Y]
    parent = ai[:, PARENT]
    kinds = ai[:, KIND]
    # this state's buckets (the radio grid's relays and ground agents, cells >= R_s; the
    # ground agents in the backbone grid, cells >= R): the reassignments look only in
    # the cells around an agent and a relay
    grid = (s.rg_cell, s.rgx, s.rgy, sc.rg_start, sc.rg_items, sc.lg_start, sc.lg_items,
            s.bg_cell, s.bgx, s.bgy, sc.cg_start, sc.cg_items)
    if s.consensus and nh > 1 and ne > 0:
        for kind in (SENSOR, MANIPULATOR):
            counters[C_TRANSFERS] += consensus_pass(
                kind, nh, s.n, px, py, parent, kinds, sc.gg_start, sc.gg_items, s.r_leaf,
                sc.counts, sc.snap, sc.blocked, quiet, grid)
    nearest_relays(s, af, sc.bg_start, sc.bg_items, sc.nearest)
    if s.handover and nh > 1:
        for kind in (SENSOR, MANIPULATOR):
            counters[C_HANDOVERS] += handover_pass(kind, nh, s.n, px, py, parent, kinds,
                                                   sc.nearest, s.r_leaf, quiet, sc.counts,
                                                   grid)
    counters[C_NOT_NEAREST] += not_nearest(s, af, ai, sc.nearest)


@nb.njit(cache=True, _nrt=False, inline="always")
def step(t, s, g, st, ar, sc, tr):
    """Step t: from the state at time t to the state at t + 1 (in place), with its
    coverage counts in ``curves[t + 1]`` and, when tracing, its record. Returns False,
    having changed nothing, when the neighbour lists need more room
    (:func:`~heteroswarm.abm.coverage.kernels.backbone.neighbours`)."""
    nh = s.n_hub
    # 1. backbone graph of state t and its connectivity check
    if neighbours(s, st, sc) < 0:
        return False
    check_connectivity(s, st, sc)
    ne = gabriel(s, sc)
    if s.record_trace:
        record_edges(t, s, sc, tr)
    # 2. Algorithm 1, then the nearest-relay handovers (the ground agents' buckets serve
    # them and the QoS checks: nobody moves before the commit)
    if s.n > nh:
        bucket_leaves(s, st.af, sc.lg_start, sc.lg_items, sc.lcell)
        leaf_buckets(s, st.af, s.bg_cell, s.bgx, s.bgy, sc.cg_start, sc.cg_items, sc.lcell)
        assign(s, st, sc, ne)
    build_leaf_lists(st.ai, s, sc.leaf_start, sc.leaf_items)
    # 3-6. radio, sensing, laws and motion
    radio_phase(t, s, st, sc)
    sense(t, s, st)
    move_relays(t, s, g, st, ar, sc)
    move_leaves(t, s, g, st, ar, sc)
    ex, ey = evader_move(s, st, ar, sc)
    commit(s, st, ex, ey)
    # 7. events, coverage, trace
    events(t, s, st)
    e1, w1, r1 = stamp_all(t + 1, s, st, ar)
    st.curves[t + 1, 0] = st.curves[t, 0] + e1
    st.curves[t + 1, 1] = w1
    st.curves[t + 1, 2] = st.curves[t, 2] + r1
    if s.record_trace:
        record(t, s, st, tr)
    return True


@nb.njit(cache=True, _nrt=False)
def advance(t0, t1, s, g, st, ar, sc, tr):
    """Steps t0 .. t1 - 1 (:func:`step`, inlined here: a call per step would copy the
    bundles field by field); returns t1, or the step to run again once the neighbour
    lists have more room. Both :func:`run_coverage` and the world's single steps
    (:meth:`~heteroswarm.abm.coverage.world.World.step`) run through it."""
    for t in range(t0, t1):
        if not step(t, s, g, st, ar, sc, tr):
            return t
    return t1


@nb.njit(cache=True, _nrt=False)
def finish(s, st, sc):
    """The connectivity check of the final state; False (nothing done) when the
    neighbour lists need more room."""
    if neighbours(s, st, sc) < 0:
        return False
    check_connectivity(s, st, sc)
    return True


@nb.njit(cache=True, _nrt=False)
def run_coverage(s, g, st, ar, sc, tr, t0):
    """Run steps t0 .. s.steps - 1 in place (from t0 = 0: after stamping the initial
    state), then the final check. ``curves[t]`` gets (cells ever seen, cells seen now,
    cells ever under a relay camera) of state t. Returns s.steps + 1 when done, else
    the step to resume from once the neighbour lists have more room (the world's
    :meth:`~heteroswarm.abm.coverage.world.World.run` does both)."""
    if t0 == 0:
        begin(s, st, ar)
    t = advance(t0, s.steps, s, g, st, ar, sc, tr)
    if t < s.steps:
        return t
    if not finish(s, st, sc):
        return s.steps
    return s.steps + 1
