"""Path figures: one run (:func:`plot_result`) or several on one scenario (:func:`plot_paths`).

2D scenarios get one top view; 3D scenarios a top view (x-y) above a side view (x-z),
both at equal scale, sharing x. Obstacles are drawn as their true shapes
(:mod:`apfnav.plots.shapes`), the start and the goal (with its arrival radius) are
marked, the potential controller's deadlock-escape segments are highlighted, and a run
that ended in a collision or a timeout is marked where it ended. Nothing is recomputed:
the figures read the recorded trajectories only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from apfnav.plots import style
from apfnav.plots.shapes import draw_side, draw_top, view_limits

__all__ = ["plot_result", "plot_paths", "draw_run", "draw_endpoints"]

_OUTCOME_TEXT = {"arrived": "arrived", "collided": "collided", "timeout": "timed out"}


def _summary(result: Any) -> str:
    m = result.metrics
    if m.get("success"):
        return f"arrived in {m['time_s']:.1f} s, energy index {m['energy_index']:.2f}"
    end = float(result.trajectory.t[-1]) if len(result.trajectory) else 0.0
    return f"{_OUTCOME_TEXT.get(result.outcome, result.outcome)} at t = {end:.1f} s"


def _escape_mask(mode: np.ndarray) -> np.ndarray:
    """Rows on an escape segment: in escape, or the row right after one (closes the line)."""
    esc = mode == "escape"
    after = np.zeros_like(esc)
    after[1:] = esc[:-1]
    return esc | after


def _masked(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    out = np.array(values, dtype=float)
    out[~mask] = np.nan
    return out


def draw_run(axes: Sequence[tuple[Any, tuple[int, int]]], result: Any, colour: str,
              name: str, *, show_hits: bool, show_escape: bool, handles: dict,
              outline: bool = False, linewidth: float = 1.8) -> None:
    """Draw ``result``'s path (and its detections, escape segments and end marker) on each
    ``(ax, (i, j))`` of ``axes`` (coordinates ``i``, ``j`` of the positions), adding its
    legend entries to ``handles``; shared with the field figure."""
    from matplotlib import patheffects
    from matplotlib.lines import Line2D

    effects = ([patheffects.Stroke(linewidth=3.4, foreground="white"), patheffects.Normal()]
               if outline else None)
    traj = result.trajectory
    P = traj.position
    esc = _escape_mask(np.asarray(traj.mode)) if show_escape else None
    for ax, (i, j) in axes:
        if show_hits and traj.hits.shape[0]:
            ax.scatter(traj.hits[:, i], traj.hits[:, j], s=2, color=style.HITS, alpha=0.35,
                       linewidths=0, zorder=2)
            handles.setdefault("hits", Line2D([], [], marker="o", linestyle="none",
                                              markersize=3, color=style.HITS, alpha=0.6,
                                              label="sensor detections"))
        if esc is not None and esc.any():
            ax.plot(_masked(P[:, i], esc), _masked(P[:, j], esc), color=style.ESCAPE,
                    linewidth=8 if outline else 6, alpha=0.7, solid_capstyle="round", zorder=3)
            handles.setdefault("escape", Line2D([], [], color=style.ESCAPE, linewidth=6,
                                                alpha=0.7, label="deadlock escape"))
        ax.plot(P[:, i], P[:, j], color=colour, linewidth=linewidth, zorder=4,
                path_effects=effects)
        if result.outcome == "collided":
            ax.plot(P[-1, i], P[-1, j], marker="X", markersize=10, color=colour,
                    markeredgecolor="black", zorder=6)
            handles.setdefault("collided", Line2D([], [], marker="X", linestyle="none",
                                                  markersize=9, color="white",
                                                  markeredgecolor="black",
                                                  label="collision"))
        elif result.outcome == "timeout":
            ax.plot(P[-1, i], P[-1, j], marker="s", markersize=7, color=colour,
                    markeredgecolor="black", zorder=6)
            handles.setdefault("timeout", Line2D([], [], marker="s", linestyle="none",
                                                 markersize=7, color="white",
                                                 markeredgecolor="black",
                                                 label="end of run (timeout)"))
    handles[f"run:{name}"] = Line2D([], [], color=colour, linewidth=max(linewidth, 2.0),
                                    label=f"{name}: {_summary(result)}")


def draw_endpoints(ax: Any, scenario: Any, i: int, j: int, handles: dict) -> None:
    """Draw the start and the goal circle of ``scenario`` on ``ax`` (coordinates ``i``,
    ``j``), adding their legend entries to ``handles``; shared with the field figure."""
    from matplotlib import patches
    from matplotlib.lines import Line2D

    s, g = scenario.start_position, scenario.goal_position
    ax.plot(s[i], s[j], marker="o", markersize=8, color="black", markerfacecolor="white",
            markeredgewidth=2, zorder=7)
    ax.add_patch(patches.Circle((g[i], g[j]), scenario.goal.radius, fill=False,
                                edgecolor=style.GOAL, linestyle="--", linewidth=1.4,
                                zorder=5))
    ax.plot(g[i], g[j], marker="*", markersize=14, color=style.GOAL,
            markeredgecolor="black", markeredgewidth=0.6, zorder=7)
    handles.setdefault("start", Line2D([], [], marker="o", linestyle="none", markersize=8,
                                       color="black", markerfacecolor="white",
                                       markeredgewidth=2, label="start"))
    handles.setdefault("goal", Line2D([], [], marker="*", linestyle="none", markersize=13,
                                      color=style.GOAL, markeredgecolor="black",
                                      markeredgewidth=0.6,
                                      label=f"goal (radius {scenario.goal.radius:g} m)"))


def _layout(results: Sequence[Any], width: float):
    """Figure, [(axes, (i, j))] with limits and equal aspect set."""
    sc = results[0].scenario
    world = results[0].world
    pts = [r.trajectory.position for r in results]
    pts += [sc.start_position[None, :], sc.goal_position[None, :]]
    g, rg = sc.goal_position, sc.goal.radius
    pts.append(np.vstack([g - rg, g + rg]))
    if sc.dimension == 2:
        xl, yl = view_limits(pts, world, (0, 1))
        xr = xl[1] - xl[0]
        xl, yl = view_limits(pts, world, (0, 1), min_extent=0.4 * xr)
        xr, yr = xl[1] - xl[0], yl[1] - yl[0]
        height = float(np.clip(width * yr / xr + 1.6, 3.0, 10.0))
        fig = style.new_figure((width, height))
        ax = fig.add_subplot()
        ax.set_xlim(*xl)
        ax.set_ylim(*yl)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        return fig, [(ax, (0, 1))]
    xl, yl = view_limits(pts, world, (0, 1), reach=0.15)
    xr = xl[1] - xl[0]
    xl, yl = view_limits(pts, world, (0, 1), reach=0.15, min_extent=0.25 * xr)
    xl2, zl = view_limits(pts, world, (0, 2), min_extent=0.2 * xr, grow_up=True,
                          ceiling=0.0)
    xl = (min(xl[0], xl2[0]), max(xl[1], xl2[1]))
    xr, yr, zr = xl[1] - xl[0], yl[1] - yl[0], zl[1] - zl[0]
    height = float(np.clip(width * (yr + zr) / xr + 2.2, 4.0, 14.0))
    fig = style.new_figure((width, height))
    gs = fig.add_gridspec(2, 1, height_ratios=[yr, zr])
    top = fig.add_subplot(gs[0])
    side = fig.add_subplot(gs[1], sharex=top)
    top.set_xlim(*xl)
    top.set_ylim(*yl)
    side.set_ylim(*zl)
    for ax in (top, side):
        ax.set_aspect("equal", adjustable="box")
    top.set_title("top view (x-y): obstacle footprints", fontsize=10)
    side.set_title("side view (x-z): obstacle profiles projected on x-z, seabed along "
                   "the start-goal line", fontsize=10)
    top.set_ylabel("y [m]")
    side.set_xlabel("x [m]")
    side.set_ylabel("z [m] (up; depth = -z)")
    return fig, [(top, (0, 1)), (side, (0, 2))]


def _draw_world(fig_axes, scenario: Any, world: Any, handles: dict) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    obstacle = seabed = surface = False
    for ax, (_, j) in fig_axes:
        if j == 1:
            obstacle |= draw_top(ax, world, colorbar=[a for a, _ in fig_axes]) > 0
        else:
            drawn = draw_side(ax, world, ax.get_xlim(), ax.get_ylim(),
                              scenario.start_position, scenario.goal_position)
            obstacle |= drawn["obstacle"]
            seabed |= drawn["seabed"]
            surface |= drawn["surface"]
        ax.grid(True, linewidth=0.4, alpha=0.5)
    top = fig_axes[0][0]
    if len(fig_axes) > 1 and any(a.get_label() == "<colorbar>" for a in top.figure.axes):
        top.set_title(top.get_title() + ", seabed height shaded", fontsize=10)
    if obstacle:
        handles["obstacle"] = Patch(**style.OBSTACLE, label="obstacle")
    if seabed:
        handles["seabed"] = Patch(facecolor=style.SEABED["facecolor"],
                                  edgecolor=style.SEABED["edgecolor"], label="seabed")
    if surface:
        handles["surface"] = Line2D([], [], color=style.SURFACE, linewidth=1.2,
                                    label="sea surface (z = 0)")


def _legend(fig: Any, handles: dict) -> None:
    order = [k for k in handles if k.startswith("run:")]
    order += [k for k in ("start", "goal", "obstacle", "seabed", "surface", "escape", "hits",
                          "collided", "timeout") if k in handles]
    hs = [handles[k] for k in order]
    runs = sum(k.startswith("run:") for k in order)
    ncols = 2 if runs <= 2 else 3
    fig.legend(handles=hs, loc="outside lower center", ncols=ncols, fontsize=8,
               frameon=False)


def plot_paths(results: Sequence[Any], path: Any = None, *, title: str | None = None,
               show_hits: bool = False, width: float = 10.0, dpi: float = 150,
               labels: Sequence[str] | None = None):
    """Overlay the paths of several runs of one scenario (e.g. one per controller).

    Args:
        results: :class:`~apfnav.sim.simulate.SimResult` objects of the same scenario.
        path: save the figure there (PNG by suffix, written atomically) if given.
        title: figure title (default: the scenario and the controllers).
        show_hits: also draw every sensor detection point of every run.
        width: figure width, inches.
        dpi: resolution of the saved file.
        labels: one legend label per run (e.g. variants of one controller, which then get
            a colour each); default: the controllers' names.

    Returns:
        the :class:`matplotlib.figure.Figure`.
    """
    results = list(results)
    if not results:
        raise ValueError("results: expected at least one SimResult, got none")
    if labels is not None:
        labels = [str(x) for x in labels]
        if len(labels) != len(results):
            raise ValueError(f"labels: expected one per run ({len(results)}), "
                             f"got {len(labels)}")
    names = {r.scenario.name for r in results}
    if len(names) > 1:
        raise ValueError(f"results: expected runs of one scenario, got {sorted(names)}")
    sc = results[0].scenario
    fig, axes = _layout(results, width)
    handles: dict[str, Any] = {}
    _draw_world(axes, sc, results[0].world, handles)
    n = len(results)
    names = labels or [style.label(r.controller) for r in results]
    for k, r in enumerate(results):
        # earlier runs are drawn wider, so that a later one on the same track leaves
        # them visible on both sides
        colour = style.color("" if labels else r.controller, k)
        draw_run(axes, r, colour, names[k],
                  show_hits=show_hits, show_escape=style.counts_escapes(r.controller),
                  handles=handles, linewidth=1.8 + 1.8 * (n - 1 - k))
    for ax, (i, j) in axes:
        draw_endpoints(ax, sc, i, j, handles)
    if title is None:
        title = f"{sc.name}: " + " vs ".join(names)
    fig.suptitle(title, fontsize=12)
    _legend(fig, handles)
    return style.finish(fig, path, dpi)


def plot_result(result: Any, path: Any = None, *, title: str | None = None,
                show_hits: bool = True, width: float = 10.0, dpi: float = 150):
    """The path of one run over its world (``SimResult.plot`` calls this).

    2D: a top view. 3D: a top view (x-y) and a side view (x-z). The sensor's detection
    points are drawn as small grey dots (``show_hits``). Same keywords as
    :func:`plot_paths`.
    """
    if title is None:
        title = (f"{result.scenario.name}: {style.label(result.controller)} "
                 f"(seed {result.seed})")
    return plot_paths([result], path, title=title, show_hits=show_hits, width=width,
                      dpi=dpi)
