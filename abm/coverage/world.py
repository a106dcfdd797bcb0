"""Build a coverage world from a config (paper section 3): obstacles as segment
arrays with a lookup grid, the free-cell raster, the initial placement, and
every state array, allocated once. shapely is used here, never in a kernel.

Seeding (DESIGN.md section 4): a world's root SeedSequence has children
0 (the set-up stream: the target D, the evader's start, the agents' start
positions, headings and search headings, drawn in that order), (1, a)
(agent a's decision stream: detections and search steps) and (2, a) (agent
a's radio stream: the shadowing of the links it receives on). Every draw is
PCG32 (:mod:`heteroswarm.abm.rng`).

Initial state (eq. conn): relays uniformly at random within
``team.start_radius_m`` of the base station, each within the backbone range
of the base or of a relay placed before it (so the backbone starts
connected); ground agents likewise, each within its link range of some
relay and assigned to the nearest (paper section 2.2); all at rest, random
headings. The homogeneous team uses the same positions rule with its own
(shorter) ranges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from heteroswarm.abm.coverage.config import Config, epsilon, ranges, step_count
from heteroswarm.abm.coverage.kernels.sensing import fan_directions
from heteroswarm.abm.coverage.kernels.state import (
    BICYCLE,
    BODY,
    C_CAPTURE_STEP,
    C_RELAY_EVADER_STEP,
    C_RELAY_TARGET_STEP,
    C_TARGET_STEP,
    C_VIOLATIONS,
    CT,
    E_MODE,
    E_X,
    E_Y,
    GENERALIST,
    HOLONOMIC,
    KIND,
    M_ORBIT,
    M_SEARCH,
    M_SPRING_MASS,
    MANIPULATOR,
    MODE,
    N_AF,
    N_AI,
    N_COUNTERS,
    N_EV,
    N_RESULTS,
    PARENT,
    PSI,
    PX,
    PY,
    QOS_CONSTRAINT,
    QOS_NONE,
    QOS_RETURN,
    R_SINR_MIN,
    RELAY,
    SENSOR,
    ST,
    TH,
    VX,
    VY,
    Arena,
    Scratch,
    Settings,
    State,
    Trace,
    V,
    X,
    Y,
)
from heteroswarm.abm.errors import ConfigError
from heteroswarm.abm.rng import PCG32, stream_from_seedseq, streams_array
from heteroswarm.abm.seeding import as_seed_sequence, child

#: radio.qos by name -> the kernel's code (kernels.state QOS_*)
QOS_CODES = {"constraint": QOS_CONSTRAINT, "return": QOS_RETURN, "none": QOS_NONE}
#: placement attempts before giving up on a crowded start disk
MAX_TRIES = 100_000
#: the backbone and leaf grids have at most this many cells per side
MAX_GRID = 256


@dataclass
class World:
    """All state of one run, in the bundles the kernel takes
    (:func:`heteroswarm.abm.coverage.kernels.step.run_coverage`); the arrays are also
    attributes of their own (``af``, ``counters``, ``tr_f`` ...: :data:`VIEWS`)."""

    config: Config
    settings: Settings
    gains: np.ndarray  # float64, schema order (abm.coverage.gains)
    state: State
    arena: Arena
    scratch: Scratch
    trace: Trace
    target: tuple[float, float]
    free_cells: int
    seed_entropy: int
    seed_spawn_key: tuple = field(default=())
    #: steps run so far through :meth:`step` (``run_coverage`` does not count)
    t: int = 0

    def kernel_args(self) -> tuple:
        """The arguments of :func:`heteroswarm.abm.coverage.kernels.step.run_coverage`:
        (settings, gains, state, arena, scratch, trace)."""
        return (self.settings, self.gains, self.state, self.arena, self.scratch, self.trace)

    def run(self) -> int:
        """Run the kernel to the end (in place; from the step reached, if :meth:`step`
        went before), making the neighbour lists longer whenever a crowd needs it;
        returns the connectivity violations counted."""
        from heteroswarm.abm.coverage.kernels.step import run_coverage

        t = self.t
        while True:
            t = run_coverage(*self.kernel_args(), t)
            if t > self.settings.steps:
                break
            self._grow_neighbours()
        self.t = self.settings.steps
        return int(self.state.counters[C_VIOLATIONS])

    def step(self, steps: int = 1) -> None:
        """Advance ``steps`` steps with the kernel's single-step entry (the first call
        also stamps the initial state, as ``run_coverage`` does; the final state's
        connectivity check is :meth:`finish`)."""
        from heteroswarm.abm.coverage.kernels.step import advance, begin

        s = self.settings
        if steps < 0 or self.t + steps > s.steps:
            raise ValueError(f"steps = {steps}: {s.steps - self.t} of {s.steps} steps are left")
        if self.t == 0:
            begin(s, self.state, self.arena)
        end = self.t + steps
        while self.t < end:
            self.t = advance(self.t, end, s, self.gains, self.state, self.arena,
                             self.scratch, self.trace)
            if self.t < end:
                self._grow_neighbours()

    def finish(self) -> None:
        """The connectivity check of the state reached (as the end of ``run_coverage``)."""
        from heteroswarm.abm.coverage.kernels.step import finish

        while not finish(self.settings, self.state, self.scratch):
            self._grow_neighbours()

    def _grow_neighbours(self) -> None:
        """Twice the room in the disk-neighbour lists (a crowd outgrew them)."""
        nb_items = np.empty(2 * self.scratch.nb_items.size, np.int64)
        self.scratch = self.scratch._replace(nb_items=nb_items)

    @property
    def n(self) -> int:
        """All agents."""
        return self.settings.n

    @property
    def n_hub(self) -> int:
        """Relays (backbone agents)."""
        return self.settings.n_hub


#: World attributes that are arrays of its bundles: name -> (bundle, field)
VIEWS = {**{f: ("state", f) for f in State._fields},
         **{f: ("arena", f) for f in Arena._fields},
         **{f"tr_{f}": ("trace", f) for f in Trace._fields}}


def _view(bundle: str, name: str) -> property:
    return property(lambda self: getattr(getattr(self, bundle), name),
                    doc=f"``{bundle}.{name}``")


for _name, (_bundle, _field) in VIEWS.items():
    setattr(World, _name, _view(_bundle, _field))


# --------------------------------------------------------------- geometry --
def wall_segments(width: float, height: float) -> np.ndarray:
    """The workspace's four walls as segments (rows of x0, y0, x1, y1)."""
    return np.array([[0.0, 0.0, width, 0.0], [width, 0.0, width, height],
                     [width, height, 0.0, height], [0.0, height, 0.0, 0.0]])


def obstacle_segments(config: Config) -> np.ndarray:
    """Walls, then every obstacle polygon's edges (closed rings), float64[M, 4]."""
    rows = [wall_segments(config["workspace.width_m"], config["workspace.height_m"])]
    for poly in config.obstacles.values():
        p = np.asarray(poly, dtype=np.float64)
        q = np.roll(p, -1, axis=0)
        rows.append(np.column_stack([p, q]))
    return np.vstack(rows)


def grid_shape(width: float, height: float, cell: float) -> tuple[float, int, int]:
    """(cell, nx, ny) of a bucket grid of side >= ``cell`` and at most MAX_GRID per side."""
    cell = max(cell, max(width, height) / MAX_GRID)
    return cell, max(1, math.ceil(width / cell)), max(1, math.ceil(height / cell))


def segment_grid(segs: np.ndarray, width: float, height: float, reach: float):
    """CSR lists of the segments within ``reach`` of each grid cell (shapely distances).

    Returns (cell side, nx, ny, starts, items); an agent in a cell then finds
    every edge its ray fan or its next step can touch.
    """
    import shapely

    cell, nx, ny = grid_shape(width, height, reach)
    xs = np.arange(nx) * cell
    ys = np.arange(ny) * cell
    gx, gy = np.meshgrid(xs, ys)
    boxes = shapely.box(gx.ravel(), gy.ravel(), gx.ravel() + cell, gy.ravel() + cell)
    lines = shapely.linestrings(segs.reshape(-1, 2, 2))
    near = shapely.distance(boxes[:, None], lines[None, :]) <= reach * (1.0 + 1e-9)
    counts = near.sum(axis=1)
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    items = np.nonzero(near)[1].astype(np.int64)
    return cell, nx, ny, starts, items


def free_raster(config: Config) -> np.ndarray:
    """uint8[ny, nx]: 1 where the cell centre lies in the workspace and outside every
    obstacle (shapely.contains_xy on the union of the polygons)."""
    import shapely

    w, h, c = config["workspace.width_m"], config["workspace.height_m"], config["coverage.cell_m"]
    nx, ny = math.ceil(w / c), math.ceil(h / c)
    cx = (np.arange(nx) + 0.5) * c
    cy = (np.arange(ny) + 0.5) * c
    gx, gy = np.meshgrid(cx, cy)
    free = (gx <= w) & (gy <= h)
    if config.obstacles:
        union = shapely.union_all([shapely.Polygon(p) for p in config.obstacles.values()])
        free &= ~shapely.contains_xy(union, gx, gy)
    return free.astype(np.uint8)


def make_settings(config: Config, target: tuple[float, float], trace: bool) -> Settings:
    """The kernel's scalar settings."""
    v = config.values
    r = ranges(v, config.gains)
    w, h = v["workspace.width_m"], v["workspace.height_m"]
    hom = config.homogeneous
    sg_cell, sgx, sgy = grid_shape(w, h, v["laser.range_m"])
    # the backbone grid also finds the relays within R_s + 3 eps of a receiver (the QoS
    # prediction after a step, its isolation test): cells at least that wide
    eps = epsilon(v)
    bg_cell, bgx, bgy = grid_shape(w, h, max(r["backbone"], v["comm.ground_range_m"] + 3 * eps))
    # the radio's searches (within R_s + 3 eps) in cells that wide rather than R wide:
    # a 3 x 3 look then covers (3 (R_s + 3 eps))^2 instead of (3 R)^2
    rg_cell, rgx, rgy = grid_shape(w, h, v["comm.ground_range_m"] + 3 * eps)
    nhub = config.agents if config.mesh else int(v["team.relays"])
    pc = bool(v["radio.power_control"])
    qos = QOS_CODES[v["radio.qos"]] if pc else QOS_NONE
    margin = v["radio.qos_margin_db"] if qos == QOS_CONSTRAINT else v["radio.qos_hysteresis_db"]
    return Settings(
        steps=step_count(v), dt=float(v["dt_s"]), width=float(w), height=float(h),
        base_x=float(v["base.x_m"]), base_y=float(v["base.y_m"]),
        centre_x=float(v["target.x_m"]), centre_y=float(v["target.y_m"]),
        target_x=float(target[0]), target_y=float(target[1]),
        grasp_tol=float(v["target.grasp_tolerance_m"]),
        n_hub=nhub, n=config.agents, ground_team=hom, mesh=config.mesh,
        r_backbone=float(r["backbone"]), r_leaf=float(r["leaf"]), r_rest=float(r["rest"]),
        r_inner=float(r["inner"]), r_s=float(v["comm.ground_range_m"]), eps=float(eps),
        consensus=bool(v["consensus.enabled"]), handover=bool(v["consensus.nearest_handover"]),
        relay_vmax=float(v["relay.max_speed_m_s"]), relay_amax=float(v["relay.max_accel_m_s2"]),
        relay_view=float(v["relay.view_radius_m"]), relay_sigma=float(v["relay.camera_sigma_m"]),
        relay_avoid=bool(v["relay.avoid_obstacles"]),
        hub_vmax=float(v["sensor.max_speed_m_s"] if hom else v["relay.max_speed_m_s"]),
        sensor_vmax=float(v["sensor.max_speed_m_s"]),
        manip_vmax=float(v["manipulator.max_speed_m_s"]),
        reach=math.hypot(v["manipulator.link1_m"], v["manipulator.link2_m"]),
        wheelbase=float(v["ground.wheelbase_m"]), servo=float(v["ground.servo_gain_1_s"]),
        steer_max=float(v["ground.max_steer_rad"]),
        view_range=float(v["vision.range_m"]), view_min=float(v["vision.min_range_m"]),
        view_half=float(v["vision.half_angle_rad"]),
        view_cos=math.cos(v["vision.half_angle_rad"]), view_sigma=float(v["vision.sigma_m"]),
        laser_range=float(v["laser.range_m"]), laser_min=float(v["laser.min_range_m"]),
        rays=int(v["laser.rays"]), clearance=float(v["laser.clearance_m"]),
        evader_on=bool(v["evader.enabled"]), evader_speed=float(v["evader.speed_m_s"]),
        orbit_r=float(v["evader.orbit_radius_m"]), sense_r=float(v["evader.sense_radius_m"]),
        leash=float(v["evader.leash_m"]), catch_r=float(v["evader.catch_radius_m"]),
        power_control=bool(v["radio.power_control"]),
        additive=v["radio.shadowing"] == "additive",
        beta=float(v["radio.path_loss_exponent"]), l0=float(v["radio.reference_distance_m"]),
        gain_k=float(v["radio.gain_constant"]), sigma_db=float(v["radio.shadowing_sigma_db"]),
        decorrelation=float(v["radio.shadowing_decorrelation_m"]),
        psi0=float(v["radio.additive_median_w"]),
        threshold_lin=10.0 ** ((v["radio.threshold_db"] + v["radio.pc_margin_db"]) / 10.0),
        threshold_db=float(v["radio.threshold_db"]), qos=qos,
        qos_lin=10.0 ** ((v["radio.threshold_db"] + v["radio.qos_margin_db"]) / 10.0),
        qos_exit_db=float(v["radio.threshold_db"] + margin),
        pmax=float(v["radio.max_power_w"]), pmin=float(v["radio.max_power_w"]) * 1e-9,
        noise=float(v["radio.noise_w"]), lmin=float(v["radio.min_distance_m"]),
        pc_iters=int(v["radio.iterations"]),
        cell=float(v["coverage.cell_m"]),
        camera_every=max(1, round(v["output.curve_interval_s"] / v["dt_s"])),
        ncx=math.ceil(w / v["coverage.cell_m"]), ncy=math.ceil(h / v["coverage.cell_m"]),
        sg_cell=float(sg_cell), sgx=sgx, sgy=sgy, bg_cell=float(bg_cell), bgx=bgx, bgy=bgy,
        rg_cell=float(rg_cell), rgx=rgx, rgy=rgy,
        record_trace=bool(trace),
    )


# -------------------------------------------------------------- placement --
class _Placer:
    """Rejection sampling of points from the set-up stream (uniform in a disk)."""

    def __init__(self, stream: PCG32, config: Config, segs: np.ndarray):
        import shapely

        self.rng = stream
        self.w = config["workspace.width_m"]
        self.h = config["workspace.height_m"]
        self.clear = max(config["laser.clearance_m"], 1e-6)
        polys = [shapely.Polygon(p) for p in config.obstacles.values()]
        self.union = shapely.union_all(polys) if polys else None

    def ok(self, x: float, y: float) -> bool:
        """Whether (x, y) is inside the workspace and clear of the obstacles."""
        import shapely

        c = self.clear
        if not (c <= x <= self.w - c and c <= y <= self.h - c):
            return False
        if self.union is None:
            return True
        return self.union.distance(shapely.Point(x, y)) > c

    def in_disk(self, cx: float, cy: float, radius: float) -> tuple[float, float]:
        """A uniform point of the disk of ``radius`` about (cx, cy), from the set-up stream."""
        ang = 2.0 * math.pi * self.rng.uniform()
        r = radius * math.sqrt(self.rng.uniform())
        return cx + r * math.cos(ang), cy + r * math.sin(ang)


def hub_count(config: Config) -> int:
    """Backbone agents: the relays, or every agent of the homogeneous mesh."""
    return config.agents if config.mesh else int(config["team.relays"])


def place_agents(config: Config, placer: _Placer) -> tuple[np.ndarray, np.ndarray]:
    """Start positions (n, 2) and the leaves' relays (nearest relay), from the set-up stream."""
    v = config.values
    r = ranges(v, config.gains)
    bx, by = v["base.x_m"], v["base.y_m"]
    start = v["team.start_radius_m"]
    nhub = hub_count(config)
    n = config.agents
    pos = np.zeros((n, 2))
    rb2 = (0.999 * r["backbone"]) ** 2
    rl2 = (0.999 * r["leaf"]) ** 2
    # with the QoS constraint a ground agent starts quiet: at most one relay (its
    # nearest, which it is assigned to) within R_s, so it starts interference-free
    quiet = v["radio.power_control"] and v["radio.qos"] == "constraint"
    q2 = (1.001 * v["comm.ground_range_m"]) ** 2
    for a in range(n):
        hub = a < nhub
        for _ in range(MAX_TRIES):
            x, y = placer.in_disk(bx, by, start)
            if not placer.ok(x, y):
                continue
            if hub:
                anchors = np.vstack([[bx, by], pos[:a]])
                lim = rb2
            else:
                anchors = pos[:nhub]
                lim = rl2
            d2 = np.sum((anchors - (x, y)) ** 2, axis=1)
            if np.min(d2) <= lim and (hub or not quiet or np.sum(d2 <= q2) <= 1):
                break
        else:
            raise ConfigError(f"team.start_radius_m = {start}: could not place agent {a} "
                              f"connected, clear of obstacles{' and quiet' if quiet and not hub else ''}"
                              f" in {MAX_TRIES} tries")
        pos[a] = (x, y)
    d2 = np.sum((pos[nhub:, None, :] - pos[None, :nhub, :]) ** 2, axis=2)
    parents = np.argmin(d2, axis=1) if n > nhub else np.zeros(0, np.int64)
    return pos, parents.astype(np.int64)


def place_target(config: Config, placer: _Placer) -> tuple[float, float]:
    """D, uniformly within target.region_radius_m of c_varsigma and clear of obstacles."""
    cx, cy, rad = config["target.x_m"], config["target.y_m"], config["target.region_radius_m"]
    for _ in range(MAX_TRIES):
        x, y = placer.in_disk(cx, cy, rad)
        if placer.ok(x, y):
            return x, y
    raise ConfigError(f"target.region_radius_m = {rad}: no free place for the target D "
                      f"near ({cx}, {cy})")


def place_evader(config: Config, placer: _Placer, target) -> tuple[float, float]:
    """The evader starts on its orbit around D at a random phase (a free point)."""
    r = config["evader.orbit_radius_m"]
    for _ in range(MAX_TRIES):
        ang = 2.0 * math.pi * placer.rng.uniform()
        x, y = target[0] + r * math.cos(ang), target[1] + r * math.sin(ang)
        if placer.ok(x, y):
            return x, y
    return target


# ------------------------------------------------------------------ world --
def agent_arrays(config: Config, pos, vel, headings, psis, parents):
    """The agents' float and integer columns (:mod:`...kernels.state`) at the start:
    positions, headings and search headings as placed, at rest unless ``vel`` says
    otherwise, kinds and bodies of the team, relays in spring-mass mode, ground agents
    searching."""
    v = config.values
    n = config.agents
    nhub = hub_count(config)
    af = np.zeros((n, N_AF))
    ai = np.zeros((n, N_AI), np.int64)
    af[:, X] = pos[:, 0]
    af[:, Y] = pos[:, 1]
    af[:, PX] = pos[:, 0]
    af[:, PY] = pos[:, 1]
    af[:, TH] = headings
    af[:, CT] = np.cos(headings)
    af[:, ST] = np.sin(headings)
    af[:, PSI] = psis
    if config.mesh:
        kinds = np.full(n, GENERALIST, np.int64)
    else:
        kinds = np.array([RELAY] * nhub + [SENSOR] * int(v["team.sensors"])
                         + [MANIPULATOR] * int(v["team.manipulators"]), np.int64)
    ai[:, KIND] = kinds
    ai[:, BODY] = BICYCLE
    if not config.homogeneous:
        ai[:nhub, BODY] = HOLONOMIC
        af[:nhub, VX] = vel[:nhub, 0]
        af[:nhub, VY] = vel[:nhub, 1]
    bic = ai[:, BODY] == BICYCLE
    # a bicycle's planar velocity lies along its heading: keep the given speed's projection
    speed = vel[:, 0] * np.cos(headings) + vel[:, 1] * np.sin(headings)
    af[bic, V] = speed[bic]
    af[bic, VX] = speed[bic] * np.cos(headings[bic])
    af[bic, VY] = speed[bic] * np.sin(headings[bic])
    ai[:, PARENT] = -1
    ai[nhub:, PARENT] = parents
    ai[:nhub, MODE] = M_SPRING_MASS
    ai[nhub:, MODE] = M_SEARCH
    return af, ai


def build_world(config: Config, seed=None, trace: bool = False, initial: dict | None = None) -> World:
    """Allocate and initialise the whole state of one run.

    ``seed``: int or SeedSequence (the run's root); ``trace``: record every
    agent per step. ``initial`` (tests: adversarial starts) may replace any of
    ``positions`` (n, 2), ``velocities`` (n, 2), ``headings`` (n,),
    ``parents`` (n_leaf,) and ``evader`` (2,) after the random placement.
    """
    root = as_seed_sequence(seed)
    v = config.values
    segs = obstacle_segments(config)
    placer = _Placer(PCG32(*stream_from_seedseq(child(root, 0))), config, segs)
    target = place_target(config, placer)
    evader = place_evader(config, placer, target)
    pos, parents = place_agents(config, placer)
    n = config.agents
    nhub = hub_count(config)
    nleaf = n - nhub
    headings = np.array([2.0 * math.pi * placer.rng.uniform() - math.pi for _ in range(n)])
    psis = np.array([2.0 * math.pi * placer.rng.uniform() - math.pi for _ in range(n)])
    vel = np.zeros((n, 2))
    if initial:
        unknown = set(initial) - {"positions", "velocities", "headings", "parents", "evader"}
        if unknown:
            raise ValueError(f"unknown initial keys {sorted(unknown)}")
        pos = np.array(initial.get("positions", pos), dtype=np.float64).reshape(n, 2)
        vel = np.array(initial.get("velocities", vel), dtype=np.float64).reshape(n, 2)
        headings = np.array(initial.get("headings", headings), dtype=np.float64).reshape(n)
        parents = np.array(initial.get("parents", parents), dtype=np.int64).reshape(nleaf)
        evader = tuple(float(c) for c in initial.get("evader", evader))
    s = make_settings(config, target, trace)
    af, ai = agent_arrays(config, pos, vel, headings, psis, parents)
    ev = np.zeros(N_EV)
    ev[E_X], ev[E_Y] = evader
    ev[E_MODE] = M_ORBIT
    sg_cell, _, _, sg_start, sg_items = segment_grid(
        segs, v["workspace.width_m"], v["workspace.height_m"], v["laser.range_m"])
    assert sg_cell == s.sg_cell
    free = free_raster(config)
    steps = s.steps
    tt = steps if trace else 0
    counters = np.zeros(N_COUNTERS, np.int64)
    for c in (C_CAPTURE_STEP, C_TARGET_STEP, C_RELAY_EVADER_STEP, C_RELAY_TARGET_STEP):
        counters[c] = -1
    results = np.zeros(N_RESULTS)
    results[R_SINR_MIN] = math.inf
    state = State(
        af=af, ai=ai, ev=ev,
        power=np.full(nhub, s.pmin if v["radio.power_control"] else s.pmax),
        shadow=np.zeros((nhub, nleaf)), shadow_step=np.full((nhub, nleaf), -2, np.int64),
        astreams=streams_array([stream_from_seedseq(child(root, 1, a)) for a in range(n)]),
        rstreams=streams_array([stream_from_seedseq(child(root, 2, a)) for a in range(n)]),
        stamp=np.full(free.shape, -1, np.int32), rstamp=np.full(free.shape, -1, np.int32),
        counters=counters, results=results, curves=np.zeros((steps + 1, 3), np.int64),
        camera=np.zeros((nhub, 2)))
    arena = Arena(segs=segs, sg_start=sg_start, sg_items=sg_items, free=free,
                  fan=fan_directions(s.rays))
    trace_arrays = Trace(
        f=np.zeros((tt, n + 1, 4), np.float32), i=np.zeros((tt, n + 1, 2), np.int16),
        sinr=np.zeros((tt, n), np.float32), power=np.zeros((tt, nhub), np.float32),
        edges=np.zeros((tt, 3 * (nhub + 1) + 3, 2), np.int16), ne=np.zeros(tt, np.int32))
    return World(
        config=config, settings=s, gains=config.gains.copy(), state=state, arena=arena,
        scratch=make_scratch(s, segs.shape[0]), trace=trace_arrays,
        target=target, free_cells=int(free.sum()), seed_entropy=int(root.entropy),
        seed_spawn_key=tuple(root.spawn_key),
    )


#: the disk-neighbour lists hold every pair up to this many backbone nodes; beyond,
#: 8 per node (World.run makes more room for a denser crowd)
ALL_PAIRS_NODES = 512


def make_scratch(s: Settings, n_segs: int) -> Scratch:
    """The work arrays of one step (:class:`Scratch`), allocated once."""
    nh = s.n_hub
    m = nh + 1
    nl = s.n - nh
    cap = m * (m - 1) if m <= ALL_PAIRS_NODES else 8 * m + 16
    i64 = np.int64
    return Scratch(
        bx=np.empty(m), by=np.empty(m), bg_start=np.empty(s.bgx * s.bgy + 1, i64),
        bg_items=np.empty(m, i64), cell_of=np.empty(m, i64), nb_start=np.empty(m + 1, i64),
        nb_items=np.empty(max(cap, 1), i64), gg_start=np.empty(m + 1, i64),
        gg_items=np.empty(6 * m + 12, i64), seen=np.empty(m, i64), queue=np.empty(m, i64),
        counts=np.empty(nh, i64), snap=np.empty(m, i64), blocked=np.empty(m, i64),
        leaf_start=np.empty(m + 1, i64), leaf_items=np.empty(max(nl, 1), i64),
        hubs=np.empty(nh + 1, i64), srv_tx=np.empty(max(nl, 1), i64),
        srv_a=np.empty(max(nl, 1)), srv_s=np.empty(max(nl, 1)),
        int_start=np.empty(nl + 1, i64), int_tx=np.empty(max(nl * nh, 1), i64),
        int_a=np.empty(max(nl * nh, 1)), int_s=np.empty(max(nl * nh, 1)),
        pscratch=np.empty(nh), cand=np.empty(max(n_segs, 1), i64),
        disks=np.empty((m + nl + 2, 3)), rpx=np.empty(nh), rpy=np.empty(nh),
        rg_start=np.empty(s.rgx * s.rgy + 1, i64), rg_items=np.empty(m, i64),
        rcell_of=np.empty(m, i64),
        lg_start=np.empty(s.rgx * s.rgy + 1, i64), lg_items=np.empty(max(nl, 1), i64),
        lcell=np.empty(max(nl, 1), i64), cg_start=np.empty(s.bgx * s.bgy + 1, i64),
        cg_items=np.empty(max(nl, 1), i64), nearest=np.empty(max(nl, 1), i64),
        iso=np.zeros(nl + 1, i64), reach2=np.full(max(nl, 1), -1.0), near=np.empty(max(nl, 1), i64),
        undo_j=np.zeros(nh + 1, i64), undo_p=np.empty(nh))
