"""Build a foraging world from a config: SI units to cells and ticks (and the
kernel's fixed-point time), the parameter set's per-tick rates to the world's
clocks, the tag layout, the drone's lawnmower path, and every state array,
allocated once.

Seeding (DESIGN.md section 4): a world's root SeedSequence has children
0 (the tag layout), 1 (the world stream: movement noise, detection, sensor
error, server, drone) and 2 (robot i's decision seed is child (2, i)). A GA
passes one ``layout_seed`` to every individual of a generation so that they
all meet the same layout (common random numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from heteroswarm.abm.errors import ConfigError
from heteroswarm.abm.foraging.config import Config
from heteroswarm.abm.foraging.kernels.bodies import FOOTBOT_SENSORS, MOVE_REACH_CELLS, fill_fans, place_bodies
from heteroswarm.abm.foraging.kernels.buckets import fill_buckets
from heteroswarm.abm.foraging.kernels.foraging import first_targets
from heteroswarm.abm.foraging.kernels.state import (
    AVOID_FOOTBOT,
    AVOID_IANT,
    C_REPORTS_LEFT,
    DEPARTING,
    DR_X,
    DR_Y,
    F_COS,
    FP_ONE,
    N_COUNTERS,
    N_DELIVERY_COLS,
    N_DRONE_COLS,
    N_LOG_COLS,
    N_PH_COLS,
    N_ROBOT_COLS,
    N_ROBOT_FCOLS,
    N_TRACE_COLS,
    R_CARRY,
    R_MEMO_SEEN,
    R_NEIGH,
    R_PICKED,
    R_STATE,
    R_X,
    R_Y,
    Bodies,
    Drone,
    Robots,
    Scratch,
    Server,
    Settings,
    State,
    Tags,
    Trace,
)
from heteroswarm.abm.foraging.layouts import TagLayout, build_layout, fence_cells, grid_size
from heteroswarm.abm.foraging.params import convert_vector
from heteroswarm.abm.rng import (
    decision_seed_from_seedseq,
    decision_stream,
    stream_from_seedseq,
    streams_array,
)
from heteroswarm.abm.seeding import as_seed_sequence, child

# Sensor error measured on the physical iAnts (facts 2.5): SD per axis =
# max(slope * d + intercept, 0), d the distance from the nest. Intercepts in m.
# (Its detection probabilities, 0.55 and 0.43, are config fields:
# error.tag_detection and error.neighbour_detection.)
OBSERVED_ERROR = {
    "localisation": ((0.164, -0.153), (0.166, -0.161)),
    "travel": ((0.045, 0.0932), (0.173, -0.139)),
}
#: The Feb 2013 robots' steering back inside their fence: the goal heading turns
#: toward the nest by 1 - exp(-3 (r - R) / 100 cm) of the angle (``expCDF((r -
#: fenceRadius) / 100.0, 3)`` in AntBot's Ant.cpp randomWalk, facts 1.9), per metre.
FENCE_GAIN_PER_M = 3.0
#: The foot-bot's proximity sensors reach 0.1 m (ARGoS's PROXIMITY_SENSOR_RING_RANGE).
FOOTBOT_RANGE_M = 0.1
#: The Feb 2013 iAnt's avoidance (Ant.cpp collisionAvoidance at 558d1c0): something
#: within collisionDistance = 30 cm ahead (AntBot.ino:68), turn right while something is
#: within 2 x 30 cm, wait 500 ms, drive 30 cm.
IANT_COLLISION_M = 0.30
IANT_CLEAR_M = 0.60
IANT_AVOID_WAIT_S = 0.5
#: Robots with bodies start this far apart around the nest (CPFAExample.xml's grid).
START_SPACING_M = 0.2


#: The flat names of the state's arrays (as the kernel's arguments were once named),
#: for reading a world: ``world.rs`` is ``world.state.robots.ints``.
STATE_ALIASES = {
    "rs": ("robots", "ints"), "rf": ("robots", "floats"), "rrng": ("robots", "rng"),
    "grid": ("tags", "grid"), "deliv": ("tags", "deliveries"),
    "ph": ("server", "waypoints"), "phw": ("server", "weights"), "plog": ("server", "log"),
    "counters": ("server", "counters"),
    "path": ("drone", "path"), "seg_len": ("drone", "seg_len"), "dstate": ("drone", "state"),
    "roundels": ("drone", "roundels"), "reports": ("drone", "reports"),
    "bstart": ("drone", "bstart"), "bitems": ("drone", "bitems"),
    "trace": ("trace", "robots"), "trace_drone": ("trace", "drone"),
    "gains": ("scratch", "gains"), "scratch": ("scratch", "ids"),
}


@dataclass
class World:
    """All state of one run: the settings, the parameter vector and the
    :class:`~heteroswarm.abm.foraging.kernels.state.State` bundle the kernels change
    (``run_foraging(*world.kernel_args())``), and what built them.

    Array layouts (columns) are those of :mod:`heteroswarm.abm.foraging.kernels.state`;
    the flat names of :data:`STATE_ALIASES` read the state's arrays.
    """

    config: Config
    settings: Settings
    params: np.ndarray  # float64, schema order, rates converted to the world's clocks
    state: State
    layout: TagLayout
    roundel_piles: np.ndarray  # pile index of each roundel
    decision_seeds: np.ndarray  # uint64 per robot (firmware ``seed,<n>``)
    seed_entropy: int
    seed_spawn_key: tuple

    def kernel_args(self) -> tuple:
        """(settings, params, state): the arguments of
        :func:`~heteroswarm.abm.foraging.kernels.foraging.run_foraging` and
        :func:`~heteroswarm.abm.foraging.kernels.foraging.step`."""
        return self.settings, self.params, self.state

    @property
    def wrng(self) -> np.ndarray:
        """The world stream, uint64[1, 2]."""
        return self.state.wrng

    def __getattr__(self, name):
        try:
            bundle, field = STATE_ALIASES[name]
        except KeyError:
            raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r}") from None
        return getattr(getattr(self.state, bundle), field)

    @property
    def picked(self) -> np.ndarray:
        """bool per tag: picked up (carried or delivered)."""
        if self.settings.argos_pickup:
            return self.state.tags.taken.astype(bool)
        return self.grid[self.layout.y, self.layout.x] < 0

    @property
    def cell_m(self) -> float:
        return float(self.config["cell_m"])

    @property
    def tick_s(self) -> float:
        return float(self.config["tick_s"])


def tick_count(config: Config) -> int:
    return round(config["duration_s"] / config["tick_s"])


def fixed_time(seconds: float, tick_s: float, at_least: int = 0) -> int:
    """``seconds`` in the kernel's fixed-point ticks (``FP_ONE`` per tick), rounded."""
    return max(at_least, round(seconds / tick_s * FP_ONE))


def kernel_parameters(config: Config) -> np.ndarray:
    """The parameter vector the kernel uses: each per-time rate converted from the
    set's time base (``config.parameters_tick_s``) to the world's clock that applies
    it, so its per-second meaning is kept (:func:`heteroswarm.abm.foraging.params.convert`):
    decays to the tick (``tick_s``), travel give-ups to the check interval
    (``robots.drop_check_s``)."""
    base = float(config.parameters_tick_s)
    return convert_vector(config.rule_set, config.parameters,
                          {"tick": config["tick_s"] / base,
                           "check": config["robots.drop_check_s"] / base})


def make_settings(config: Config, trace: bool = False) -> Settings:
    """The kernel's scalar settings, converted to cells, ticks and fixed-point time."""
    c = config
    cell = c["cell_m"]
    dt = c["tick_s"]
    width, height = grid_size(c)
    if c["error.model"] == "observed":
        k = c["error.localisation_scale"]
        (lax, lbx), (lay, lby) = ((k * a, k * b) for a, b in OBSERVED_ERROR["localisation"])
        (tax, tbx), (tay, tby) = OBSERVED_ERROR["travel"]
    else:
        lax = lbx = lay = lby = tax = tbx = tay = tby = 0.0
    view = c["drone.view_radius_m"] / cell
    bucket = max(view, 1.0)
    pickup = c["search.pickup_radius_m"] / cell
    nest_r = c["robots.nest_radius_m"] / cell
    argos = c["search.pickup"] == "argos"
    density = c["search.neighbour_radius_m"] / cell
    item_bucket = max(pickup, density, 1.0)
    body = c["robots.body_radius_m"] / cell
    if c["robots.avoidance"] == "iant":
        sense, clear = IANT_COLLISION_M / cell, IANT_CLEAR_M / cell
    else:
        sense, clear = FOOTBOT_RANGE_M / cell, 0.0
    # the reach of a body's sensing (centre to centre) fits in one robot bucket, and so
    # does what a one-cell move can touch (two radii plus a diagonal: bodies.move_body)
    robot_bucket = max(2.0 * body + max(sense, clear, MOVE_REACH_CELLS), 1.0)
    return Settings(
        width=width, height=height, nest_x=width // 2, nest_y=height // 2,
        ticks=tick_count(c), controller=c.rule_set.id,
        turn_every=int(c["search.turn_every"]),
        cell_cost=fixed_time(cell / c["robots.speed_m_s"], dt, 1),
        check_cost=fixed_time(c["robots.drop_check_s"], dt, 1),
        step_cost=fixed_time(c["search.step_s"], dt, 1),
        pass_cost=fixed_time(c["search.turn_s"], dt),
        turn_chunk=float(c["search.turn_chunk_rad"]),
        rad_cost=float(c["search.turn_s_per_rad"]) / dt * FP_ONE,
        look_turning=bool(c["search.look_while_turning"]),
        timed_turns=bool(c["search.turn_s"] > 0 or c["search.turn_s_per_rad"] > 0
                         or c["search.look_while_turning"]),
        scan_cost=fixed_time(c["search.neighbour_scan_s"], dt),
        nest_cost=fixed_time(c["robots.nest_time_s"], dt),
        localise_rate=float(c["search.localise_rate"]),
        localise_cost=fixed_time(c["search.localise_s"], dt),
        old_tags=bool(c["tags.found_stay"]),
        pickup_r2=pickup * pickup, pickup_reach=int(math.floor(pickup)),
        nest_r2=nest_r * nest_r,
        circle=c["arena.shape"] == "circle", fence_r=fence_cells(c),
        fence_gain=FENCE_GAIN_PER_M * cell,
        p_tag=float(c["error.tag_detection"]), p_neighbour=float(c["error.neighbour_detection"]),
        loc_ax=lax, loc_bx=lbx / cell, loc_ay=lay, loc_by=lby / cell,
        trv_ax=tax, trv_bx=tbx / cell, trv_ay=tay, trv_by=tby / cell,
        ph_threshold=float(c["pheromones.removal_threshold"]),
        drone_on=bool(c["drone.enabled"]),
        drone_speed=c["drone.speed_m_s"] * dt / cell,
        drone_look_every=max(1, round(c["drone.look_s"] / dt)),
        view_radius=view, phi=c["drone.phi_m"] / cell,
        drone_sigma=c["drone.position_error_m"] / cell,
        waypoint_weight=float(c["drone.waypoint_weight"]),
        max_reports=int(c["drone.max_reports"]),
        bucket_size=bucket, nbx=max(1, math.ceil(width / bucket)),
        nby=max(1, math.ceil(height / bucket)),
        record_trace=bool(trace),
        no_waypoint_cost=fixed_time(c["robots.no_waypoint_wait_s"], dt),
        face_nest=bool(c["search.localise_faces_nest"]),
        argos_pickup=argos, pickup_tol2=pickup * pickup if argos else 0.0,
        density_r2=density * density, item_bucket=item_bucket,
        inbx=max(1, math.ceil(width / item_bucket)), inby=max(1, math.ceil(height / item_bucket)),
        bodies=body > 0.0, cell_m=float(cell), body_r=body, body_d2=4.0 * body * body,
        avoid=AVOID_IANT if c["robots.avoidance"] == "iant" else AVOID_FOOTBOT,
        sense_range=sense, clear_range=clear,
        avoid_cells=round(IANT_COLLISION_M / cell), avoid_cost=fixed_time(IANT_AVOID_WAIT_S, dt),
        robot_bucket=robot_bucket, rnbx=max(1, math.ceil(width / robot_bucket)),
        rnby=max(1, math.ceil(height / robot_bucket)),
    )


def lawnmower_loop(width: int, height: int, lane_cells: float) -> np.ndarray:
    """Closed boustrophedon loop over the arena (cells): lanes along x, there and back.

    Lanes are evenly spread so that none is further than ``lane_cells``
    apart; each runs between margins of half a lane from the walls.
    """
    lanes = max(1, math.ceil(height / lane_cells))
    sp = height / lanes
    margin = min(sp / 2.0, width / 4.0)
    x0, x1 = -0.5 + margin, width - 0.5 - margin
    pts = []
    for k in range(lanes):
        y = -0.5 + sp * (k + 0.5)
        pts += [(x0, y), (x1, y)] if k % 2 == 0 else [(x1, y), (x0, y)]
    loop = pts + pts[-2::-1]
    out = [loop[0]]
    for p in loop[1:]:
        if p != out[-1]:
            out.append(p)
    return np.array(out, dtype=np.float64)


def roundel_buckets(settings: Settings, roundels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR buckets of roundel indices on a grid of ``bucket_size`` cells.

    Returns (starts, items): bucket b holds items[starts[b]:starts[b + 1]],
    in ascending roundel order.
    """
    starts = np.zeros(settings.nbx * settings.nby + 1, np.int64)
    items = np.zeros(len(roundels), np.int64)
    fill_buckets(roundels, settings.bucket_size, settings.nbx, settings.nby, starts, items)
    return starts, items


@dataclass(frozen=True)
class Plan:
    """What a config fixes for every world built from it (computed once per config
    object: a GA's evaluations and a simulate call's replicates share it)."""

    settings: Settings
    params: np.ndarray  # copied into each world, which may change its own
    path: np.ndarray  # the drone's loop (never changed by a run)
    seg_len: np.ndarray


#: Values computed once per config object, for the configs seen last, by (id, what);
#: an entry holds its config, so that the id stays unique while it is here.
_MEMO: dict[tuple[int, object], tuple[Config, object]] = {}
_MEMO_KEPT = 64


def memo_for(config: Config, what, make):
    """``make()``, computed once per config object and ``what`` (a hashable label).

    Configs are immutable, so what is derived from one stays valid; a GA's
    evaluations and a simulate call's replicates share the same config object.
    """
    key = (id(config), what)
    hit = _MEMO.get(key)
    if hit is not None and hit[0] is config:
        return hit[1]
    value = make()
    if len(_MEMO) >= _MEMO_KEPT:
        del _MEMO[next(iter(_MEMO))]
    _MEMO[key] = (config, value)
    return value


def plan_for(config: Config, trace: bool = False) -> Plan:
    """The :class:`Plan` of ``config`` (with a trace or without), computed once."""

    def make() -> Plan:
        s = make_settings(config, trace)
        path = lawnmower_loop(s.width, s.height, config["drone.lane_spacing_m"] / config["cell_m"])
        return Plan(settings=s, params=kernel_parameters(config), path=path,
                    seg_len=np.sqrt(np.diff(path[:, 0]) ** 2 + np.diff(path[:, 1]) ** 2))

    return memo_for(config, ("plan", bool(trace)), make)


def robot_starts(config: Config, s: Settings) -> np.ndarray:
    """Each robot's starting cell (int64[R, 2]): the nest's for point robots; with
    bodies, the cells nearest the nest (by distance, then row, then column) that
    keep ``START_SPACING_M`` (or two radii, if more) from the cells already taken:
    CPFA-ARGoS lays its foot-bots on a grid around the nest, 0.2 m apart
    (experiments/CPFAExample.xml at 18fc0d9, ``<distribute>``)."""
    n = int(config["robots.count"])
    if not s.bodies:
        return np.tile(np.array([s.nest_x, s.nest_y], np.int64), (n, 1))
    apart2 = max(s.body_d2, (START_SPACING_M / s.cell_m) ** 2)
    reach = int(math.ceil(math.sqrt(apart2 * n) + 2.0))
    while True:
        dx, dy = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
        dx, dy = dx.ravel(), dy.ravel()
        d2 = dx * dx + dy * dy
        order = np.lexsort((dx, dy, d2))
        taken: list[tuple[int, int]] = []
        for k in order:
            x, y = s.nest_x + int(dx[k]), s.nest_y + int(dy[k])
            if not (0 <= x < s.width and 0 <= y < s.height):
                continue
            if s.circle and (x - s.nest_x) ** 2 + (y - s.nest_y) ** 2 > s.fence_r ** 2:
                continue
            if all((x - a) ** 2 + (y - b) ** 2 >= apart2 for a, b in taken):
                taken.append((x, y))
                if len(taken) == n:
                    return np.array(taken, np.int64)
        if 2 * reach > s.width + s.height:
            raise ConfigError(
                f"robots.count = {n} robots of robots.body_radius_m = "
                f"{config['robots.body_radius_m']} do not fit in the arena; lower either")
        reach *= 2


def item_positions(config: Config, layout: TagLayout) -> np.ndarray:
    """Each item's position in the kernel's cell coordinates (float64[N, 2]): the
    layout's metres from the arena's corner, cell (i, j) centred at (i, j)."""
    cell = float(config["cell_m"])
    xy = np.empty((len(layout.x_m), 2))
    xy[:, 0] = layout.x_m / cell - 0.5
    xy[:, 1] = layout.y_m / cell - 0.5
    return xy


def build_world(config: Config, seed=None, layout_seed=None, trace: bool = False) -> World:
    """Allocate and initialise the whole state of one run.

    ``seed``: int or SeedSequence (the run's root); ``layout_seed`` replaces
    its layout child (common random numbers); ``trace`` records every agent's
    cell and state per tick. Every robot starts at the nest (around it, with
    bodies: :func:`robot_starts`), departing to a random edge cell (facts 1.4,
    step 1), drawn from the world stream before the first tick, robot by robot.
    """
    root = as_seed_sequence(seed)
    layout = build_layout(config, child(root, 0) if layout_seed is None else layout_seed)
    plan = plan_for(config, trace)
    s = plan.settings
    nrob = int(config["robots.count"])
    seeds = np.array([decision_seed_from_seedseq(child(root, 2, i)) for i in range(nrob)],
                     dtype=np.uint64)
    rs = np.zeros((nrob, N_ROBOT_COLS), np.int64)
    rs[:, R_X:R_Y + 1] = memo_for(config, "starts", lambda: robot_starts(config, s))
    rs[:, R_STATE] = DEPARTING
    rs[:, R_CARRY] = -1
    rs[:, R_NEIGH] = -1
    rs[:, R_PICKED] = -1
    rs[:, R_MEMO_SEEN] = -1
    rf = np.zeros((nrob, N_ROBOT_FCOLS))
    rf[:, F_COS] = 1.0
    ntags = len(layout.x)
    piles = np.flatnonzero(layout.sizes >= config["drone.min_cluster_size"])
    roundels = np.empty((len(piles), 2))
    roundels[:, 0] = layout.centre_x[piles]
    roundels[:, 1] = layout.centre_y[piles]
    bstart, bitems = roundel_buckets(s, roundels)
    xy = item_positions(config, layout)
    istart = np.zeros(s.inbx * s.inby + 1, np.int64)
    iitems = np.zeros(ntags if s.argos_pickup else 0, np.int64)
    if s.argos_pickup:
        fill_buckets(xy, s.item_bucket, s.inbx, s.inby, istart, iitems)
    cap = ntags + len(piles) * s.max_reports + 1
    dstate = np.zeros(N_DRONE_COLS)
    dstate[DR_X], dstate[DR_Y] = plan.path[0]
    tt = s.ticks if trace else 0
    nb = s.rnbx * s.rnby if s.bodies else 0
    fan_k = math.floor(2.0 * s.body_r + s.sense_range) if s.bodies else 0  # bodies within reach
    state = State(
        robots=Robots(ints=rs, floats=rf,
                      rng=streams_array([decision_stream(int(x)) for x in seeds])),
        tags=Tags(grid=layout.grid.copy(),
                  deliveries=np.zeros((ntags, N_DELIVERY_COLS), np.int64), xy=xy,
                  taken=np.zeros(ntags, np.uint8), bstart=istart, bitems=iitems),
        server=Server(waypoints=np.zeros((cap, N_PH_COLS), np.int64), weights=np.zeros(cap),
                      log=np.zeros((cap, N_LOG_COLS), np.int64),
                      counters=np.zeros(N_COUNTERS, np.int64)),
        drone=Drone(path=plan.path, seg_len=plan.seg_len, state=dstate, roundels=roundels,
                    reports=np.zeros(len(piles), np.int64), bstart=bstart, bitems=bitems),
        bodies=Bodies(head=np.full(nb, -1, np.int64), next=np.full(nrob, -1, np.int64),
                      prev=np.full(nrob, -1, np.int64), bucket=np.zeros(nrob, np.int64),
                      fan=np.zeros((2, 2 * fan_k + 1, 2 * fan_k + 1)),
                      near=np.zeros(nrob, np.int64)),
        trace=Trace(robots=np.zeros((tt, nrob, N_TRACE_COLS), np.int32),
                    drone=np.zeros((tt, 2), np.float32)),
        scratch=Scratch(gains=np.zeros(8),
                        ids=np.zeros(max(len(piles), ntags, nrob, 1), np.int64),
                        ring=np.zeros(FOOTBOT_SENSORS), rays=np.zeros((4, FOOTBOT_SENSORS)),
                        bear=np.zeros(max(nrob, 1)), half=np.zeros(max(nrob, 1))),
        wrng=streams_array([stream_from_seedseq(child(root, 1))]),
    )
    state.server.counters[C_REPORTS_LEFT] = len(piles) * s.max_reports
    if s.bodies:
        place_bodies(s, rs, state.bodies)
        fill_fans(s, state.bodies.fan)
    first_targets(s, rs, state.wrng)
    return World(config=config, settings=s, params=plan.params.copy(), state=state,
                 layout=layout, roundel_piles=piles, decision_seeds=seeds,
                 seed_entropy=int(root.entropy), seed_spawn_key=tuple(root.spawn_key))
