"""Bar charts of a metric per scenario and controller (Figures 7 and 8)."""

from __future__ import annotations

import pytest

import apfnav
from apfnav.experiments.reproduce import result_row
from apfnav.plots.bars import plot_bars

PNG = b"\x89PNG\r\n\x1a\n"

ROWS = [
    {"scenario": "vertical-3d", "controller": "sequential", "outcome": "arrived",
     "success": True, "time_s": 150.0, "energy_index": 5.0},
    {"scenario": "vertical-3d", "controller": "potential", "outcome": "arrived",
     "success": True, "time_s": 140.0, "energy_index": 4.0},
    {"scenario": "horizontal-3d", "controller": "sequential", "outcome": "arrived",
     "success": "True", "time_s": "170.0", "energy_index": "6.0"},
    {"scenario": "horizontal-3d", "controller": "potential", "outcome": "collided",
     "success": "False", "time_s": "", "energy_index": "2.0"},
]


@pytest.mark.parametrize("metric", ["time_s", "energy_index"])
def test_bars_png(metric, tmp_path):
    out = tmp_path / f"{metric}.png"
    fig = plot_bars(ROWS, metric, out, dpi=40, title=metric)
    assert out.read_bytes()[:8] == PNG
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["vertical-3d", "horizontal-3d"]
    assert ax.get_ylabel().endswith("[s]" if metric == "time_s" else "[-]")
    texts = " ".join(t.get_text() for t in ax.texts)
    want = "-6.7 %" if metric == "time_s" else "-20.0 %"  # vertical-3d: 140/150, 4/5
    assert f"potential vs sequential: {want}" in texts
    assert "collided" in texts


def test_bar_colours(tmp_path):
    from matplotlib.colors import to_hex

    fig = plot_bars(ROWS[:2], "time_s")
    bars = fig.axes[0].patches
    assert [to_hex(b.get_facecolor()) for b in bars] == ["#d62728", "#1f4fbf"]
    assert [b.get_height() for b in bars] == [150.0, 140.0]


def test_bars_from_simulated_2d_and_3d_results(tmp_path):
    rows = [result_row(apfnav.simulate("deadlock-2d", c)) for c in ("plain", "potential")]
    plot_bars(rows, "energy_index", tmp_path / "e2.png", dpi=40)
    assert (tmp_path / "e2.png").read_bytes()[:8] == PNG
    rows3 = [result_row(apfnav.simulate("vertical-3d", c)) for c in ("sequential",
                                                                     "potential")]
    plot_bars(rows3, "time_s", tmp_path / "t3.png", dpi=40)
    assert (tmp_path / "t3.png").read_bytes()[:8] == PNG


def test_bars_need_rows():
    with pytest.raises(ValueError, match="at least one"):
        plot_bars([], "time_s")
