"""Foraging-world configs: presets, `--set` overrides, parameter files, validation
and the config hash (the field machinery itself is in :mod:`abm.fields`).

A config is a TOML file (``data/<preset>.toml`` or any path) in SI units:
metres, seconds, radians. Every field is declared once in :data:`FIELDS`
with its type, default, allowed range, unit and meaning; the README's config
table is generated from it. Controller parameters live in the
``[parameters]`` table and are checked against :mod:`abm.foraging.params`.

Precedence, lowest first: field defaults, the TOML file, ``--params FILE``,
``--set key=value``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from abm.errors import ConfigError
from abm.fields import (
    Field,
    Schema,
    as_overrides,
    content_hash,
    dump_toml,
    find_config,
    nested,
    read_toml,
    world_of,
)
from abm.foraging.params import RULE_SETS, RuleSet, rule_set

WORLD = "foraging"

FIELDS: tuple[Field, ...] = (
    Field("world", "str", WORLD, "", "the world this config describes (not hashed)",
          choices=(WORLD,)),
    Field("name", "text", "custom", "", "label of the experiment (not hashed)"),
    Field("controller", "str", "iant13", "", "rule set of the ground robots",
          choices=tuple(RULE_SETS)),
    Field("duration_s", "float", 1800.0, "s", "length of one run", 0.0, 1e7, open_low=True),
    Field("tick_s", "float", 0.5, "s", "simulated time per tick", 0.0, 3600.0, open_low=True),
    Field("cell_m", "float", 0.08, "m", "grid cell size; robots move one cell per travel tick",
          0.0, 100.0, open_low=True),
    Field("arena.width_m", "float", 2.5, "m", "arena width (x)", 0.0, 1e5, open_low=True),
    Field("arena.height_m", "float", 2.5, "m", "arena height (y)", 0.0, 1e5, open_low=True),
    Field("robots.count", "int", 2, "robots", "number of ground robots", 1, 100000),
    Field("search.delay_ticks", "int", 4, "ticks",
          "iant13: ticks per search step (the original SEARCH_DELAY)", 1, 10000),
    Field("search.turn_every", "int", 3, "steps",
          "iant13: search steps per turn of the correlated random walk", 1, 10000),
    Field("robots.nest_time_s", "float", 0.0, "s",
          "pause at the nest after each trip (drop the tag, localise, talk to the server)",
          0.0, 3600.0),
    Field("search.neighbour_scan_s", "float", 0.0, "s",
          "pause after finding a tag, scanning for its neighbours", 0.0, 3600.0),
    Field("tags.layout", "str", "clusters", "",
          "power_law / clustered / random (iAnt-Sim pile rules) or clusters (explicit sizes)",
          choices=("power_law", "clustered", "random", "clusters")),
    Field("tags.count", "int", 32, "tags",
          "number of tags (power_law: a multiple of 64; clustered: of tags.piles; "
          "clusters: the sum of tags.clusters)", 1, 10**7),
    Field("tags.clusters", "intlist", [32], "tags",
          "size of each cluster (used by the clusters layout only)",
          1, 10**7),
    Field("tags.piles", "int", 4, "piles", "clustered layout: number of piles k", 1, 10**6),
    Field("tags.pile_radius_m", "float", 0.16, "m",
          "starting radius of a pile (grows by one cell per collision)", 0.0, 1e5),
    Field("tags.min_separation_m", "float", 0.16, "m", "minimum distance between pile centres",
          0.0, 1e5),
    Field("tags.nest_clearance_m", "float", 0.0, "m",
          "minimum distance of a pile centre from the nest", 0.0, 1e5),
    Field("error.model", "str", "none", "",
          "sensor error: none, or observed (localisation/travel error and detection "
          "probabilities measured on the iAnts)", choices=("none", "observed")),
    Field("pheromones.removal_threshold", "float", 0.001, "weight",
          "pheromones weaker than this are forgotten", 0.0, 1.0),
    Field("drone.enabled", "bool", False, "", "fly the aerial drone"),
    Field("drone.speed_m_s", "float", 0.3, "m/s", "drone ground speed along its lawnmower path",
          0.0, 1e4, open_low=True),
    Field("drone.altitude_m", "float", 1.5, "m", "hover altitude (recorded; sets no geometry)",
          0.0, 1e4, open_low=True),
    Field("drone.view_radius_m", "float", 0.5, "m", "Xi: radius of the camera disk on the ground",
          0.0, 1e5, open_low=True),
    Field("drone.phi_m", "float", 0.3, "m",
          "phi: SD of the Gaussian detection field exp(-r^2 / (2 phi^2))", 0.0, 1e5, open_low=True),
    Field("drone.lane_spacing_m", "float", 0.5, "m", "distance between lawnmower lanes",
          0.0, 1e5, open_low=True),
    Field("drone.position_error_m", "float", 0.05, "m",
          "SD per axis of the drone's reported position", 0.0, 1e5),
    Field("drone.waypoint_weight", "float", 1.0, "weight",
          "weight of a drone waypoint (never decays)", 0.0, 1e300, open_low=True),
    Field("drone.max_reports", "int", 1, "reports", "waypoints the drone lays per cluster at most",
          1, 10**6),
    Field("drone.min_cluster_size", "int", 2, "tags",
          "piles at least this big carry a roundel the drone can see", 1, 10**7),
)
SCHEMA = Schema(FIELDS, tables=("parameters",))
FIELD_BY_KEY: dict[str, Field] = SCHEMA.by_key


# ------------------------------------------------------------- the config --
@dataclass(frozen=True)
class Config:
    """A validated foraging-world config.

    ``values`` maps every field's dotted key to its value (``cfg["robots.count"]``
    reads one); ``parameters`` is the controller's parameter vector in schema
    order (``parameter_dict`` gives it by name); ``parameter_sources`` says
    where each parameter came from (``default``, a file, ``--set``), and is
    recorded in every output's provenance.
    """

    values: Mapping[str, Any]
    parameters: np.ndarray
    source: str = "<defaults>"
    parameter_sources: Mapping[str, str] = field(default_factory=dict, compare=False)
    #: The world this config belongs to (``abm.worlds``).
    world: ClassVar[str] = WORLD

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    @property
    def rule_set(self) -> RuleSet:
        return rule_set(self.values["controller"])

    @property
    def parameter_dict(self) -> dict[str, float]:
        return self.rule_set.as_dict(self.parameters)

    def to_dict(self) -> dict[str, Any]:
        """Nested dict (TOML layout) of the resolved config."""
        out = nested(self.values)
        out["parameters"] = self.parameter_dict
        return out

    def to_toml(self) -> str:
        """The resolved config as TOML text (round-trips through :func:`load_config`)."""
        return dump_toml(self.to_dict())

    def config_hash(self) -> str:
        """12 hex digits of SHA-256 over everything that changes results (not
        ``name`` or ``world``)."""
        d = self.to_dict()
        d.pop("name", None)
        d.pop("world", None)
        return content_hash(d)

    def with_overrides(self, overrides: Mapping[str, Any] | Iterable[str]) -> "Config":
        """A new validated config with dotted-key overrides applied (a mapping, or
        ``"key=value"`` strings as ``--set`` takes them)."""
        overrides = as_overrides(overrides)
        raw = self.to_dict()
        sources = dict(self.parameter_sources)
        if overrides.get("controller", self.values["controller"]) != self.values["controller"]:
            del raw["parameters"]  # the old rule set's values mean nothing to the new one
            sources = {}
        if self.values["tags.layout"] == "clusters":
            del raw["tags"]["count"]  # derived from tags.clusters, not given
        for key, val in overrides.items():
            SCHEMA.apply_override(raw, key, val)
            if key.startswith("parameters."):
                sources[key.split(".", 1)[1]] = "override"
        return resolve(raw, source=self.source, parameter_sources=sources)

    def with_parameters(self, parameters) -> "Config":
        """The same world with other controller parameters: a full vector in schema
        order, or a mapping of some names to values (the rest are kept). Validated."""
        rs = self.rule_set
        if isinstance(parameters, Mapping):
            arr = rs.vector({**self.parameter_dict, **parameters}, "parameters.")
            changed = set(parameters)
        elif isinstance(parameters, (str, bytes)) or not hasattr(parameters, "__len__"):
            raise ConfigError(f"parameters must be {rs.size} numbers in schema order "
                              f"({', '.join(rs.names)}) or a mapping of names to values; "
                              f"got {type(parameters).__name__}")
        else:
            arr = rs.validate_vector(parameters, "parameters.").copy()
            changed = set(rs.names)
        sources = {**self.parameter_sources, **{n: "with_parameters" for n in changed}}
        return Config(values=self.values, parameters=arr, source=self.source,
                      parameter_sources=sources)


# ---------------------------------------------------------------- loading --
def load_config(
    preset_or_path: str | Path | None = "testbed",
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    params_file: str | Path | None = None,
) -> Config:
    """Load a preset, TOML file or GA run directory; apply a parameter file and
    overrides; validate.

    A run directory (``config.toml`` and ``best.json`` from ``heteroswarm
    evolve``) stands for its world with its best parameters. ``overrides`` is
    a mapping of dotted keys to values, or an iterable of ``"key=value"``
    strings as given to ``--set`` (values parsed as TOML). ``params_file``
    may hold all or some parameters (:func:`read_parameter_file`); the others
    keep the config's values. Each parameter's origin is recorded in
    :attr:`Config.parameter_sources`.
    """
    if preset_or_path is not None and _is_run_directory(preset_or_path):
        run = Path(preset_or_path)
        if params_file is None:
            if not (run / "best.json").is_file():
                raise ConfigError(f"{run} is a GA run that has not finished (no best.json "
                                  "yet); finish it with heteroswarm evolve --resume, or give "
                                  "its config.toml to use the starting parameters")
            params_file = run
        preset_or_path = run / "config.toml"
    if preset_or_path is None:
        raw: dict[str, Any] = {}
        source = "<defaults>"
    else:
        path = find_config(preset_or_path)
        raw = read_toml(path)
        source = str(path)
        if world_of(raw) != WORLD:
            raise ConfigError(f"{path} describes the {world_of(raw)!r} world, not a "
                              f"{WORLD} world")
    overrides = as_overrides(overrides)
    table = raw.get("parameters", {})
    sources = {name: source for name in (table if isinstance(table, Mapping) else ())}
    if params_file is not None:
        rs, values = read_parameter_file(params_file)
        if "controller" in overrides and overrides["controller"] != rs.name:
            raise ConfigError(
                f"controller = {overrides['controller']!r} but {params_file} holds "
                f"{rs.name} parameters"
            )
        if raw.get("controller", FIELD_BY_KEY["controller"].default) != rs.name:
            table, sources = {}, {}  # the config's values belong to another rule set
        raw["controller"] = rs.name
        raw["parameters"] = {**table, **values}
        sources.update({name: str(params_file) for name in values})
    for key, val in overrides.items():
        SCHEMA.apply_override(raw, key, val)
        if key.startswith("parameters."):
            sources[key.split(".", 1)[1]] = "--set"
    return resolve(raw, source=source, parameter_sources=sources)


def _is_run_directory(p) -> bool:
    p = Path(p)
    return p.is_dir() and (p / "config.toml").is_file() and (p / "ga.toml").is_file()


def resolve(raw: Mapping[str, Any], source: str = "<dict>",
            parameter_sources: Mapping[str, str] | None = None) -> Config:
    """Validate a nested dict (TOML layout) into a Config."""
    values, given = SCHEMA.check(raw)
    _check_consistency(values, given)
    rs = rule_set(values["controller"])
    vec = rs.vector(SCHEMA.table(raw, "parameters"), "parameters.")
    known = dict(parameter_sources or {})
    sources = {n: known.get(n, "default") for n in rs.names}
    return Config(values=values, parameters=vec, source=source, parameter_sources=sources)


def _check_consistency(v: dict[str, Any], given: set[str]) -> None:
    """Cross-field rules that a single field's range cannot express."""
    layout = v["tags.layout"]
    if layout == "clusters":
        total = sum(v["tags.clusters"])
        if "tags.count" in given and v["tags.count"] != total:
            raise ConfigError(
                f"tags.count = {v['tags.count']} but tags.clusters sums to {total}; "
                "drop tags.count or make them agree"
            )
        v["tags.count"] = total
    else:
        n = v["tags.count"]
        if layout == "power_law" and n % 64:
            raise ConfigError(f"tags.count = {n}: the power_law layout needs a multiple of 64")
        if layout == "clustered" and n % v["tags.piles"]:
            raise ConfigError(
                f"tags.count = {n}: the clustered layout needs a multiple of tags.piles = "
                f"{v['tags.piles']}"
            )
    for axis in ("width", "height"):
        cells = round(v[f"arena.{axis}_m"] / v["cell_m"])
        if cells < 3:
            raise ConfigError(
                f"arena.{axis}_m = {v[f'arena.{axis}_m']} is {cells} cells of cell_m = "
                f"{v['cell_m']}; allowed: at least 3 cells"
            )
    cells = round(v["arena.width_m"] / v["cell_m"]) * round(v["arena.height_m"] / v["cell_m"])
    if v["tags.count"] > cells - 1:
        raise ConfigError(
            f"tags.count = {v['tags.count']} does not fit: the arena has {cells - 1} free cells"
        )
    ticks = round(v["duration_s"] / v["tick_s"])
    if ticks < 1:
        raise ConfigError(
            f"duration_s = {v['duration_s']} is shorter than one tick (tick_s = {v['tick_s']})"
        )


# -------------------------------------------------------- parameter files --
def read_parameter_file(path: str | Path) -> tuple[RuleSet, dict[str, float]]:
    """Read controller parameters from a file; return (rule set, {name: value}).

    The file may hold all of a rule set's parameters or only some. Accepted:
    ``.json`` (a flat {name: value} object, optionally with a ``controller``
    key naming its rule set, or one with ``controller`` and ``parameters``
    keys such as a run's ``best.json``), a run directory (its ``best.json``),
    ``.csv`` (iAnt-Sim's bestParameters.csv layout: a header of parameter
    names, extra columns such as ``tagsCollected`` or ``fitness`` ignored;
    the last row is used) and ``.toml`` (a ``[parameters]`` table and an
    optional ``controller``). The rule set is taken from ``controller`` or
    recognised from the names; every value is checked against its bounds.
    Raises ConfigError for anything malformed or unknown.
    """
    path = Path(path)
    if path.is_dir():
        if (path / "best.json").is_file():
            path = path / "best.json"
        else:
            raise ConfigError(f"{path} is a directory without best.json (not a finished run "
                              "directory)")
    if not path.is_file():
        raise ConfigError(f"parameter file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    controller = None
    if suffix == ".json":
        try:
            data = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot parse {path}: {exc}") from None
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: expected a JSON object of parameter names to values")
        controller = data.get("controller")
        if "parameters" in data:
            data = data["parameters"]
            if not isinstance(data, dict):
                raise ConfigError(f"{path}: 'parameters' must be an object of name: value")
        values = {k: v for k, v in data.items() if k != "controller"}
    elif suffix == ".toml":
        data = read_toml(path)
        controller = data.get("controller")
        values = data.get("parameters", {k: v for k, v in data.items() if k != "controller"})
        if not isinstance(values, dict):
            raise ConfigError(f"{path}: [parameters] must be a table of name = value")
    elif suffix == ".csv":
        values = _read_parameter_csv(path)
    else:
        raise ConfigError(f"{path}: unknown parameter file type {suffix!r}; use .json, .csv or .toml")
    rs = _rule_set_for(values, controller, path)
    extra = [k for k in values if k not in rs.names]
    if extra:
        raise ConfigError(f"{path}: unknown {rs.name} parameters: {', '.join(extra)}; known: "
                          + ", ".join(rs.names))
    if not values:
        raise ConfigError(f"{path}: holds no parameters")
    vec = rs.vector(values, "")
    return rs, {n: float(vec[rs.index(n)]) for n in values}


def load_parameter_file(path: str | Path) -> tuple[RuleSet, np.ndarray]:
    """A complete parameter set from a file (what a robot or an exporter needs):
    (rule set, vector in schema order). As :func:`read_parameter_file`, but
    every parameter of the rule set must be given."""
    rs, values = read_parameter_file(path)
    missing = [n for n in rs.names if n not in values]
    if missing:
        raise ConfigError(f"{path}: missing {rs.name} parameters: {', '.join(missing)}")
    return rs, rs.vector(values, "")


_CSV_IGNORED = {"tagsCollected", "fitness", "generation"}


def _read_parameter_csv(path: Path) -> dict[str, float]:
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if len(rows) < 2:
        raise ConfigError(f"{path}: expected a header of parameter names and at least one row")
    header = [h.strip() for h in rows[0]]
    last = rows[-1]
    if len(last) != len(header):
        raise ConfigError(f"{path}: last row has {len(last)} fields, header has {len(header)}")
    out: dict[str, float] = {}
    for name, text in zip(header, last):
        if name in _CSV_IGNORED:
            continue
        try:
            out[name] = float(text)
        except ValueError:
            raise ConfigError(f"{path}: {name} = {text!r} is not a number") from None
    return out


def _rule_set_for(values: Mapping[str, Any], controller: Any, path: Path) -> RuleSet:
    if controller is not None:
        return rule_set(controller)
    names = set(values)
    for rs in RULE_SETS.values():
        if names and names <= set(rs.names):
            return rs
    best = max(RULE_SETS.values(), key=lambda rs: len(names & set(rs.names)))
    extra = sorted(names - set(best.names))
    raise ConfigError(
        f"{path}: not a parameter set of any rule set; closest is {best.name}, unknown "
        f"{', '.join(extra)} (its parameters: {', '.join(best.names)})"
    )
