"""The runs of the browser view (:mod:`apfnav.plots.html`) as plotly traces and frames.

Per run: the path (decimated to at most ``max_points`` rows, the rows where the mode
changes kept) with its deadlock-escape segments highlighted, and five traces that the
time slider moves (:func:`frame_traces`): the vehicle, the beams (ray origin to its hit or
to the sensor's range), this scan's detections, the stored obstacle coordinates and the
commanded direction, each at the latest control step at or before the frame's time.
A run simulated without ``record=True`` shows the vehicle only. World frame, z up, m, s.
Functions return plain trace dictionaries (no plotly import here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from apfnav.errors import ConfigError
from apfnav.plots import style

__all__ = ["DYNAMIC", "Budget", "path_traces", "frame_traces", "frame_times", "legend_proxies"]

DYNAMIC = ("vehicle", "beams", "detections", "stored", "direction")
"""The traces of each run that the slider moves, in order."""

_NAMES = {"beams": "beams (ray to hit or range)", "detections": "this scan's detections",
          "stored": "stored obstacle coordinates", "direction": "commanded direction"}
_DETECTION = "#d62728"
_STORED = "#ff7f0e"


@dataclass(frozen=True)
class Budget:
    """How much of each run goes into the page (the page's size follows these).

    Attributes:
        frames: slider positions (frames), >= 2.
        path_points: most rows of a drawn path.
        rays: most rays drawn per scan (every k-th ray beyond that).
        points: most detections, and most stored coordinates, drawn per frame.
    """

    frames: int = 200
    path_points: int = 4000
    rays: int = 90
    points: int = 300

    def __post_init__(self) -> None:
        for name, low in (("frames", 2), ("path_points", 2), ("rays", 1), ("points", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
                raise ConfigError(f"Budget.{name}: expected an integer >= {low}, got {v!r}")

    def smaller(self, factor: float) -> Budget:
        """This budget with every count divided by ``factor`` (> 1), within minimums."""
        return Budget(max(2, int(self.frames / factor)), max(200, int(self.path_points / factor)),
                      max(8, int(self.rays / factor)), max(30, int(self.points / factor)))


def _every(n: int, most: int) -> slice:
    """A stride keeping at most ``most`` of ``n`` items."""
    return slice(None, None, max(1, -(-n // max(1, most))))


def _r(a: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(a, dtype=float), 3)


def _xyz(P: np.ndarray, dim: int) -> dict[str, Any]:
    """``{"x": ..., "y": ...[, "z": ...]}`` of the (N, D) points ``P`` (None marks gaps)."""
    names = "xyz"[:dim]
    if P.dtype == object:
        return {names[i]: P[:, i].tolist() for i in range(dim)}
    P = _r(P)
    return {names[i]: P[:, i] for i in range(dim)}


def _segments(origins: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The segments ``origins[k] -> ends[k]`` as one (3K, D) object array, None between."""
    K, D = ends.shape
    out = np.full((3 * K, D), None, dtype=object)
    out[0::3] = _r(np.broadcast_to(origins, ends.shape)).tolist()
    out[1::3] = _r(ends).tolist()
    return out


def _decimated_rows(mode: np.ndarray, most: int) -> np.ndarray:
    """Row indices of a path kept by decimation: every k-th, the last, and the rows on
    either side of a change of mode."""
    K = mode.shape[0]
    keep = np.arange(K)[_every(K, most)]
    change = np.flatnonzero(mode[1:] != mode[:-1])
    return np.unique(np.concatenate([keep, change, change + 1, [K - 1]])) if K else keep


def path_traces(result: Any, index: int, budget: Budget, first_escape: bool
                ) -> list[dict[str, Any]]:
    """The path of ``result`` (run ``index`` of the page, for its colour) and, for a
    controller that reports escapes, its escape segments (NaN-masked elsewhere)."""
    traj = result.trajectory
    dim = traj.dimension
    kind = "scatter3d" if dim == 3 else "scatter"
    colour = style.color(result.controller, index)
    mode = np.asarray(traj.mode)
    rows = _decimated_rows(mode, budget.path_points)
    P = traj.position[rows]
    m = result.metrics
    summary = (f"arrived in {m['time_s']:.1f} s" if m.get("success") else result.outcome)
    label = f"{style.label(result.controller)} ({summary})"
    hover = ("t = %{customdata[0]:.1f} s, %{customdata[1]}<extra>" + label + "</extra>")
    custom = np.empty((rows.shape[0], 2), dtype=object)
    custom[:, 0] = _r(traj.t[rows]).tolist()
    custom[:, 1] = mode[rows].tolist()
    traces = [{"type": kind, "mode": "lines", **_xyz(P, dim), "name": label,
               "legendgroup": f"run{index}", "line": {"color": colour, "width": 5},
               "customdata": custom.tolist(), "hovertemplate": hover}]
    esc = mode[rows] == "escape"
    if esc.any():
        shown = esc.copy()
        shown[1:] |= esc[:-1]  # the row after an escape closes its segment
        E = np.where(shown[:, None], P, np.nan)
        traces.append({"type": kind, "mode": "lines", **_xyz(E, dim),
                       "name": "deadlock escape (mode escape)", "legendgroup": "escape",
                       "showlegend": first_escape, "connectgaps": False,
                       "line": {"color": style.ESCAPE, "width": 12}, "opacity": 0.7,
                       "hoverinfo": "skip"})
    return traces


def frame_times(results: list[Any], frames: int) -> np.ndarray:
    """``frames`` times evenly over the longest run, s."""
    end = max(float(r.trajectory.t[-1]) for r in results if len(r.trajectory))
    return np.linspace(0.0, end, max(2, int(frames)))


def _empty(dim: int) -> dict[str, Any]:
    return {a: [] for a in "xyz"[:dim]}


def frame_traces(result: Any, index: int, t: float, budget: Budget, arrow: float
                 ) -> list[dict[str, Any]]:
    """The :data:`DYNAMIC` traces of ``result`` (run ``index`` of the page) at time ``t``
    (s): the vehicle at the trajectory row in force, and the scan and command of the
    latest control step at or before it (``arrow``: the drawn length of the commanded
    direction, m). Their legend entries are :func:`legend_proxies`."""
    traj = result.trajectory
    dim = traj.dimension
    kind = "scatter3d" if dim == 3 else "scatter"
    colour = style.color(result.controller, index)
    row = int(np.clip(np.searchsorted(traj.t, t + 1e-9, side="right") - 1, 0, len(traj) - 1))
    pos = traj.position[row]
    rec = getattr(result, "record", None)
    step = -1
    if rec is not None and len(rec):
        step = int(np.searchsorted(rec.row, row, side="right") - 1)
    name = style.label(result.controller)
    size = 7 if dim == 3 else 11
    vehicle = {"type": kind, "mode": "markers", **_xyz(pos[None, :], dim),
               "name": f"{name}: vehicle", "legendgroup": f"run{index}",
               "marker": {"size": size, "color": colour, "symbol": "circle",
                          "line": {"color": "black", "width": 2}},
               "hovertemplate": f"{name}<br>t = {float(traj.t[row]):.1f} s, "
                                f"mode {traj.mode[row]}<extra></extra>"}
    common = {"type": kind, "showlegend": False}
    beams = {**common, "mode": "lines", **_empty(dim), "name": _NAMES["beams"],
             "legendgroup": "beams", "line": {"color": colour, "width": 2},
             "opacity": 0.6, "hoverinfo": "skip"}
    det = {**common, "mode": "markers", **_empty(dim), "name": _NAMES["detections"],
           "legendgroup": "detections", "hoverinfo": "skip",
           "marker": {"size": 4 if dim == 3 else 7, "color": _DETECTION, "symbol": "x"}}
    stored = {**common, "mode": "markers", **_empty(dim), "name": _NAMES["stored"],
              "legendgroup": "stored", "hoverinfo": "skip",
              "marker": {"size": 4 if dim == 3 else 8, "color": _STORED,
                         "symbol": "diamond-open",
                         "line": {"width": 2, "color": _STORED}}}
    direction = {**common, "mode": "lines+markers", **_empty(dim),
                 "name": _NAMES["direction"], "legendgroup": "direction",
                 "hoverinfo": "skip", "line": {"color": "#111111", "width": 6},
                 "marker": {"size": [0, 5 if dim == 3 else 9], "color": "#111111",
                            "symbol": "diamond" if dim == 3 else "triangle-up"}}
    if step >= 0:
        ends = rec.beam_ends[step]
        ends = ends[_every(ends.shape[0], budget.rays)]
        beams.update(_xyz(_segments(rec.origin[step][None, :], ends), dim))
        D = rec.detections[step]
        det.update(_xyz(D[_every(D.shape[0], budget.points)], dim))
        if rec.stored is not None:
            S = rec.stored[step]
            stored.update(_xyz(S[_every(S.shape[0], budget.points)], dim))
        tip = pos + arrow * rec.direction[step]
        direction.update(_xyz(np.vstack([pos, tip]), dim))
        if dim == 2:  # the triangle marker points along the direction
            d = rec.direction[step]
            direction["marker"]["angle"] = [0.0, float(90.0 - np.degrees(np.arctan2(d[1], d[0])))]
    return [vehicle, beams, det, stored, direction]


def legend_proxies(dim: int, at: np.ndarray) -> list[dict[str, Any]]:
    """One static legend entry per moving element (beams, detections, stored
    coordinates, commanded direction): a plotly trace without data has no legend entry,
    so each element's entry is a point-sized trace at ``at`` (D,) in its legend group
    (clicking it shows or hides the element of every run)."""
    kind = "scatter3d" if dim == 3 else "scatter"
    xyz = {a: [float(at[i])] for i, a in enumerate("xyz"[:dim])}
    marker = {"beams": {"color": "#7f7f7f", "symbol": "circle"},
              "detections": {"color": _DETECTION, "symbol": "x"},
              "stored": {"color": _STORED, "symbol": "diamond-open"},
              "direction": {"color": "#111111", "symbol": "diamond"}}
    return [{"type": kind, "mode": "lines+markers" if key in ("beams", "direction")
             else "markers", **xyz, "name": _NAMES[key], "legendgroup": key,
             "line": {"color": marker[key]["color"], "width": 2 if key == "beams" else 6},
             "marker": {**marker[key], "size": 0.1}, "hoverinfo": "skip"}
            for key in ("beams", "detections", "stored", "direction")]
