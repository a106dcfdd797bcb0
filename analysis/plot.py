"""Plots of one's own runs: the right figure for what a path is (``heteroswarm plot``).

* a GA run directory (``ga.toml`` and ``generations.parquet``): its fitness curves;
* a ``simulate`` runs table (``.parquet`` or ``.csv``): tags per hour by treatment;
* a foraging trace (``simulate --trace``): the robots' paths by state, the
  drone's path; a coverage trace (``coverage --trace``): every body's path by
  kind; :func:`animate` turns either into a GIF (Pillow) or MP4 (ffmpeg).

Anything else is a one-line :class:`~heteroswarm.abm.errors.ConfigError` saying what was
expected.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from heteroswarm.abm.errors import ConfigError

__all__ = ["KINDS", "animate", "figure_for", "kind_of", "read_table"]

#: What :func:`kind_of` recognises, and by which columns (for tables).
KINDS = {
    "ga_run": "a GA run directory (ga.toml, generations.parquet)",
    "foraging_runs": "a simulate runs table (tags_per_hour, drone, config_hash, ...)",
    "foraging_trace": "a foraging trace (tick, agent, agent_id, x_m, y_m, state)",
    "coverage_trace": "a coverage trace (step, kind, agent_id, x_m, y_m, mode)",
}
_COLUMNS = {
    "foraging_runs": {"tags_per_hour", "drone", "config_hash", "name", "layout"},
    "foraging_trace": {"replicate", "tick", "agent", "agent_id", "x_m", "y_m", "state"},
    "coverage_trace": {"replicate", "step", "kind", "agent_id", "x_m", "y_m", "mode"},
}


def read_table(path: str | Path) -> pd.DataFrame:
    """A Parquet or CSV table (CSV as written by :func:`heteroswarm.abm.io.write_table`), or ConfigError."""
    p = Path(path)
    try:
        if p.suffix.lower() == ".parquet":
            return pd.read_parquet(p)
        if p.suffix.lower() == ".csv":
            return pd.read_csv(p)
    except Exception as exc:  # noqa: BLE001 - any reader failure: a malformed file
        raise ConfigError(f"cannot read {p}: {type(exc).__name__}: "
                          f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
    raise ConfigError(f"{p}: unknown file type {p.suffix or '(none)'!r}; expected a run "
                      "directory, .parquet or .csv")


def kind_of(path: str | Path) -> str:
    """Which of :data:`KINDS` ``path`` is (ConfigError if none)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{p}: no such file or directory")
    if p.is_dir():
        if (p / "ga.toml").is_file():  # generations.parquet comes with the first generation
            return "ga_run"
        raise ConfigError(f"{p} is a directory but not a GA run directory (expected ga.toml "
                          "and generations.parquet)")
    cols = set(read_table(p).columns)
    for kind, need in _COLUMNS.items():
        if need <= cols:
            return kind
    raise ConfigError(f"{p}: not a table plot knows; expected "
                      + "; or ".join(KINDS[k] for k in _COLUMNS))


def figure_for(path: str | Path):
    """The figure for ``path`` (see the module docstring)."""
    from heteroswarm.analysis import figures

    kind = kind_of(path)
    p = Path(path)
    if kind == "ga_run":
        from heteroswarm.evolve.rundir import load_run

        if not (p / "generations.parquet").is_file():
            raise ConfigError(f"{p}: the run has no generation yet (it stopped before the first "
                              f"one finished); continue it with heteroswarm evolve --resume {p}")
        run = load_run(p)
        unit = (run.best or {}).get("fitness", {}).get("unit", "fitness")
        if len(run.generations) == 0:
            raise ConfigError(f"{p}: the run has no generation yet")
        return figures.ga_curves({p.name: run.generations}, {p.name: unit})
    table = read_table(p)
    if kind == "foraging_runs":
        if len(table) == 0:
            raise ConfigError(f"{p}: the table has no rows")
        return figures.treatment_bars(table)
    if kind == "coverage_trace":
        return figures.coverage_paths(table, _arena_of(p, "workspace"))
    from heteroswarm.abm.foraging.simulate import trace_paths

    siblings = {name: read_table(q) if q.is_file() else None
                for name, q in trace_paths(p).items() if name != "agents"}
    return figures.foraging_paths(table, _arena_of(p), tags=siblings.get("tags"),
                                  waypoints=siblings.get("waypoints"),
                                  fence=_shape_of(p) == "circle")


def _arena_of(path: Path, table: str = "arena") -> tuple[float, float] | None:
    """The arena (or workspace) size (m) from a file's provenance, if it records the config."""
    import tomllib

    from heteroswarm.abm.io import read_metadata

    try:
        toml = read_metadata(path).get("config_toml")
        arena = tomllib.loads(toml)[table] if toml else None
        return (float(arena["width_m"]), float(arena["height_m"])) if arena else None
    except (KeyError, ValueError, tomllib.TOMLDecodeError):
        return None


def _shape_of(path: Path) -> str | None:
    """The foraging arena's shape from a file's provenance, if it records the config."""
    import tomllib

    from heteroswarm.abm.io import read_metadata

    try:
        toml = read_metadata(path).get("config_toml")
        return tomllib.loads(toml)["arena"].get("shape") if toml else None
    except (KeyError, ValueError, tomllib.TOMLDecodeError):
        return None


def animate(path: str | Path, out: str | Path, max_frames: int = 300, fps: int = 20,
            dpi: int = 100) -> Path:
    """A trace as an animation: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg, where installed).

    At most ``max_frames`` frames (ticks are subsampled evenly), ``fps`` frames per
    second, ``dpi`` pixels per inch of the one-column figure (100: 350 px square;
    the figures' 200 dpi would make each frame four times dearer to encode); robots
    are dots in their state's colour, the drone a cross; the first replicate.
    """
    import matplotlib.pyplot as plt
    from matplotlib import animation

    from heteroswarm.abm.io import atomic_path
    from heteroswarm.analysis.figures import COLUMN_IN, STATE_COLOURS, paper_style

    colours = STATE_COLOURS
    out = Path(out)
    ext = out.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise ConfigError(f"--animate {out}: unknown file type {ext or '(none)'!r}; expected "
                          ".gif or .mp4")
    if ext == ".mp4" and shutil.which("ffmpeg") is None:
        raise ConfigError(f"--animate {out}: .mp4 needs ffmpeg, which is not installed; "
                          "write a .gif instead")
    if not out.parent.is_dir():
        raise ConfigError(f"--animate {out}: directory {str(out.parent)!r} does not exist")
    kind = kind_of(path)
    if kind not in ("foraging_trace", "coverage_trace"):
        raise ConfigError(f"--animate needs a trace; {path} is not one")
    trace = read_table(path)
    tr = trace[trace["replicate"] == trace["replicate"].min()]
    if kind == "coverage_trace":  # one frame per step, bodies coloured by kind
        from heteroswarm.analysis.figures import KIND_STYLE

        tr = tr.rename(columns={"step": "tick"}).assign(
            agent=np.where(tr["kind"] == "base", "drone", "robot"), state=tr["kind"])
        colours = {k: c for k, (_, c) in KIND_STYLE.items()}
    ticks = np.unique(tr["tick"].to_numpy())
    frames = ticks[np.linspace(0, len(ticks) - 1, min(max_frames, len(ticks))).round().astype(int)]
    by_tick = {t: g for t, g in tr[tr["tick"].isin(frames)].groupby("tick")}
    arena = _arena_of(Path(path), "workspace" if kind == "coverage_trace" else "arena")
    with paper_style():
        fig, ax = plt.subplots(figsize=(COLUMN_IN, COLUMN_IN))
        if arena is None:
            ax.set_xlim(tr["x_m"].min(), tr["x_m"].max())
            ax.set_ylim(tr["y_m"].min(), tr["y_m"].max())
        else:
            ax.set_xlim(0, arena[0])
            ax.set_ylim(0, arena[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        robots = ax.scatter([], [], s=12)
        drone = ax.scatter([], [], marker="x", s=25, color="0.3")
        label = ax.set_title("")

        def draw(t):
            g = by_tick[t]
            r = g[g["agent"] == "robot"]
            robots.set_offsets(r[["x_m", "y_m"]].to_numpy())
            robots.set_color([colours.get(s, "k") for s in r["state"].astype(str)])
            d = g[g["agent"] == "drone"]
            drone.set_offsets(d[["x_m", "y_m"]].to_numpy().reshape(-1, 2))
            label.set_text(f"tick {t}")
            return robots, drone, label

        writer = animation.PillowWriter(fps=fps) if ext == ".gif" else animation.FFMpegWriter(fps=fps)
        with atomic_path(out) as tmp:
            # the writer's own loop draws each frame once (Animation.save draws it twice)
            with writer.saving(fig, tmp.with_suffix(ext), dpi):
                for t in frames:
                    draw(t)
                    writer.grab_frame()
            tmp.with_suffix(ext).replace(tmp)
        plt.close(fig)
    return out
