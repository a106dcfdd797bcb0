"""The server's pheromone waypoints, kept by the model's own functions (robots
facts sections 4 and 6; simulator facts sections 1.5, 1.9 and 2.4).

This is the one adapter between the iAnt server and the foraging model: the
list lives in the kernel's layout (:mod:`heteroswarm.abm.foraging.kernels.state`: ``ph``,
``phw``, ``plog``, ``counters``) and is changed only by the kernel's numba
functions, called from Python on these small arrays:

* :func:`~heteroswarm.abm.foraging.kernels.foraging.add_pheromone` lays a waypoint;
* :func:`~heteroswarm.abm.foraging.kernels.foraging.decay_pheromones` decays every
  decaying waypoint to a tick and drops those below the removal threshold;
* :func:`~heteroswarm.abm.foraging.kernels.foraging.select_pheromone` decays, then draws
  one waypoint by roulette (weight / total weight);
* :func:`~heteroswarm.abm.foraging.kernels.decisions.lay_pheromone` is the laying rule
  (iant13: U < n/t_p + c_p; cpfa7: U < PoissonCDF(n + 1; lambda_lp)).

Time: the server's trial clock, in seconds, is counted in the model's ticks
(``tick_s`` of the config), and the parameters are those the kernel runs
(:func:`heteroswarm.abm.foraging.world.kernel_parameters`: each rate converted from its
set's time base to the world's clocks, keeping its per-second meaning), so
a pheromone decays on the server as in the model (the 2015 server's
exp(-rate 2 dt_s) is cpfa7 with its rate per 0.5 s). Positions are whole
numbers in the server's frame (centimetres from the nest on the robots);
the kernel's int64 columns hold them unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from heteroswarm.abm.foraging.config import Config
from heteroswarm.abm.foraging.kernels.decisions import lay_pheromone
from heteroswarm.abm.foraging.kernels.pheromones import add_pheromone, decay_pheromones, select_pheromone
from heteroswarm.abm.foraging.kernels.state import (
    C_LOG,
    C_PHEROMONES,
    N_COUNTERS,
    N_LOG_COLS,
    N_PH_COLS,
    P_DECAYS,
    P_UPDATED,
    P_X,
    P_Y,
    SOURCE_DRONE,
    SOURCE_ROBOT,
    Server,
)
from heteroswarm.abm.foraging.world import kernel_parameters, make_settings

__all__ = ["PheromoneStore", "Waypoint", "SOURCE_DRONE", "SOURCE_ROBOT"]


@dataclass(frozen=True)
class Waypoint:
    """One live waypoint: position (server units), weight as of ``updated`` (a tick)."""

    x: int
    y: int
    weight: float
    updated: int
    decays: bool


_WARM: set = set()


def _warm(settings, params) -> None:
    """Load the compiled functions once, on scratch arrays (the first robot's
    reply should not wait for numba), drawing nothing from a trial's streams."""
    key = (settings.controller, type(settings))
    if key in _WARM:
        return
    ph, phw = np.zeros((2, N_PH_COLS), np.int64), np.zeros(2)
    plog, counters = np.zeros((2, N_LOG_COLS), np.int64), np.zeros(N_COUNTERS, np.int64)
    scratch = np.ones((1, 2), np.uint64)
    server = Server(ph, phw, plog, counters)
    add_pheromone(server, 0, 0, 1.0, 1, 0, SOURCE_ROBOT)
    decay_pheromones(settings, params, server, 1)
    select_pheromone(settings, params, server, 2, scratch)
    lay_pheromone(settings.controller, params, scratch, 0, 1)
    _WARM.add(key)


class PheromoneStore:
    """The pheromone list of one trial, in the kernel's arrays.

    ``config``: the foraging config whose rule set, parameters, ``tick_s``
    and ``pheromones.removal_threshold`` apply; ``params``: the parameter
    vector as the kernel takes it (default :func:`kernel_parameters` of the
    config; the whole-loop test gives the world's own). ``stream``: the uint64[k, 2]
    PCG32 streams of :mod:`heteroswarm.abm.rng`; row 0 draws the roulette. It is kept by
    reference, not copied, so a caller may share it (the whole-loop test
    shares it with the simulated arena, as the model's server and arena share
    one world stream). The arrays grow as needed (the kernel's are sized for
    a run; a trial has no fixed end).
    """

    def __init__(self, config: Config, stream: np.ndarray, params: np.ndarray | None = None,
                 capacity: int = 64):
        if stream.dtype != np.uint64 or stream.ndim != 2 or stream.shape[1] != 2:
            raise ValueError("stream must be a uint64[k, 2] array of PCG32 streams")
        self.settings = make_settings(config)
        self.params = np.ascontiguousarray(
            kernel_parameters(config) if params is None else params, dtype=np.float64)
        self.tick_s = float(config["tick_s"])
        self.stream = stream
        cap = max(int(capacity), 1)
        self.ph = np.zeros((cap, N_PH_COLS), np.int64)
        self.phw = np.zeros(cap)
        self.plog = np.zeros((cap, N_LOG_COLS), np.int64)
        self.counters = np.zeros(N_COUNTERS, np.int64)
        _warm(self.settings, self.params)

    # -------------------------------------------------------------- time --
    def tick_of(self, elapsed_s: float) -> int:
        """The model tick that ``elapsed_s`` seconds of the trial fall in."""
        # the small slack keeps k * tick_s / tick_s from landing on k - 1
        return int(math.floor(float(elapsed_s) / self.tick_s + 1e-9))

    # -------------------------------------------------------------- list --
    def _room(self) -> None:
        if self.counters[C_PHEROMONES] >= self.ph.shape[0]:
            grow = self.ph.shape[0]
            self.ph = np.concatenate([self.ph, np.zeros((grow, N_PH_COLS), np.int64)])
            self.phw = np.concatenate([self.phw, np.zeros(grow)])
        if self.counters[C_LOG] >= self.plog.shape[0]:
            self.plog = np.concatenate([self.plog, np.zeros_like(self.plog)])

    def _server(self) -> Server:
        """The kernel's view of the list (the arrays are replaced when they grow)."""
        return Server(self.ph, self.phw, self.plog, self.counters)

    def lay(self, x: int, y: int, tick: int, weight: float = 1.0, decays: bool = True,
            source: int = SOURCE_ROBOT) -> None:
        """Lay a waypoint at (x, y) at ``tick`` (robots: weight 1, decaying;
        the drone: the config's ``drone.waypoint_weight``, never decaying)."""
        self._room()
        add_pheromone(self._server(), int(x), int(y), float(weight), 1 if decays else 0,
                      int(tick), int(source))

    def decay(self, tick: int) -> None:
        """Decay the list to ``tick`` and forget waypoints below the threshold."""
        decay_pheromones(self.settings, self.params, self._server(), int(tick))

    def select(self, tick: int) -> tuple[int, int] | None:
        """Decay to ``tick``, then draw a waypoint by roulette (one uniform from
        row 0 of the stream, none if the list is empty): its (x, y), or None."""
        k = select_pheromone(self.settings, self.params, self._server(), int(tick), self.stream)
        if k < 0:
            return None
        return int(self.ph[k, P_X]), int(self.ph[k, P_Y])

    def lay_decision(self, streams: np.ndarray, row: int, neighbours: int) -> bool:
        """The laying rule for a find with ``neighbours`` tags around it, one
        uniform from row ``row`` of ``streams``."""
        return bool(lay_pheromone(self.settings.controller, self.params, streams, int(row),
                                  int(neighbours)))

    # ---------------------------------------------------------- snapshot --
    def state(self) -> dict:
        """The list, its log and the roulette stream as plain JSON types."""
        n, m = len(self), self.laid
        return {"ph": self.ph[:n].tolist(), "phw": self.phw[:n].tolist(),
                "plog": self.plog[:m].tolist(), "counters": self.counters.tolist(),
                "stream": [int(v) for v in self.stream.ravel()]}

    def restore(self, state: dict) -> None:
        """Take what :meth:`state` returned; the stream array is refilled in place
        (a caller may share it)."""
        counters = np.array(state["counters"], dtype=np.int64)
        ph = np.array(state["ph"], dtype=np.int64).reshape(-1, N_PH_COLS)
        plog = np.array(state["plog"], dtype=np.int64).reshape(-1, N_LOG_COLS)
        cap = max(len(ph), len(plog), 1) * 2
        self.ph = np.zeros((cap, N_PH_COLS), np.int64)
        self.phw = np.zeros(cap)
        self.plog = np.zeros((cap, N_LOG_COLS), np.int64)
        self.ph[:len(ph)] = ph
        self.phw[:len(ph)] = np.array(state["phw"], dtype=np.float64)
        self.plog[:len(plog)] = plog
        self.counters = counters
        self.stream[...] = np.array(state["stream"], dtype=np.uint64).reshape(self.stream.shape)

    # ------------------------------------------------------------ reading --
    def __len__(self) -> int:
        return int(self.counters[C_PHEROMONES])

    @property
    def laid(self) -> int:
        """Waypoints laid so far (robots and drone), forgotten ones included."""
        return int(self.counters[C_LOG])

    def waypoints_at(self, tick: int) -> list[Waypoint]:
        """The live list decayed to ``tick`` by the model's own decay, on copies:
        the store is left as it is (observers read it without changing a trial)."""
        ph, phw, plog, counters = self.ph.copy(), self.phw.copy(), self.plog.copy(), self.counters.copy()
        decay_pheromones(self.settings, self.params, Server(ph, phw, plog, counters), int(tick))
        return [Waypoint(int(ph[k, P_X]), int(ph[k, P_Y]), float(phw[k]), int(ph[k, P_UPDATED]),
                         bool(ph[k, P_DECAYS])) for k in range(int(counters[C_PHEROMONES]))]

    def waypoints(self) -> list[Waypoint]:
        """The live list as last decayed (no decay is applied here)."""
        n = len(self)
        return [Waypoint(int(self.ph[k, P_X]), int(self.ph[k, P_Y]), float(self.phw[k]),
                         int(self.ph[k, P_UPDATED]), bool(self.ph[k, P_DECAYS])) for k in range(n)]
