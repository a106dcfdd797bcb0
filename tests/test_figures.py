"""Figures are checked through their matplotlib objects (not pixels): bars, whiskers,
lines and artists against the tables they are drawn from."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection
from matplotlib.container import BarContainer

from heteroswarm.analysis.figures import (
    collection_bars,
    coverage_curves,
    ga_curves,
    save_figure,
    sinr_series,
    snapshots,
)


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


def test_the_drone_study_plots_each_combinations_ratio_with_its_interval():
    from heteroswarm.analysis.figures import drone_study

    rows = []
    for layout in ("32", "8,8,8,8"):
        for n in (2, 8):
            for side, r in ((2.5, 1.1), (10.0, 2.6)):
                rows.append({"tags.clusters": layout, "robots.count": n, "arena.width_m": side,
                             "ratio": r + 0.1 * n, "ratio_ci_low": r, "ratio_ci_high": r + 1.0})
    paired = pd.DataFrame(rows)
    fig = drone_study(paired)
    assert [ax.get_title() for ax in fig.axes] == ["1 x 32 tags", "4 x 8 tags"]
    ax = fig.axes[0]
    bars = {c.get_label(): c for c in ax.containers}
    assert list(bars["2 robots"].lines[0].get_ydata()) == pytest.approx([1.3, 2.8])
    assert list(bars["8 robots"].lines[0].get_xdata()) == [2.5, 10.0]
    assert list(np.array(bars["2 robots"].lines[2][0].get_segments())[:, :, 1].ravel()) == \
        pytest.approx([1.1, 2.1, 2.6, 3.6])  # whiskers from ratio_ci_low to ratio_ci_high
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert dashed and list(dashed[0].get_ydata()) == [2.0, 2.0]


def test_a_foraging_trace_shows_its_tags_and_waypoints():
    from heteroswarm.analysis.figures import foraging_paths

    trace = pd.DataFrame({"replicate": 0, "tick": [0, 1, 0, 1], "time_s": [0.5, 1.0, 0.5, 1.0],
                          "agent": ["robot", "robot", "drone", "drone"], "agent_id": 0,
                          "x_m": [1.0, 1.1, 0.2, 0.4], "y_m": [1.0, 1.0, 0.2, 0.2],
                          "state": ["departing", "searching", "flying", "flying"]})
    tags = pd.DataFrame({"replicate": 0, "tag": [0, 1, 2], "x_m": [0.5, 0.6, 2.0],
                         "y_m": [0.5, 0.5, 2.0], "cluster": [0, 0, 1], "cluster_size": [2, 2, 1],
                         "picked_s": [1.0, np.nan, np.nan], "collected_s": [2.0, np.nan, np.nan],
                         "robot": [0, -1, -1]})
    waypoints = pd.DataFrame({"replicate": 0, "waypoint": [0, 1, 2], "source": ["robot", "robot", "drone"],
                              "x_m": [0.5, 0.6, 0.55], "y_m": [0.5, 0.5, 0.5], "laid_s": [0.0, 0.0, 0.5],
                              "weight": [1.0, 1.0, 1.0], "half_life_s": [1.0, 1.0, np.inf],
                              "removed_s": [np.nan, 0.8, np.nan]})
    ax = foraging_paths(trace, (2.5, 2.5), tags=tags, waypoints=waypoints, fence=True).axes[0]
    from matplotlib.collections import PathCollection

    sc = {c.get_label(): c for c in ax.collections if isinstance(c, PathCollection)}
    assert len(sc["tag (collected)"].get_offsets()) == 1 and len(sc["tag (left)"].get_offsets()) == 2
    pher = sc["robot pheromone (size: weight left)"]
    # at the run's end (1 s) the first has half its weight left; the dropped one none
    assert list(pher.get_sizes()) == pytest.approx([10 + 40 * 0.5, 10])
    assert len(sc["drone report (1)"].get_offsets()) == 1
    from matplotlib.patches import Circle

    fence = [p for p in ax.patches if isinstance(p, Circle)][0]
    assert fence.radius == 1.25 and tuple(fence.center) == (1.25, 1.25)
