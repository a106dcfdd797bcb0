"""State layout of the foraging kernel.

The kernel's state is a handful of packed arrays (column constants below)
plus :class:`Settings`, a NamedTuple of scalars. Packing matters for speed:
numba reference-counts every array passed to a call, so hot functions take
few arrays (see bench/README.md).

Coordinates are in cells: cell (i, j) has its centre at (i, j); the arena
spans [-0.5, W - 0.5] x [-0.5, H - 0.5]. Time is in ticks. Everything is
allocated once by :mod:`abm.foraging.world` and changed in place by the kernels.
"""

from typing import NamedTuple

# Robot states (the nest logic runs on arrival and sends the robot out again).
DEPARTING = 0
SEARCHING = 1
RETURNING = 2
STATE_NAMES = ("departing", "searching", "returning")

# Columns of the robot state, int64[R, N_ROBOT_COLS].
R_X = 0  # cell
R_Y = 1
R_TX = 2  # target cell
R_TY = 3
R_STATE = 4  # DEPARTING / SEARCHING / RETURNING
R_INFORMED = 5  # 0 none, 1 pheromone, 2 memory
R_TSEARCH = 6  # search-step counter of the turning rule
R_MOVES = 7  # iant13: search steps since the walk began
R_DELAY = 8  # idle ticks left
R_CARRY = 9  # tag index carried, or -1
R_NEIGH = 10  # tags counted around the find, or -1
R_FX = 11  # remembered (perturbed) site of the find
R_FY = 12
N_ROBOT_COLS = 13

# Columns of the robot float state, float64[R, N_ROBOT_FCOLS]: the heading
# and its cosine and sine, computed once whenever the heading changes.
F_HEADING = 0  # rad
F_COS = 1
F_SIN = 2
N_ROBOT_FCOLS = 3

# Columns of the pheromone list, int64[cap, N_PH_COLS] (+ float64[cap] weights).
P_X = 0
P_Y = 1
P_UPDATED = 2  # tick of the last decay
P_DECAYS = 3  # 0 for drone waypoints
N_PH_COLS = 4

# Columns of the lay log, int64[cap, N_LOG_COLS].
L_TICK = 0
L_X = 1
L_Y = 2
L_SOURCE = 3  # SOURCE_ROBOT or SOURCE_DRONE
N_LOG_COLS = 4
SOURCE_ROBOT = 0
SOURCE_DRONE = 1

# Columns of the delivery record, int64[n_tags, N_DELIVERY_COLS].
D_TICK = 0
D_ROBOT = 1
D_TAG = 2
N_DELIVERY_COLS = 3

# Counters, int64[N_COUNTERS].
C_PHEROMONES = 0  # live pheromones
C_LOG = 1  # lay events logged
C_DELIVERIES = 2
C_REPORTS_LEFT = 3  # drone waypoints still possible (roundels x max_reports, minus those laid)
N_COUNTERS = 4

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
N_TRACE_COLS = 3


class Settings(NamedTuple):
    """Scalar settings of a run, already in cells and ticks."""

    width: int  # cells
    height: int  # cells
    nest_x: int
    nest_y: int
    ticks: int
    controller: int  # RuleSet.id
    search_delay: int  # iant13: ticks per search step
    turn_every: int  # iant13: search steps per turn
    scan_ticks: int  # pause after a find, scanning for neighbours
    nest_ticks: int  # pause at the nest after each trip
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
    view_radius: float  # cells
    phi: float  # cells
    drone_sigma: float  # cells, SD of the reported position per axis
    waypoint_weight: float
    max_reports: int
    bucket_size: float  # cells per roundel bucket side
    nbx: int  # roundel buckets along x
    nby: int
    record_trace: bool
