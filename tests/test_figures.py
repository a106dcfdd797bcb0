"""Figures are checked through their matplotlib objects (not pixels): bars, whiskers,
lines and artists against the tables they are drawn from."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.container import BarContainer

from analysis.figures import collection_bars, ga_curves, save_figure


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
