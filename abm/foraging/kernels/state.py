"""State layout of the foraging kernel.

The kernel's state is one :class:`State`: a NamedTuple of bundles (robots,
tags, server, drone, trace, scratch), each a NamedTuple of packed arrays whose
columns are the constants below, plus :class:`Settings`, a NamedTuple of
scalars. A kernel function takes the bundle it works on, so no entry takes
more than a handful of arguments; the hot inner functions take the few arrays
or scalars they touch (numba passes a tuple by value, field by field).

Coordinates are in cells: cell (i, j) has its centre at (i, j); the arena
spans [-0.5, W - 0.5] x [-0.5, H - 0.5]. The grid holds each cell's tag index, -1
for none, or -2 - index for a tag already found that stays on the floor
(``old_tags``). Time is in ticks, and the time an
action takes is counted in fixed-point ticks of ``FP_ONE`` units, so that a
robot's clock (its search step, turn, travel of one cell, pauses) keeps the
physical robot's durations whatever the tick: each tick a robot acts until
its actions have used the tick, and carries what they used beyond it into
the next ticks (``R_DELAY``). Everything is allocated once by
:mod:`heteroswarm.abm.foraging.world` and changed in place by the kernels.
"""

from typing import NamedTuple

import numpy as np

#: One tick in the kernel's fixed-point time unit.
FP_ONE = 1 << 20

# Robot states. SCANNING (the pause counting a find's neighbours) ends in
# RETURNING, AT_NEST (the pause at the nest) in DEPARTING; a pause of 0 s
# skips its state.
DEPARTING = 0
SEARCHING = 1
RETURNING = 2
SCANNING = 3
AT_NEST = 4
STATE_NAMES = ("departing", "searching", "returning", "scanning", "at_nest")

# Columns of the robot state, int64[R, N_ROBOT_COLS].
R_X = 0  # cell
R_Y = 1
R_TX = 2  # target cell
R_TY = 3
R_STATE = 4  # DEPARTING / SEARCHING / RETURNING / SCANNING / AT_NEST
R_INFORMED = 5  # 0 none, 1 pheromone, 2 memory
R_TSEARCH = 6  # search-step counter of the turning rule
R_MOVES = 7  # iant13: search steps since the walk began
R_DELAY = 8  # time already used beyond the current tick (FP_ONE units)
R_CARRY = 9  # tag index carried, or -1
R_NEIGH = 10  # tags counted around the find, or -1
R_FX = 11  # remembered (perturbed) site of the find
R_FY = 12
R_CHECK = 13  # travel time since the last give-up check (FP_ONE units)
R_SINCE_LOC = 14  # search steps since the last re-localisation
R_PICKED = 15  # tick the carried tag was picked up, or -1
R_AVOID = 16  # cells left of an avoidance drive along the heading (iant avoidance)
# A foot-bot's memo of its last CollisionDetection: what it saw (its cell, the
# offsets of the bodies within reach as bits) and what it did (the turns' time or
# -1, whether it then stepped); F_MEMO_IN and F_MEMO_OUT hold its heading before
# and after. (In the robots' arrays, not arrays of their own: the out-of-line search
# step takes its bundles by value, every array some ten machine words.)
R_MEMO_X = 17
R_MEMO_Y = 18
R_MEMO_SEEN = 19  # bit (dy + K) (2K + 1) + dx + K for each body; -1: nothing kept
R_MEMO_COST = 20
R_MEMO_STEP = 21
N_ROBOT_COLS = 22

# Columns of the robot float state, float64[R, N_ROBOT_FCOLS]: the heading
# and its cosine and sine, computed once whenever the heading changes.
F_HEADING = 0  # rad
F_COS = 1
F_SIN = 2
F_MEMO_IN = 3  # rad
F_MEMO_OUT = 4
N_ROBOT_FCOLS = 5

# Columns of the pheromone list, int64[cap, N_PH_COLS] (+ float64[cap] weights).
P_X = 0
P_Y = 1
P_UPDATED = 2  # tick of the last decay
P_DECAYS = 3  # 0 for drone waypoints
P_ID = 4  # row of its lay event in the log
N_PH_COLS = 5

# Columns of the lay log, int64[cap, N_LOG_COLS].
L_TICK = 0
L_X = 1
L_Y = 2
L_SOURCE = 3  # SOURCE_ROBOT or SOURCE_DRONE
L_REMOVED = 4  # tick the server dropped it (decayed below the threshold), or -1
N_LOG_COLS = 5
SOURCE_ROBOT = 0
SOURCE_DRONE = 1

# Columns of the delivery record, int64[n_tags, N_DELIVERY_COLS].
D_TICK = 0
D_ROBOT = 1
D_TAG = 2
D_PICKED = 3  # tick the tag was picked up
N_DELIVERY_COLS = 4

# Counters, int64[N_COUNTERS].
C_PHEROMONES = 0  # live pheromones
C_LOG = 1  # lay events logged
C_DELIVERIES = 2
C_REPORTS_LEFT = 3  # drone waypoints still possible (roundels x max_reports, minus those laid)
C_TICK = 4  # the next tick to run (ticks run so far)
N_COUNTERS = 5

# Drone kinematic state, float64[N_DRONE_COLS].
DR_X = 0  # cells
DR_Y = 1
DR_OFFSET = 2  # cells along the current segment
DR_SEG = 3  # current segment (integer valued)
N_DRONE_COLS = 4

# Trace columns, int32[T, R, N_TRACE_COLS].
T_X = 0
T_Y = 1
T_STATE = 2
T_CARRY = 3  # tag index carried, or -1
N_TRACE_COLS = 4


class Settings(NamedTuple):
    """Scalar settings of a run, already in cells, ticks and FP_ONE time units."""

    width: int  # cells
    height: int  # cells
    nest_x: int
    nest_y: int
    ticks: int
    controller: int  # RuleSet.id
    turn_every: int  # iant13: search steps per turn
    cell_cost: int  # time to travel one cell
    check_cost: int  # travel time between two give-up checks
    step_cost: int  # one search step, turning excluded
    pass_cost: int  # one turning pass
    turn_chunk: float  # rad turned by one pass at most
    rad_cost: float  # rotation time per radian (FP_ONE units)
    look_turning: bool  # look after every turning pass
    timed_turns: bool  # turning takes time or looks (pass_cost, rad_cost or look_turning)
    scan_cost: int  # pause after a find, scanning for its neighbours
    nest_cost: int  # pause at the nest after each trip
    localise_rate: float  # per step: P(re-localise after k steps) = 1 - exp(-rate k)
    localise_cost: int
    old_tags: bool  # found tags stay on the floor (grid -2 - index): read as old, counted
    pickup_r2: float  # cells^2; 0: the robot sees the next cell along its heading
    pickup_reach: int  # cells to scan each way when pickup_r2 > 0
    nest_r2: float  # cells^2: home within this of the nest centre
    circle: bool  # a circular fence inscribed in the arena
    fence_r: float  # its radius, cells
    fence_gain: float  # steering back: 1 - exp(-fence_gain (r - fence_r)), per cell
    p_tag: float  # chance of detecting a tag looked at
    p_neighbour: float  # chance of counting a neighbouring tag
    loc_ax: float  # localisation error SD = max(a d + b, 0), cells, per axis
    loc_bx: float
    loc_ay: float
    loc_by: float
    trv_ax: float  # travel error SD, cells
    trv_bx: float
    trv_ay: float
    trv_by: float
    ph_threshold: float  # pheromone removal weight
    drone_on: bool
    drone_speed: float  # cells per tick
    drone_look_every: int  # ticks between two looks of the camera
    view_radius: float  # cells
    phi: float  # cells
    drone_sigma: float  # cells, SD of the reported position per axis
    waypoint_weight: float
    max_reports: int
    bucket_size: float  # cells per roundel bucket side
    nbx: int  # roundel buckets along x
    nby: int
    record_trace: bool
    no_waypoint_cost: int  # extra pause at the nest when the server sends no waypoint
    face_nest: bool  # an in-search re-localisation turns the robot to face the nest
    argos_pickup: bool  # items at continuous positions, CPFA-ARGoS's pickup and density
    pickup_tol2: float  # cells^2: an item closer than this (squared) is found
    density_r2: float  # cells^2: items closer than this count as a find's neighbours
    item_bucket: float  # cells per item bucket side
    inbx: int  # item buckets along x
    inby: int
    bodies: bool  # robots are discs that never overlap
    cell_m: float  # m per cell (the foot-bot's readings are in metres)
    body_d2: float  # cells^2: (2 body radius)^2, the least squared distance of two centres
    body_r: float  # cells
    avoid: int  # AVOID_FOOTBOT or AVOID_IANT
    sense_range: float  # cells: proximity ring range (footbot) or collision distance (iant)
    clear_range: float  # cells: iant: turn until nothing is this close ahead
    avoid_cells: int  # iant: cells of the drive after turning away
    avoid_cost: int  # iant: the wait after turning away
    robot_bucket: float  # cells per robot bucket side
    rnbx: int  # robot buckets along x
    rnby: int


#: Avoidance behaviours of robots with bodies (``avoid``).
AVOID_FOOTBOT = 0
AVOID_IANT = 1


# ---------------------------------------------------------------- bundles --
class Robots(NamedTuple):
    """The ground robots."""

    ints: np.ndarray  # int64[R, N_ROBOT_COLS]: R_* columns
    floats: np.ndarray  # float64[R, N_ROBOT_FCOLS]: heading (rad), its cosine and sine
    rng: np.ndarray  # uint64[R, 2]: each robot's decision stream


class Tags(NamedTuple):
    """The tags on the floor and the record of those delivered. The cell rule reads
    ``grid``; CPFA-ARGoS's pickup reads the items' positions through their buckets."""

    grid: np.ndarray  # int32[H, W]: tag index, -1, or -2 - index (found, still there)
    deliveries: np.ndarray  # int64[n_tags, N_DELIVERY_COLS]
    xy: np.ndarray  # float64[n_tags, 2]: each item's position, cells
    taken: np.ndarray  # uint8[n_tags]: 1 once picked up
    bstart: np.ndarray  # int64 CSR starts of the item buckets
    bitems: np.ndarray  # int64 item indices per bucket, ascending


class Bodies(NamedTuple):
    """Robot buckets for robots with bodies: a doubly linked list per bucket."""

    head: np.ndarray  # int64[rnbx rnby]: first robot of each bucket, or -1
    next: np.ndarray  # int64[R]: the next robot in its bucket, or -1
    prev: np.ndarray  # int64[R]: the previous one, or -1
    bucket: np.ndarray  # int64[R]: the bucket each robot is in
    # bearing and fan half-width (rad) of a body at offset (dx, dy), index [dy + K, dx + K],
    # K the sensing reach in whole cells
    fan: np.ndarray  # float64[2, 2K + 1, 2K + 1]
    # the robots a moving robot could touch in its one-cell move (bodies.move_body)
    near: np.ndarray  # int64[R]


class Server(NamedTuple):
    """The server's pheromone list (insertion order), its lay log and the run's counters."""

    waypoints: np.ndarray  # int64[cap, N_PH_COLS]
    weights: np.ndarray  # float64[cap]
    log: np.ndarray  # int64[cap, N_LOG_COLS]
    counters: np.ndarray  # int64[N_COUNTERS]


class Drone(NamedTuple):
    """The drone's loop, its kinematic state and the roundels it can see."""

    path: np.ndarray  # float64[K, 2] closed lawnmower loop, cells
    seg_len: np.ndarray  # float64[K - 1]
    state: np.ndarray  # float64[N_DRONE_COLS]
    roundels: np.ndarray  # float64[M, 2], cells
    reports: np.ndarray  # int64[M] waypoints laid per roundel
    bstart: np.ndarray  # int64 CSR starts of the roundel buckets
    bitems: np.ndarray  # int64 roundel indices per bucket, ascending


class Trace(NamedTuple):
    """Per-tick records (zero rows when not recorded)."""

    robots: np.ndarray  # int32[T, R, N_TRACE_COLS]
    drone: np.ndarray  # float32[T, 2]


class Scratch(NamedTuple):
    """Work buffers, contents meaningless between calls."""

    gains: np.ndarray  # float64[8]: a goal step's gain per neighbour
    ids: np.ndarray  # int64[max(M, n_tags, R, 1)]: candidates of a drone look or a pickup
    ring: np.ndarray  # float64[24]: the foot-bot's nearest hit per proximity sensor
    rays: np.ndarray  # float64[4, 24]: each sensor's ray: origin x, y, direction x, y (cells)
    bear: np.ndarray  # float64[max(R, 1)]: bearings of the bodies near a foot-bot (rad)
    half: np.ndarray  # float64[max(R, 1)]: the half-width of each one's fan of rays (rad)


class State(NamedTuple):
    """Everything a run changes; ``wrng`` is the world stream, uint64[1, 2]."""

    robots: Robots
    tags: Tags
    server: Server
    drone: Drone
    bodies: Bodies
    trace: Trace
    scratch: Scratch
    wrng: np.ndarray


class Walk(NamedTuple):
    """What a search step reads and changes: the parts of a :class:`State` it passes
    to the (out-of-line) search step, so that the rest is never copied into the call."""

    robots: Robots
    tags: Tags
    bodies: Bodies
    scratch: Scratch
    wrng: np.ndarray
