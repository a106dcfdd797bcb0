"""World configs: TOML presets, dotted ``--set`` overrides, parameter files,
validation and the config hash.

A config is a TOML file (``data/<preset>.toml`` or any path) in SI units:
metres, seconds, radians. Every field is declared once in :data:`FIELDS`
with its type, default, allowed range, unit and meaning; the README's config
table is generated from it. Controller parameters live in the
``[parameters]`` table and are checked against :mod:`abm.params`.

Precedence, lowest first: field defaults, the TOML file, ``--params FILE``,
``--set key=value``.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import json
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from abm.errors import ConfigError
from abm.params import RULE_SETS, RuleSet, rule_set

DATA_DIR = Path(__file__).resolve().parent.parent / "data"


@dataclass(frozen=True)
class Field:
    """One config field: dotted key, kind, default, allowed range, unit, meaning.

    kind: "float", "int", "bool", "text" (any string), "str" (one of
    ``choices``) or "intlist".
    ``low``/``high`` bound numbers (and list items); ``open_low`` makes the
    lower bound exclusive.
    """

    key: str
    kind: str
    default: Any
    unit: str
    meaning: str
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    choices: tuple[str, ...] = ()

    def allowed(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "text":
            return "a string"
        if self.kind == "str":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = "(" if self.open_low else "["
        rng = f"{lo}{_fmt(self.low)}, {_fmt(self.high)}]"
        if self.kind == "intlist":
            return f"a list of integers in {rng}"
        return f"{'an integer' if self.kind == 'int' else 'a number'} in {rng}"

    def check(self, value: Any) -> Any:
        """Return the value coerced to the field's type, or raise ConfigError."""
        bad = ConfigError(f"{self.key} = {value!r} is not allowed; expected {self.allowed()}"
                          + (f" ({self.unit})" if self.unit not in ("", "1") else ""))
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise bad
            return value
        if self.kind == "text":
            if not isinstance(value, str):
                raise bad
            return value
        if self.kind == "str":
            if not isinstance(value, str) or value not in self.choices:
                raise bad
            return value
        if self.kind == "intlist":
            if not isinstance(value, list) or not value:
                raise bad
            return [self._number(v, bad, integer=True) for v in value]
        return self._number(value, bad, integer=self.kind == "int")

    def _number(self, value, bad, integer):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        if integer:
            if isinstance(value, float):
                if not value.is_integer():
                    raise bad
                value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise bad
        if self.low is not None and (value < self.low or (self.open_low and value == self.low)):
            raise bad
        if self.high is not None and value > self.high:
            raise bad
        return value


def _fmt(x) -> str:
    return "inf" if x is None else f"{x:g}"


FIELDS: tuple[Field, ...] = (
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
FIELD_BY_KEY: dict[str, Field] = {f.key: f for f in FIELDS}
SECTIONS = sorted({f.key.split(".")[0] for f in FIELDS if "." in f.key} | {"parameters"})


# ------------------------------------------------------------- the config --
@dataclass(frozen=True)
class Config:
    """A validated world config: field values plus the controller's parameters."""

    values: Mapping[str, Any]
    parameters: np.ndarray
    source: str = "<defaults>"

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
        out: dict[str, Any] = {}
        for key, val in self.values.items():
            _set_nested(out, key, copy.deepcopy(val))
        out["parameters"] = self.parameter_dict
        return out

    def to_toml(self) -> str:
        """The resolved config as TOML text (round-trips through :func:`load_config`)."""
        return dump_toml(self.to_dict())

    def config_hash(self) -> str:
        """12 hex digits of SHA-256 over everything that changes results (not ``name``)."""
        d = self.to_dict()
        d.pop("name", None)
        blob = json.dumps(d, sort_keys=True, separators=(",", ":"), default=float)
        return hashlib.sha256(blob.encode()).hexdigest()[:12]

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Config":
        """A new validated config with dotted-key overrides applied."""
        raw = self.to_dict()
        if overrides.get("controller", self.values["controller"]) != self.values["controller"]:
            del raw["parameters"]  # the old rule set's values mean nothing to the new one
        if self.values["tags.layout"] == "clusters":
            del raw["tags"]["count"]  # derived from tags.clusters, not given
        for key, val in overrides.items():
            _apply_override(raw, key, val)
        return resolve(raw, source=self.source)

    def with_parameters(self, vec) -> "Config":
        """The same world with another parameter vector (validated)."""
        arr = self.rule_set.validate_vector(vec, "parameters.")
        return Config(values=self.values, parameters=arr.copy(), source=self.source)


# ---------------------------------------------------------------- loading --
def preset_names() -> list[str]:
    """Names of the presets in ``data/``."""
    return sorted(p.stem for p in DATA_DIR.glob("*.toml"))


def find_config(preset_or_path: str | Path) -> Path:
    """Resolve a preset name or a TOML path to a file, or raise ConfigError."""
    p = Path(preset_or_path)
    if p.is_file():
        return p
    cand = DATA_DIR / f"{preset_or_path}.toml"
    if cand.is_file():
        return cand
    raise ConfigError(
        f"no preset or file {str(preset_or_path)!r}; presets: {', '.join(preset_names())}"
    )


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file, turning syntax errors into one-line ConfigErrors."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"cannot parse {path}: {exc}") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {path}: {exc.strerror}") from None


def load_config(
    preset_or_path: str | Path | None = "testbed",
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    params_file: str | Path | None = None,
) -> Config:
    """Load a preset or TOML file, apply a parameter file and overrides, validate.

    ``overrides`` is a mapping of dotted keys to values, or an iterable of
    ``"key=value"`` strings as given to ``--set`` (values parsed as TOML).
    """
    if preset_or_path is None:
        raw: dict[str, Any] = {}
        source = "<defaults>"
    else:
        path = find_config(preset_or_path)
        raw = read_toml(path)
        source = str(path)
    if not isinstance(overrides, Mapping):
        overrides = parse_overrides(overrides or ())
    if params_file is not None:
        rs, vec = load_parameter_file(params_file)
        if "controller" in overrides and overrides["controller"] != rs.name:
            raise ConfigError(
                f"controller = {overrides['controller']!r} but {params_file} holds "
                f"{rs.name} parameters"
            )
        raw["controller"] = rs.name
        raw["parameters"] = rs.as_dict(vec)
    for key, val in overrides.items():
        _apply_override(raw, key, val)
    return resolve(raw, source=source)


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["robots.count=6", "drone.enabled=false"]`` -> {key: value}.

    Values are parsed as TOML (numbers, booleans, lists, quoted strings); a
    bare word that is not valid TOML is taken as a string.
    """
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected key=value, e.g. robots.count=6")
        key, text = item.split("=", 1)
        key = key.strip()
        text = text.strip()
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out[key] = value
    return out


def _set_nested(d: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    for p in parts[:-1]:
        d = d.setdefault(p, {})
    d[parts[-1]] = value


def _apply_override(raw: dict, key: str, value: Any) -> None:
    if key.startswith("parameters."):
        raw.setdefault("parameters", {})
        if not isinstance(raw["parameters"], dict):
            raise ConfigError("[parameters] must be a table of name = value")
        raw["parameters"][key.split(".", 1)[1]] = value
        return
    if key not in FIELD_BY_KEY:
        raise ConfigError(_unknown_key_message(key))
    _set_nested(raw, key, value)


def _unknown_key_message(key: str) -> str:
    section = key.rpartition(".")[0]  # "" for a top-level key
    known = [f.key for f in FIELDS if f.key.rpartition(".")[0] == section]
    if not known:
        known = [f.key for f in FIELDS]
    return f"unknown config key {key!r}; known keys: {', '.join(known)}"


def _flatten(raw: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in raw.items():
        key = f"{prefix}{k}"
        if key == "parameters":
            continue
        if isinstance(v, dict):
            if key not in SECTIONS:
                raise ConfigError(_unknown_key_message(key))
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def resolve(raw: Mapping[str, Any], source: str = "<dict>") -> Config:
    """Validate a nested dict (TOML layout) into a Config."""
    flat = _flatten(raw)
    values: dict[str, Any] = {}
    for key, val in flat.items():
        if key not in FIELD_BY_KEY:
            raise ConfigError(_unknown_key_message(key))
        f = FIELD_BY_KEY[key]
        values[key] = f.check(val)
    for f in FIELDS:
        values.setdefault(f.key, copy.deepcopy(f.default))
    _check_consistency(values, set(flat))
    rs = rule_set(values["controller"])
    params = raw.get("parameters", {})
    if not isinstance(params, Mapping):
        raise ConfigError("[parameters] must be a table of name = value")
    vec = rs.vector(params, "parameters.")
    ordered = {f.key: values[f.key] for f in FIELDS}
    return Config(values=ordered, parameters=vec, source=source)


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
def load_parameter_file(path: str | Path) -> tuple[RuleSet, np.ndarray]:
    """Read controller parameters from a file; return (rule set, vector).

    Accepted: ``.json`` (a flat {name: value} object, or one with
    ``controller`` and ``parameters`` keys such as a run's ``best.json``),
    ``.csv`` (iAnt-Sim's bestParameters.csv layout: a header of parameter
    names, extra columns such as ``tagsCollected`` or ``fitness`` ignored;
    the last row is used) and ``.toml`` (a ``[parameters]`` table and an
    optional ``controller``). The rule set is taken from ``controller`` or
    recognised from the names. Raises ConfigError for anything malformed.
    """
    path = Path(path)
    if path.is_dir():
        if (path / "best.json").is_file():
            path = path / "best.json"
        else:
            raise ConfigError(f"{path} is a directory without best.json (not a run directory)")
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
        if "parameters" in data:
            controller = data.get("controller")
            data = data["parameters"]
            if not isinstance(data, dict):
                raise ConfigError(f"{path}: 'parameters' must be an object of name: value")
        values = data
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
    missing = [n for n in rs.names if n not in values]
    if missing:
        raise ConfigError(f"{path}: missing {rs.name} parameters: {', '.join(missing)}")
    extra = [k for k in values if k not in rs.names]
    if extra:
        raise ConfigError(f"{path}: unknown {rs.name} parameters: {', '.join(extra)}")
    vec = rs.vector(values, "")
    return rs, vec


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
        if names == set(rs.names):
            return rs
    best = max(RULE_SETS.values(), key=lambda rs: len(names & set(rs.names)))
    missing = [n for n in best.names if n not in names]
    extra = sorted(names - set(best.names))
    raise ConfigError(
        f"{path}: not a parameter set of any rule set; closest is {best.name}"
        + (f", missing {', '.join(missing)}" if missing else "")
        + (f", unknown {', '.join(extra)}" if extra else "")
    )


# ------------------------------------------------------------ TOML output --
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dump_toml(d: Mapping[str, Any]) -> str:
    """Write a two-level dict (scalars, then tables of scalars) as TOML."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, Mapping)]
    for k, v in d.items():
        if isinstance(v, Mapping):
            lines.append("")
            lines.append(f"[{k}]")
            lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"
