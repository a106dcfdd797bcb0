"""Figures are checked through their matplotlib objects (not pixels): bars, whiskers,
lines and artists against the tables they are drawn from."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection
from matplotlib.container import BarContainer

from analysis.figures import collection_bars, coverage_curves, ga_curves, save_figure, sinr_series, snapshots


def test_collection_bars_heights_are_the_means_and_whiskers_the_standard_errors():
    table = pd.DataFrame({"treatment": ["1 x 32", "4 x 8"], "off_mean": [20.0, 31.5],
                          "off_se": [1.5, 2.0], "on_mean": [44.0, 70.25],
                          "on_se": [3.0, 0.5]})
    fig = collection_bars(table)
    ax = fig.axes[0]
    bars = [c for c in ax.containers if isinstance(c, BarContainer)]
    assert [b.get_label() for b in bars] == ["drone off", "drone on"]
    for b, col in zip(bars, ("off", "on")):
        assert [r.get_height() for r in b.patches] == table[f"{col}_mean"].tolist()
        segments = b.errorbar.lines[2][0].get_segments()
        half = [(s[1, 1] - s[0, 1]) / 2 for s in segments]
        centre = [(s[1, 1] + s[0, 1]) / 2 for s in segments]
        assert half == pytest.approx(table[f"{col}_se"].tolist())
        assert centre == pytest.approx(table[f"{col}_mean"].tolist())
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1 x 32", "4 x 8"]


def test_ga_curves_draw_best_and_mean_with_a_band_of_one_sd():
    gens = pd.DataFrame({"generation": [0, 1, 2], "fitness_max": [5.0, 7.0, 9.0],
                         "fitness_avg": [2.0, 4.0, 6.0], "fitness_std": [1.0, 0.5, 0.25]})
    fig = ga_curves({"run A": gens, "run B": gens.assign(fitness_max=[1.0, 2.0, 3.0])},
                    {"run A": "tags"})
    assert len(fig.axes) == 2
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert lines["best"].get_ydata().tolist() == [5.0, 7.0, 9.0]
    assert lines["mean"].get_ydata().tolist() == [2.0, 4.0, 6.0]
    band = ax.collections[0].get_paths()[0].vertices
    assert band[:, 1].min() == pytest.approx(1.0) and band[:, 1].max() == pytest.approx(6.25)
    assert ax.get_ylabel() == "tags" and fig.axes[1].get_ylabel() == "fitness"
    assert fig.axes[1].get_lines()[1].get_ydata().tolist() == [1.0, 2.0, 3.0]


def test_save_figure_writes_png_and_pdf(tmp_path):
    table = pd.DataFrame({"treatment": ["a"], "off_mean": [1.0], "off_se": [0.1],
                          "on_mean": [2.0], "on_se": [0.2]})
    paths = save_figure(collection_bars(table), tmp_path / "f")
    assert [p.name for p in paths] == ["f.png", "f.pdf"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths[1].read_bytes()[:5] == b"%PDF-"
    assert not list(tmp_path.glob(".*tmp"))
    assert np.all([p.stat().st_size > 1000 for p in paths])


def test_sinr_panels_draw_each_receiver_and_the_threshold_at_t():
    t = np.arange(5) * 0.1
    series = pd.concat([pd.DataFrame({"power_control": pc, "agent_id": a, "kind": k,
                                      "time_s": t, "sinr_db": v + t})
                        for pc in (True, False)
                        for a, k, v in ((6, "sensor", 10.0), (7, "sensor", 3.0),
                                        (12, "manipulator", -4.0))], ignore_index=True)
    series.loc[3, "sinr_db"] = np.nan  # not that relay's receiver then
    fig = sinr_series(series, 6.0)
    assert [ax.get_title() for ax in fig.axes] == ["with power control", "without power control"]
    for ax in fig.axes:
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        assert set(lines) == {"sensor 6", "sensor 7", "manipulator 12", "T = 6 dB"}
        assert list(lines["T = 6 dB"].get_ydata()) == [6.0, 6.0]
        assert lines["manipulator 12"].get_ydata() == pytest.approx(-4.0 + t)
    assert np.isnan(fig.axes[0].get_lines()[0].get_ydata()[3])


def test_coverage_curves_band_is_one_standard_error_and_the_paper_is_marked():
    curves = pd.DataFrame({"team": ["heterogeneous"] * 3 + ["homogeneous"] * 3,
                           "time_s": [0.0, 1.0, 2.0] * 2,
                           "mean": [0.1, 0.3, 0.4, 0.05, 0.1, 0.12],
                           "se": [0.01, 0.02, 0.03, 0.0, 0.01, 0.01]})
    fig = coverage_curves(curves, {"heterogeneous": 0.63, "homogeneous": 0.22})
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert lines["heterogeneous"].get_ydata() == pytest.approx([10, 30, 40])
    assert list(lines["paper, heterogeneous: 63 %"].get_ydata()) == [63, 63]
    assert list(lines["paper, homogeneous: 22 %"].get_ydata()) == [22, 22]
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    assert band.min() == pytest.approx(9.0) and band.max() == pytest.approx(43.0)


def test_every_snapshot_draws_every_body_the_trace_holds():
    rows = []
    for label, shift in (("a", 0.0), ("b", 5.0)):
        rows += [{"snapshot": label, "kind": "base", "agent_id": -1, "x_m": 1.0, "y_m": 1.0,
                  "heading_rad": 0.0, "links": [0]},
                 {"snapshot": label, "kind": "relay", "agent_id": 0, "x_m": 10 + shift,
                  "y_m": 10.0, "heading_rad": 0.0, "links": [-1, 1]},
                 {"snapshot": label, "kind": "relay", "agent_id": 1, "x_m": 20 + shift,
                  "y_m": 15.0, "heading_rad": 0.0, "links": [0]},
                 {"snapshot": label, "kind": "sensor", "agent_id": 2, "x_m": 12.0,
                  "y_m": 20.0, "heading_rad": 1.0, "links": [0]},
                 {"snapshot": label, "kind": "manipulator", "agent_id": 3, "x_m": 25.0,
                  "y_m": 5.0, "heading_rad": -1.0, "links": [1]},
                 {"snapshot": label, "kind": "evader", "agent_id": 4, "x_m": 40.0,
                  "y_m": 40.0, "heading_rad": 0.0, "links": []}]
    frames = pd.DataFrame(rows)
    fig = snapshots(frames, {"o": [[30, 30], [35, 30], [35, 35]]}, (50.0, 50.0), (45.0, 45.0),
                    {"range_m": 6.0, "min_range_m": 0.5, "half_angle_rad": 0.7})
    assert [ax.get_title() for ax in fig.axes] == ["a", "b"]
    from matplotlib.collections import PathCollection
    from matplotlib.patches import Wedge

    for ax, (_, f) in zip(fig.axes, frames.groupby("snapshot")):
        drawn = {c.get_label(): len(c.get_offsets()) for c in ax.collections
                 if isinstance(c, PathCollection)}
        for kind, grp in f.groupby("kind"):
            assert drawn[kind] == len(grp), kind
        assert drawn["target D"] == 1
        links = [c for c in ax.collections if isinstance(c, LineCollection)][0]
        assert len(links.get_segments()) == sum(len(v) for v in f.links)
        wedges = [p for p in ax.patches if isinstance(p, Wedge)]
        assert len(wedges) == 2 and wedges[0].r == 6.0
