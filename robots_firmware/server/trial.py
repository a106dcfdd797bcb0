"""The iAnt server's logic without sockets: one received line in, one outcome
out, in one of the dialects of :mod:`~heteroswarm.robots_firmware.server.lines`
(robots facts sections 4 and 6; the 2013 server's ABSServerController.m, the
2015 server's PheromoneController.m, ServerController.m and DroneController.m).

:class:`Trial` keeps what a trial knows: the robots that registered (by
MAC), the tags found, each robot's pending pheromone, the drone's last
position, and the pheromone list (:class:`~heteroswarm.robots_firmware.server.pheromones.PheromoneStore`,
the model's functions). :meth:`Trial.handle` is deterministic given the
line, the connection's robot and the trial clock, so replaying a trial's
event log rebuilds its state exactly (:mod:`heteroswarm.robots_firmware.server.journal`).

Randomness (DESIGN.md section 4): one root SeedSequence per trial; child 0
is the roulette's PCG32 stream, child (1, m) the laying stream of the robot
whose MAC is the 48-bit number m, so a robot's draws do not depend on the
order robots register.

The laying draw (``laying``): ``"original"``, the dialect's own server's
(2013: ``arc4random()/INT_MAX <= n/t_p + c_p``, a uniform on [0, 2), S13
ABSServerController.m:316; 2015: ``U < PoissonCDF(n; lambda)`` on the iPod's
count, which includes the found tag, S15 PheromoneController.m:76), or
``"model"``, the model's rule (:func:`~heteroswarm.abm.foraging.kernels.decisions.lay_pheromone`)
on the model's count (the found tag excluded). The two differ only in 2013,
where the original's [0, 2) draw halves every laying probability; for the
heteroswarm dialect both are the model's.
"""

from __future__ import annotations

import dataclasses
import re
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from heteroswarm.abm.foraging.config import Config
from heteroswarm.abm.foraging.kernels.decisions import poisson_cdf
from heteroswarm.abm.foraging.params import convert_vector
from heteroswarm.abm.rng import stream_from_seedseq, streams_array, uniform
from heteroswarm.abm.seeding import as_seed_sequence, child
from heteroswarm.robots_firmware.server.lines import (
    D2013,
    HETEROSWARM,
    OK,
    Dialect,
    LineError,
    Mocap,
    Register,
    Relay,
    Roundel,
    Status,
    TagQuery,
    check_dialect,
    error_reply,
    parameters_reply,
    parse,
    pheromone_reply,
    tag_reply,
)
from heteroswarm.robots_firmware.server.pheromones import SOURCE_DRONE, SOURCE_ROBOT, PheromoneStore

__all__ = ["Outcome", "Robot", "Trial", "file_stem"]


def file_stem(name: str) -> str:
    """A robot's name as the stem of its CSV file (``:`` of a MAC becomes ``-``)."""
    return re.sub(r"[^A-Za-z0-9._-]", "-", name)


@dataclass
class Robot:
    """What the server knows of one robot (kept across reconnections)."""

    mac: str
    name: str
    file: str  # its tag-event CSV, in the trial directory
    registrations: int = 0
    t_us: int | None = None  # last status: the robot's clock (us) and position (cm)
    x: int | None = None
    y: int | None = None
    statuses: int = 0
    finds: int = 0
    homes: int = 0
    laid: int = 0  # pheromones laid from its finds
    pending: tuple[int, int, int] | None = None  # (x, y, tag) laid at its next home


@dataclass
class Outcome:
    """What one line did.

    ``reply``: the line to send back (no line ending), or None; ``bind``:
    the MAC the connection speaks for from now on; ``relay``: (MAC, line) to
    send to another robot; ``tag_line``: the raw line for the robot's CSV;
    ``record``: the journal's fields (see ``journal.EVENT_COLUMNS``).
    """

    kind: str
    reply: str | None
    record: dict = field(default_factory=dict)
    bind: str | None = None
    relay: tuple[str, str] | None = None
    tag_line: tuple[str, str] | None = None  # (file, line)

    @property
    def error(self) -> bool:
        return self.kind == "error"


class Trial:
    """The state and rules of one trial.

    ``config``: the foraging config (rule set, parameters, ``tick_s``,
    removal threshold, drone waypoint weight). ``seed``: int, SeedSequence
    or None (fresh entropy; read it back from :attr:`root`). ``names``: MAC
    -> name; ``known_only``: refuse MACs not in ``names`` (else they are
    served under their MAC). ``roulette``: a uint64[k, 2] stream array to
    draw the roulette from instead of the seed's child 0, kept by reference
    (the whole-loop test shares the arena's world stream); ``parameters``:
    the vector the kernel would run (default: the config's, converted as
    the model converts them), given by the whole-loop test as its world's.
    ``dialect``: a :class:`~heteroswarm.robots_firmware.server.lines.Dialect`
    or its name (None: the one the config's robots spoke, see
    :func:`check_dialect`); ``laying``: ``"original"`` or ``"model"``.
    """

    def __init__(self, config: Config, seed=None, names: dict[str, str] | None = None,
                 known_only: bool = False, roulette: np.ndarray | None = None,
                 parameters: np.ndarray | None = None, dialect: Dialect | str | None = None,
                 laying: str = "original"):
        self.config = config
        self.rule_set = config.rule_set
        self.dialect = check_dialect(config, dialect, laying)
        self.laying = laying
        self.root = as_seed_sequence(seed)
        stream = roulette if roulette is not None else streams_array(
            [stream_from_seedseq(child(self.root, 0))])
        self.store = PheromoneStore(config, stream, parameters)
        self.parameters_line = self._parameters_line()
        self.waypoint_weight = float(config["drone.waypoint_weight"])
        self.names = dict(names or {})
        self.known_only = bool(known_only)
        self.robots: dict[str, Robot] = {}
        self.found: set[int] = set()
        self.drone: tuple[float, float] | None = None  # cm, from motion capture
        self.counts: Counter = Counter()
        self._lay_streams: dict[str, np.ndarray] = {}
        self._files: dict[str, str] = {}  # file -> MAC

    def _parameters_line(self) -> str | None:
        """What a registering robot is sent, in its own time base (None: nothing)."""
        d = self.dialect
        if not d.parameters:
            return None
        if d.robot_tick_s is None:  # robots on the world's clocks, as the model's
            return parameters_reply(self.rule_set, self.store.params)
        f = d.robot_tick_s / float(self.config.parameters_tick_s)
        return parameters_reply(self.rule_set, convert_vector(
            self.rule_set, self.config.parameters, {"tick": f, "check": f}))

    def _value(self, name: str) -> float:
        return float(self.store.params[self.rule_set.index(name)])

    def lays(self, mac: str, neighbours: int) -> bool:
        """The server's laying draw for a find of robot ``mac`` reporting
        ``neighbours`` (one uniform from that robot's stream)."""
        stream, d = self._lay_streams[mac], self.dialect
        if self.laying == "model" or d is HETEROSWARM:
            return self.store.lay_decision(stream, 0, d.model_neighbours(neighbours))
        u = float(uniform(stream, 0))
        if d is D2013:  # (float)arc4random()/INT_MAX <= n/t + c: a uniform on [0, 2)
            return 2.0 * u <= (neighbours / self._value("densityThreshold")
                               + self._value("densityConstant"))
        # U < PoissonCDF(n; lambda) on the iPod's count
        return u < float(poisson_cdf(neighbours, self._value("pheromoneLayingRate")))

    # ------------------------------------------------------------ robots --
    def _new_robot(self, mac: str) -> Robot:
        name = self.names.get(mac, mac)
        stem = file_stem(name)
        if self._files.get(stem + ".csv", mac) != mac:  # two names, one file: keep both apart
            stem = f"{stem}-{mac.replace(':', '')}"
        robot = Robot(mac=mac, name=name, file=stem + ".csv")
        self._files[robot.file] = mac
        self.robots[mac] = robot
        self._lay_streams[mac] = streams_array(
            [stream_from_seedseq(child(self.root, 1, int(mac.replace(":", ""), 16)))])
        return robot

    def robot_named(self, name: str) -> Robot | None:
        """The robot called ``name`` (or with that MAC), if it has registered."""
        for r in self.robots.values():
            if r.name == name or r.mac == name.upper():
                return r
        return None

    def _robot(self, mac: str, bound: str | None) -> Robot:
        if bound is not None and mac != bound:
            raise LineError(f"this connection is robot {bound}, not {mac}")
        robot = self.robots.get(mac)
        if robot is None:
            raise LineError(f"{mac} has not registered; send the MAC alone first")
        return robot

    # ------------------------------------------------------------- lines --
    def handle(self, line: str, bound: str | None, elapsed_s: float) -> Outcome:
        """Apply one line, received on a connection speaking for robot
        ``bound`` (None: not yet known), at ``elapsed_s`` seconds of the trial.

        A refused line changes nothing and is answered ``error,<reason>``.
        """
        tick = self.store.tick_of(elapsed_s)
        try:
            msg = parse(line, self.dialect)
            out = self._apply(msg, bound, tick, line)
        except LineError as exc:
            self.counts["errors"] += 1
            return Outcome("error", error_reply(str(exc)), {"note": str(exc), "tick": tick})
        out.record["tick"] = tick
        out.record["pheromones"] = len(self.store)
        self.counts[out.kind] += 1
        return out

    def _apply(self, msg, bound: str | None, tick: int, line: str) -> Outcome:
        if isinstance(msg, Register):
            if bound is not None and bound != msg.mac:
                raise LineError(f"this connection is robot {bound}, not {msg.mac}")
            robot = self.robots.get(msg.mac)
            if robot is None:
                if self.known_only and msg.mac not in self.names:
                    raise LineError(f"unknown robot {msg.mac} (the server takes known robots only)")
                robot = self._new_robot(msg.mac)
            robot.registrations += 1
            return Outcome("register", self.parameters_line, self._who(robot), bind=robot.mac)
        if isinstance(msg, TagQuery):
            robot = self._robot(msg.mac, bound)
            new = msg.tag not in self.found
            return Outcome("query", tag_reply(msg.tag, new, self.dialect),
                           {**self._who(robot), "tag": msg.tag}, bind=robot.mac)
        if isinstance(msg, Status):
            return self._status(msg, self._robot(msg.mac, bound), tick, line)
        if isinstance(msg, Roundel):
            if msg.x is None:
                if self.drone is None:
                    raise LineError("roundel: no drone position yet (send mocap,<id>,<x_mm>,<y_mm>)")
                x, y = (int(round(v)) for v in self.drone)
            else:
                x, y = msg.x, msg.y
            self.store.lay(x, y, tick, self.waypoint_weight, decays=False, source=SOURCE_DRONE)
            return Outcome("roundel", self._ack, {"x_cm": x, "y_cm": y})
        if isinstance(msg, Mocap):
            self.drone = (msg.x_cm, msg.y_cm)
            return Outcome("mocap", self._ack, {"x_cm": round(msg.x_cm), "y_cm": round(msg.y_cm),
                                                "note": msg.ident})
        if isinstance(msg, Relay):
            robot = self.robot_named(msg.name)
            if robot is None:
                raise LineError(f"mocap: no robot called {msg.name!r} has registered")
            return Outcome("relay", self._ack, {**self._who(robot)},
                           relay=(robot.mac, f"heading,{msg.heading}"))
        raise AssertionError(msg)  # pragma: no cover - parse returns only these

    @property
    def _ack(self) -> str | None:
        return OK if self.dialect.acks else None

    def _file_line(self, robot: Robot, line: str, kind: str) -> tuple[str, str] | None:
        """The line for the robot's CSV: 2013, every status line with the MAC
        replaced by the name (S13 ABSServerController.m:251, 367-377); else
        the tag events as received (S15 PheromoneController.m:95-98)."""
        if self.dialect.all_lines_to_file:
            return robot.file, line.replace(robot.mac + ",", robot.name + ",", 1)
        return (robot.file, line) if kind == "tag" else None

    def _status(self, msg: Status, robot: Robot, tick: int, line: str) -> Outcome:
        robot.t_us, robot.x, robot.y = msg.t_us, msg.x, msg.y
        robot.statuses += 1
        rec = {**self._who(robot), "t_us": msg.t_us, "x_cm": msg.x, "y_cm": msg.y}
        # the MAC as received may be lower case: the files take the canonical one
        line = msg.mac + line[len(msg.mac):]
        if msg.event is None:
            return Outcome("status", self._ack, rec, bind=robot.mac,
                           tag_line=self._file_line(robot, line, "status"))
        if msg.event == "tag":
            self.found.add(msg.tag)
            robot.finds += 1
            lay = msg.lay
            if lay is None:  # a robot that leaves the laying rule to the server
                lay = self.lays(robot.mac, msg.neighbours)
            if lay:
                robot.pending = (msg.x, msg.y, msg.tag)
            rec.update(tag=msg.tag, neighbours=msg.neighbours,
                       lay="" if msg.lay is None else int(msg.lay), laid=int(lay))
            return Outcome("tag", self._ack, rec, bind=robot.mac,
                           tag_line=self._file_line(robot, line, "tag"))
        robot.homes += 1
        laid = robot.pending is not None
        if laid:  # the find's pheromone is laid when its robot is home (facts 4)
            px, py, _ = robot.pending
            self.store.lay(px, py, tick, 1.0, decays=True, source=SOURCE_ROBOT)
            robot.pending = None
            robot.laid += 1
        xy = self.store.select(tick)
        rec["laid"] = int(laid)
        return Outcome("home", pheromone_reply(xy, self.dialect), rec, bind=robot.mac,
                       tag_line=self._file_line(robot, line, "home"))

    @staticmethod
    def _who(robot: Robot) -> dict:
        return {"mac": robot.mac, "robot": robot.name}

    # ----------------------------------------------------------- reading --
    def pheromones_at(self, elapsed_s: float) -> list:
        """The live waypoints (:class:`~heteroswarm.robots_firmware.server.pheromones.Waypoint`,
        positions in cm) with their weights decayed to ``elapsed_s`` seconds of
        the trial; waypoints that would fall below the removal threshold by then
        are left out. Nothing in the trial changes (no draw, no decay applied)."""
        return self.store.waypoints_at(self.store.tick_of(elapsed_s))

    # ---------------------------------------------------------- snapshot --
    def state(self) -> dict:
        """Everything the event log's replay would rebuild, as plain JSON types
        (a snapshot: see :mod:`~heteroswarm.robots_firmware.server.journal`)."""
        return {
            "robots": [dataclasses.asdict(r) for r in self.robots.values()],
            "found": sorted(self.found),
            "drone": None if self.drone is None else list(self.drone),
            "counts": dict(self.counts),
            "lay_streams": {m: [int(v) for v in st.ravel()] for m, st in self._lay_streams.items()},
            "store": self.store.state(),
        }

    def restore(self, state: dict) -> None:
        """Take the state :meth:`state` returned (on a trial built with the same
        config, seed, names and dialect)."""
        self.robots = {}
        self._files = {}
        for r in state["robots"]:
            robot = Robot(**{**r, "pending": None if r["pending"] is None else tuple(r["pending"])})
            self.robots[robot.mac] = robot
            self._files[robot.file] = robot.mac
        self.found = {int(t) for t in state["found"]}
        self.drone = None if state["drone"] is None else (float(state["drone"][0]),
                                                          float(state["drone"][1]))
        self.counts = Counter({k: int(v) for k, v in state["counts"].items()})
        self._lay_streams = {m: np.array(v, dtype=np.uint64).reshape(1, 2)
                             for m, v in state["lay_streams"].items()}
        self.store.restore(state["store"])

    # ----------------------------------------------------------- summary --
    def summary(self) -> dict:
        """Counts for the trial summary (plain types)."""
        return {
            "robots": len(self.robots),
            "tags_found": len(self.found),
            "tag_events": int(self.counts["tag"]),
            "homes": int(self.counts["home"]),
            "status_lines": int(self.counts["status"]),
            "tag_queries": int(self.counts["query"]),
            "pheromones_laid": sum(r.laid for r in self.robots.values()),
            "drone_waypoints": int(self.counts["roundel"]),
            "pheromones_alive": len(self.store),
            "errors": int(self.counts["errors"]),
        }
