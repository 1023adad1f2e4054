"""Bar charts of one metric per scenario and controller (the paper's Figures 7 and 8).

Rows are plain mappings (one per run) with ``scenario``, ``controller``, ``success``,
``outcome`` and the metric, e.g. the rows of ``results.csv``; see
:func:`apfnav.experiments.reproduce.result_row`. Bars are grouped by scenario, one colour per
controller (sequential red, potential blue). A run that did not arrive gets a hatched bar
(its value up to the end of the run) or, when the metric has no value (no arrival time),
an empty slot saying why. When the first plotted controller that is not a reference (the
potential method, say) and a reference (the registry's, ranked: sequential, then plain)
both arrived, the relative difference is written above the group.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from apfnav.plots import style
from apfnav.sim.controllers import reference_order

__all__ = ["plot_bars", "METRIC_LABELS"]

METRIC_LABELS = {
    "time_s": "time to reach the goal [s]",
    "energy_index": "energy index: weighted actuator travel [-]",
    "path_length_m": "path length [m]",
    "min_clearance_m": "minimum clearance [m]",
}
"""Default y-axis label per metric key."""

def _fmt(v: float) -> str:
    return f"{v:.1f}" if abs(v) >= 10 else f"{v:.2f}"


def _ok(row: Mapping[str, Any]) -> bool:
    s = row.get("success")
    return s is True or str(s).lower() == "true"


def _value(row: Mapping[str, Any], metric: str) -> float | None:
    v = row.get(metric)
    if v is None or v == "":
        return None
    return float(v)


def plot_bars(rows: Sequence[Mapping[str, Any]], metric: str, path: Any = None, *,
              ylabel: str | None = None, title: str | None = None,
              scenarios: Sequence[str] | None = None,
              controllers: Sequence[str] | None = None,
              width: float = 7.0, height: float = 4.5, dpi: float = 150):
    """Grouped bars of ``metric`` for each scenario (groups) and controller (colours).

    Args:
        rows: one mapping per run (see the module docstring).
        metric: the key to plot, e.g. ``"time_s"`` or ``"energy_index"``.
        path: save the figure there (written atomically) if given.
        ylabel: y-axis label (default from :data:`METRIC_LABELS`).
        title: figure title.
        scenarios, controllers: order (and subset) of groups and bars; default: as they
            first appear in ``rows``.
        width, height: figure size, inches.
        dpi: resolution of the saved file.

    Returns:
        the :class:`matplotlib.figure.Figure`.
    """
    rows = list(rows)
    if not rows:
        raise ValueError("rows: expected at least one run, got none")
    if scenarios is None:
        scenarios = list(dict.fromkeys(str(r["scenario"]) for r in rows))
    if controllers is None:
        controllers = list(dict.fromkeys(str(r["controller"]) for r in rows))
    table = {(str(r["scenario"]), str(r["controller"])): r for r in rows}
    fig = style.new_figure((width, height))
    ax = fig.add_subplot()
    n = len(controllers)
    bar_w = 0.8 / max(n, 1)
    top = 0.0
    for r in rows:
        v = _value(r, metric)
        if v is not None:
            top = max(top, v)
    top = top or 1.0
    hatched = False
    for k, ctrl in enumerate(controllers):
        colour = style.color(ctrl, k)
        for g, sc in enumerate(scenarios):
            row = table.get((sc, ctrl))
            if row is None:
                continue
            x = g + (k - (n - 1) / 2.0) * bar_w
            v = _value(row, metric)
            ok = _ok(row)
            if v is None:
                ax.text(x, 0.02 * top, f"n/a\n({row.get('outcome', 'failed')})",
                        ha="center", va="bottom", fontsize=7, rotation=90, color=colour)
                continue
            hatched |= not ok
            ax.bar(x, v, bar_w * 0.92, color=colour if ok else "white", edgecolor=colour,
                   hatch=None if ok else "///", linewidth=1.5)
            text = _fmt(v) if ok else f"{_fmt(v)}\n({row.get('outcome', 'failed')})"
            ax.text(x, v + 0.015 * top, text, ha="center", va="bottom", fontsize=8)
    baselines = reference_order()
    subject = next((c for c in controllers if c not in baselines), None)
    for g, sc in enumerate(scenarios):
        pot = table.get((sc, subject))
        if pot is None or not _ok(pot) or _value(pot, metric) is None:
            continue
        for base in baselines:
            ref = table.get((sc, base))
            if ref is None or not _ok(ref) or not _value(ref, metric):
                continue
            rel = 100.0 * (_value(pot, metric) / _value(ref, metric) - 1.0)
            ax.text(g, 1.13 * top, f"{subject} vs {base}: {rel:+.1f} %", ha="center",
                    va="bottom", fontsize=8, fontweight="bold")
            break
    ax.set_xticks(range(len(scenarios)), scenarios)
    ax.set_xlim(-0.6, len(scenarios) - 0.4)
    ax.set_ylim(0.0, 1.25 * top)
    ax.set_ylabel(ylabel or METRIC_LABELS.get(metric, metric))
    ax.set_xlabel("scenario")
    ax.grid(True, axis="y", linewidth=0.4, alpha=0.5)
    ax.set_axisbelow(True)
    from matplotlib.patches import Patch

    handles = [Patch(facecolor=style.color(c, k), edgecolor=style.color(c, k),
                     label=style.label(c)) for k, c in enumerate(controllers)]
    if hatched:
        handles.append(Patch(facecolor="white", edgecolor="black", hatch="///",
                             label="did not arrive (value up to the end of the run)"))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 3),
               fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=11)
    return style.finish(fig, path, dpi)
