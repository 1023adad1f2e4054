"""One self-contained HTML page of one or more runs of a scenario (the ``view`` extra).

``write_html(results, path)`` (``SimResult.to_html(path)``, ``apfnav view``) writes a
page that opens offline (plotly's library is embedded in it): the world in 3D (2D worlds
flat, see :mod:`apfnav.plots.html_world`), each run's path with its deadlock-escape
segments, and a time slider with a play button that moves each vehicle and shows, at
that instant, its beams, this scan's detections, the stored obstacle coordinates and the
commanded direction (:mod:`apfnav.plots.html_run`; runs simulated with ``record=True``),
beside a panel with the runs' metrics. Large runs are decimated (fewer frames, rays,
points) until the page is below ``max_bytes``. World frame, z up, metres, seconds.

plotly is imported only here, when a page is made; without it a
:class:`~apfnav.errors.MissingExtraError` names ``pip install "apfnav[view]"``.
"""

from __future__ import annotations

import html as _html
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.errors import ConfigError, MissingExtraError
from apfnav.io import write_text
from apfnav.plots import style
from apfnav.plots.html_run import (
    DYNAMIC,
    Budget,
    frame_times,
    frame_traces,
    legend_proxies,
    path_traces,
)
from apfnav.plots.html_world import world_traces_2d, world_traces_3d
from apfnav.plots.shapes import view_limits

__all__ = ["DIV_ID", "MAX_BYTES", "Budget", "require_plotly", "build_figure", "figure_dict",
           "metrics_table", "page_html", "write_html"]

DIV_ID = "apfnav-view"
"""The id of the page's plot element (its ``<div>``)."""

MAX_BYTES = 10_000_000
"""Default upper bound of a page's size, bytes (plotly's library itself is about 4.8 MB)."""

INSTALL_HINT = 'pip install "apfnav[view]"'


def require_plotly() -> Any:
    """The plotly package, or a :class:`~apfnav.errors.MissingExtraError` naming the
    ``view`` extra."""
    try:
        import plotly
        import plotly.graph_objects  # noqa: F401
    except ImportError:
        raise MissingExtraError(f"plotly is not installed; the HTML view needs it: "
                                f"{INSTALL_HINT}") from None
    return plotly


def _check(results: Sequence[Any]) -> list[Any]:
    results = list(results)
    if not results:
        raise ConfigError("results: expected at least one SimResult, got none")
    names = {r.scenario.name for r in results}
    if len(names) > 1:
        raise ConfigError(f"results: expected runs of one scenario, got {sorted(names)}")
    if any(len(r.trajectory) == 0 for r in results):
        raise ConfigError("results: a run has an empty trajectory")
    return results


def _limits(results: list[Any]) -> list[tuple[float, float]]:
    """The view's axis limits (m): the paths, start and goal, with the obstacles near
    them (as the static 3D figure, :mod:`apfnav.plots.view3d`)."""
    sc, world = results[0].scenario, results[0].world
    pts = [r.trajectory.position for r in results]
    pts += [sc.start_position[None, :], sc.goal_position[None, :]]
    if sc.dimension == 2:
        xl, yl = view_limits(pts, world, (0, 1))
        return [xl, yl]
    xl, yl = view_limits(pts, world, (0, 1), reach=0.15)
    xr = xl[1] - xl[0]
    xl, yl = view_limits(pts, world, (0, 1), reach=0.15, min_extent=0.35 * xr)
    _, zl = view_limits(pts, world, (0, 2), grow_up=True, ceiling=0.0, min_extent=0.15 * xr)
    return [xl, yl, zl]


def _endpoints(sc: Any) -> list[dict[str, Any]]:
    dim = sc.dimension
    kind = "scatter3d" if dim == 3 else "scatter"
    out = []
    for name, p, marker in (
        ("start", sc.start_position, {"color": "white", "symbol": "circle",
                                      "line": {"color": "black", "width": 2}}),
        (f"goal (radius {sc.goal.radius:g} m)", sc.goal_position,
         {"color": style.GOAL, "symbol": "diamond" if dim == 3 else "star",
          "line": {"color": "black", "width": 1}}),
    ):
        xyz = {a: [float(p[i])] for i, a in enumerate("xyz"[:dim])}
        out.append({"type": kind, "mode": "markers", **xyz, "name": name,
                    "marker": {**marker, "size": 8 if dim == 3 else 14},
                    "hoverinfo": "name"})
    if dim == 2:
        a = np.linspace(0.0, 2.0 * np.pi, 49)
        g, r = sc.goal_position, sc.goal.radius
        out.append({"type": "scatter", "mode": "lines", "x": np.round(g[0] + r * np.cos(a), 3),
                    "y": np.round(g[1] + r * np.sin(a), 3), "showlegend": False,
                    "line": {"color": style.GOAL, "dash": "dash", "width": 1.5},
                    "hoverinfo": "skip"})
    return out


def build_figure(results: Sequence[Any], *, budget: Budget | None = None,
                 title: str | None = None) -> Any:
    """The plotly :class:`~plotly.graph_objects.Figure` of the page: world, paths and the
    slider frames of ``results`` (:class:`~apfnav.sim.simulate.SimResult` of one
    scenario), decimated to ``budget``."""
    require_plotly()
    import plotly.graph_objects as go

    return go.Figure(figure_dict(results, budget=budget, title=title))


def figure_dict(results: Sequence[Any], *, budget: Budget | None = None,
                title: str | None = None) -> dict[str, Any]:
    """:func:`build_figure` as a plain dictionary (``data``, ``layout``, ``frames``),
    not validated by plotly (the page is written from it, much faster)."""
    results = _check(results)
    budget = budget or Budget()
    sc, world = results[0].scenario, results[0].world
    dim = int(sc.dimension)
    lim = _limits(results)
    data: list[dict[str, Any]] = world_traces_3d(world, lim) if dim == 3 else world_traces_2d(world)
    data += _endpoints(sc)
    first_escape = True
    for k, r in enumerate(results):
        paths = path_traces(r, k, budget, first_escape)
        first_escape &= len(paths) < 2
        data += paths
    spans = [b - a for a, b in lim]
    arrow = 0.06 * max(spans)
    times = frame_times(results, budget.frames)
    dynamic0 = len(data)
    for k, r in enumerate(results):
        data += frame_traces(r, k, 0.0, budget, arrow)
    indices = list(range(dynamic0, dynamic0 + len(DYNAMIC) * len(results)))
    if any(r.record is not None for r in results):  # often empty: legends stand apart
        data += legend_proxies(dim, sc.start_position)
    frames = []
    for f, t in enumerate(times):
        fdata: list[dict[str, Any]] = []
        for k, r in enumerate(results):
            fdata += frame_traces(r, k, float(t), budget, arrow)
        frames.append({"data": fdata, "traces": indices, "name": str(f)})
    redraw = dim == 3
    step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": redraw},
                 "transition": {"duration": 0}}
    slider = {
        "active": 0, "x": 0.1, "len": 0.9, "y": 0.0, "pad": {"t": 30},
        "currentvalue": {"prefix": "t = ", "suffix": " s", "font": {"size": 14},
                         "xanchor": "right"},
        "steps": [{"label": f"{t:.1f}", "method": "animate", "args": [[str(f)], step_args]}
                  for f, t in enumerate(times)],
    }
    buttons = {
        "type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "xanchor": "left",
        "yanchor": "top", "pad": {"t": 38, "r": 8}, "showactive": False,
        "buttons": [
            {"label": "play", "method": "animate",
             "args": [None, {"frame": {"duration": 60, "redraw": redraw},
                             "fromcurrent": True, "transition": {"duration": 0}}]},
            {"label": "pause", "method": "animate",
             "args": [[None], {"mode": "immediate", "frame": {"duration": 0, "redraw": False},
                               "transition": {"duration": 0}}]},
        ],
    }
    layout: dict[str, Any] = {
        "title": {"text": _html.escape(title or f"{sc.name}: "
                                       + " vs ".join(style.label(r.controller)
                                                     for r in results))},
        "sliders": [slider], "updatemenus": [buttons], "uirevision": "apfnav",
        "legend": {"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)",
                   "itemsizing": "constant"},
        "margin": {"l": 10, "r": 10, "t": 50, "b": 10}, "paper_bgcolor": "white",
    }
    if dim == 3:
        norm = float(np.linalg.norm(spans)) / math.sqrt(3.0)  # the default cube's size
        layout["scene"] = {
            "xaxis": {"title": {"text": "x [m]"}, "range": list(lim[0])},
            "yaxis": {"title": {"text": "y [m]"}, "range": list(lim[1])},
            "zaxis": {"title": {"text": "z [m] (up)"}, "range": list(lim[2])},
            "aspectmode": "manual",
            "aspectratio": {a: s / norm for a, s in zip("xyz", spans, strict=True)},
            "camera": {"eye": {"x": -0.9, "y": -1.6, "z": 0.9}},
            "domain": {"x": [_LEGEND_WIDTH, 1.0], "y": [0.0, 1.0]},
        }
    else:
        layout["xaxis"] = {"title": {"text": "x [m]"}, "range": list(lim[0]),
                           "domain": [_LEGEND_WIDTH + 0.06, 1.0]}
        layout["yaxis"] = {"title": {"text": "y [m]"}, "range": list(lim[1]),
                           "scaleanchor": "x", "scaleratio": 1}
        layout["plot_bgcolor"] = "white"
    return {"data": data, "layout": layout, "frames": frames}


_LEGEND_WIDTH = 0.2
"""Fraction of the plot's width left of the view, for the legend."""

_METRIC_ROWS = (
    ("outcome", None, ""), ("success", "success", ""), ("collided", "collided", ""),
    ("time [s]", "time_s", "{:.1f}"), ("path length [m]", "path_length_m", "{:.1f}"),
    ("energy index", "energy_index", "{:.2f}"), ("min clearance [m]", "min_clearance_m",
                                                  "{:.2f}"),
    ("escapes", "escapes", ""),
)


def _cell(value: Any, fmt: str) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if fmt and isinstance(value, float | int | np.floating | np.integer):
        return fmt.format(float(value))
    return str(value)


def metrics_table(results: Sequence[Any]) -> str:
    """The metrics panel: an HTML table, one column per run."""
    esc = _html.escape
    head = "".join(f"<th>{esc(style.label(r.controller))}</th>" for r in results)
    rows = []
    for label, key, fmt in _METRIC_ROWS:
        cells = "".join(
            f"<td>{esc(_cell(r.outcome if key is None else r.metrics.get(key), fmt))}</td>"
            for r in results)
        rows.append(f"<tr><th>{esc(label)}</th>{cells}</tr>")
    rows.append("<tr><th>seed</th>" + "".join(f"<td>{int(r.seed)}</td>" for r in results)
                + "</tr>")
    rows.append("<tr><th>control steps recorded</th>" + "".join(
        f"<td>{len(r.record) if r.record is not None else 'none'}</td>" for r in results)
        + "</tr>")
    return (f'<table class="metrics"><thead><tr><th>metric</th>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>")


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 0; color: #222; }}
main {{ display: grid; grid-template-columns: minmax(0, 1fr) 300px; gap: 12px;
  padding: 8px; }}
@media (max-width: 900px) {{ main {{ grid-template-columns: minmax(0, 1fr); }} }}
#plot {{ height: 88vh; min-height: 480px; }}
aside {{ font-size: 13px; }}
table.metrics {{ border-collapse: collapse; width: 100%; }}
table.metrics th, table.metrics td {{ border-bottom: 1px solid #ddd; padding: 3px 6px;
  text-align: right; }}
table.metrics th:first-child {{ text-align: left; font-weight: normal; }}
aside p {{ color: #555; }}
</style>
</head>
<body>
<main>
<div id="plot">{plot}</div>
<aside>
<h3>{scenario}</h3>
{table}
<p>{note}</p>
<p>World frame: x, y horizontal, z up, metres. Drag the slider or press play: the
vehicle, its beams (each ray to its hit or to the sensor's range), this scan's
detections, the stored obstacle coordinates and the commanded direction follow the
time. Drag to turn the view, scroll to zoom; click a legend entry to hide it.</p>
<p>apfnav {version}</p>
</aside>
</main>
</body>
</html>
"""


def page_html(results: Sequence[Any], *, budget: Budget | None = None,
              title: str | None = None) -> str:
    """The page's text (plotly's library embedded) at ``budget``."""
    from apfnav import __version__

    require_plotly()
    import plotly.io as pio

    results = _check(results)
    fig = figure_dict(results, budget=budget, title=title)
    plot = pio.to_html(fig, full_html=False, include_plotlyjs=True, div_id=DIV_ID,
                       auto_play=False, default_width="100%", default_height="100%",
                       validate=False, config={"responsive": True, "displaylogo": False})
    sc = results[0].scenario
    missing = [style.label(r.controller) for r in results if r.record is None]
    note = ("" if not missing else "Not recorded (no beams, detections or stored "
            "coordinates shown; simulate with record=True): " + ", ".join(missing) + ".")
    return _PAGE.format(title=_html.escape(title or f"apfnav: {sc.name}"), plot=plot,
                        scenario=_html.escape(sc.name), table=metrics_table(results),
                        note=_html.escape(note), version=_html.escape(__version__))


def write_html(results: Sequence[Any], path: str | os.PathLike[str], *,
               title: str | None = None, budget: Budget | None = None,
               max_bytes: int = MAX_BYTES) -> Path:
    """Write the page of ``results`` (:class:`~apfnav.sim.simulate.SimResult` of one
    scenario) to ``path`` (atomically); returns the path.

    Args:
        results: the runs (simulated with ``record=True`` to show beams, detections,
            stored coordinates and commanded directions).
        path: the ``.html`` file to write.
        title: the page's title (default: the scenario and its controllers).
        budget: frames, path rows, rays and points kept (:class:`Budget`).
        max_bytes: upper bound of the file's size; the budget shrinks until the page
            fits (a :class:`~apfnav.errors.ConfigError` if even the smallest does not).
    """
    require_plotly()
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes <= 0:
        raise ConfigError(f"max_bytes: expected an integer > 0, got {max_bytes!r}")
    if hasattr(results, "trajectory"):  # one SimResult
        results = [results]
    results = _check(results)
    budget = budget or Budget()
    from plotly.offline import get_plotlyjs

    fixed = len(get_plotlyjs().encode("utf-8"))  # the library: no decimation shrinks it
    for _ in range(8):
        text = page_html(results, budget=budget, title=title)
        size = len(text.encode("utf-8"))
        if size <= max_bytes:
            return write_text(path, text)
        if max_bytes <= fixed:
            break
        smaller = budget.smaller(1.2 * (size - fixed) / (max_bytes - fixed))
        if smaller == budget:
            break
        budget = smaller
    raise ConfigError(f"max_bytes: the page needs {size} bytes even decimated, more than "
                      f"{max_bytes}")
