"""Obstacles drawn as their true shapes: top views (x-y) and side views (x-z).

- 2D worlds and 3D top views: circles, polygons, box/obox rectangles, cylinder and
  sphere circles, prism polygons (the footprint of each solid).
- 3D side views: each solid's profile projected on the x-z plane (box, obox, cylinder
  and prism as rectangles over their x extent and z range, spheres as circles), and the
  seabed (a :class:`~apfnav.sim.world.Heightfield`) as a filled area below its height
  along the start-goal line.

Also the axis limits of a view: the region of the path, start and goal, widened by a
margin, with obstacles that reach beyond it simply running off the edge (a 120 m ridge or
a 300 m seabed grid never shrinks the interesting part of the figure).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from apfnav.plots import style
from apfnav.sim import world as geometry

__all__ = ["draw_top", "draw_side", "view_limits", "track_line", "seabed_profile",
           "obox_corners"]


def _patch_kwargs(**over: Any) -> dict[str, Any]:
    kw = dict(style.OBSTACLE)
    kw.update(over)
    return kw


def obox_corners(ob: Any) -> np.ndarray:
    """The four corners (4, 2) of an :class:`~apfnav.sim.world.OBox`'s footprint, in
    order around it."""
    hx, hy = ob.size[0] / 2.0, ob.size[1] / 2.0
    c, s = math.cos(ob.yaw), math.sin(ob.yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    R = np.array([[c, -s], [s, c]])
    return ob.center[:2] + local @ R.T


def draw_top(ax: Any, world: Any, *, colorbar: Any = True, **over: Any) -> int:
    """Draw every obstacle's footprint (x-y) on ``ax``; returns how many were drawn.

    Heightfields (a seabed) have no footprint: a seabed that is not flat is drawn as
    shaded height bands, a flat one not at all. ``colorbar``: True for a colour bar of
    the seabed height beside ``ax``, a list of axes to place it beside all of them (so
    that stacked views stay aligned), False for none.
    ``over`` overrides the patch style.
    """
    from matplotlib import patches

    n = 0
    for ob in world:
        kw = _patch_kwargs(**over)
        if isinstance(ob, geometry.Circle | geometry.Sphere):
            p = patches.Circle(tuple(ob.center[:2]), ob.radius, **kw)
        elif isinstance(ob, geometry.Point):
            p = patches.Circle(tuple(ob.position[:2]), ob.radius, **kw)
        elif isinstance(ob, geometry.Cylinder):
            p = patches.Circle(tuple(ob.center), ob.radius, **kw)
        elif isinstance(ob, geometry.Polygon | geometry.Prism):
            p = patches.Polygon(np.asarray(ob.vertices), closed=True, **kw)
        elif isinstance(ob, geometry.Box):
            lo, hi = ob.min_corner, ob.max_corner
            p = patches.Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], **kw)
        elif isinstance(ob, geometry.OBox):
            p = patches.Polygon(obox_corners(ob), closed=True, **kw)
        elif isinstance(ob, geometry.Heightfield):
            _draw_seabed_contours(ax, ob, colorbar)
            continue
        else:  # pragma: no cover - every obstacle family is handled above
            continue
        ax.add_patch(p)
        n += 1
    return n


def _draw_seabed_contours(ax: Any, hf: Any, colorbar: Any) -> None:
    """A non-flat seabed in a top view: shaded height bands (transparent at the lowest
    level) with thin contour lines over the current axis limits, and a colour bar."""
    from matplotlib.colors import LinearSegmentedColormap, to_rgba

    H = np.asarray(hf.heights)
    lo, hi = float(H.min()), float(H.max())
    if hi - lo < 0.5:
        return
    # sample h over the view (beyond the grid the edge heights extend, as in the model)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    xs, ys = np.linspace(x0, x1, 240), np.linspace(y0, y1, 160)
    X, Y = np.meshgrid(xs, ys)
    Hv = hf.height(np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    dark = to_rgba(style.SEABED["edgecolor"])
    cmap = LinearSegmentedColormap.from_list(
        "seabed", [(1.0, 1.0, 1.0, 0.0), to_rgba(style.SEABED["facecolor"], 0.8),
                   (*dark[:3], 0.8)])
    from matplotlib.ticker import MaxNLocator

    levels = MaxNLocator(7).tick_values(lo, hi)
    levels = np.unique(np.clip(levels, lo, hi))
    bands = ax.contourf(xs, ys, Hv, levels=levels, cmap=cmap, zorder=0.5)
    ax.contour(xs, ys, Hv, levels=levels[1:], colors=[style.SEABED["edgecolor"]],
               linewidths=0.5, linestyles="solid", alpha=0.8, zorder=0.6)
    if colorbar is not None and colorbar is not False:
        owners = ax if colorbar is True else list(colorbar)
        cb = ax.figure.colorbar(bands, ax=owners, shrink=0.7, pad=0.01)
        cb.set_label("seabed height z [m]")


def track_line(start: np.ndarray, goal: np.ndarray):
    """y(x) along the straight start-goal line (constant where the line is vertical in x)."""
    x0, x1 = float(start[0]), float(goal[0])
    y0, y1 = float(start[1]), float(goal[1])
    if abs(x1 - x0) < 1e-9:
        return lambda x: np.full_like(np.asarray(x, dtype=float), y0)
    slope = (y1 - y0) / (x1 - x0)
    return lambda x: y0 + slope * (np.asarray(x, dtype=float) - x0)


def seabed_profile(hf: Any, xs: np.ndarray, y_of_x) -> np.ndarray:
    """Seabed height z (m) at ``xs`` along the line y = ``y_of_x(x)``."""
    xs = np.asarray(xs, dtype=float)
    return hf.height(np.column_stack([xs, y_of_x(xs)]))


def draw_side(ax: Any, world: Any, xlim: tuple[float, float], zlim: tuple[float, float],
              start: np.ndarray, goal: np.ndarray) -> dict[str, bool]:
    """Draw the x-z profile of every 3D obstacle and the seabed on ``ax``.

    The sea surface (z = 0) is a line when it is in view. Returns which kinds were drawn
    (``{"obstacle": bool, "seabed": bool, "surface": bool}``) for legends.
    """
    from matplotlib import patches

    drawn = {"obstacle": False, "seabed": False, "surface": False}
    y_of_x = track_line(start, goal)
    if zlim[0] < 0.0 <= zlim[1]:
        ax.axhline(0.0, color=style.SURFACE, linewidth=1.2, linestyle="-", zorder=1)
        drawn["surface"] = True
    for ob in world:
        kw = _patch_kwargs()
        if isinstance(ob, geometry.Sphere):
            p = patches.Circle((ob.center[0], ob.center[2]), ob.radius, **kw)
        elif isinstance(ob, geometry.Point):
            p = patches.Circle((ob.position[0], ob.position[-1]), ob.radius, **kw)
        elif isinstance(ob, geometry.Box | geometry.OBox | geometry.Cylinder | geometry.Prism):
            lo, hi = ob.bounds()  # exact x extent and z range of each of these solids
            p = patches.Rectangle((lo[0], lo[2]), hi[0] - lo[0], hi[2] - lo[2], **kw)
        elif isinstance(ob, geometry.Heightfield):
            xs = np.linspace(xlim[0], xlim[1], 400)
            h = seabed_profile(ob, xs, y_of_x)
            ax.fill_between(xs, h, min(zlim[0], float(h.min())) - 1.0,
                            color=style.SEABED["facecolor"], alpha=style.SEABED["alpha"],
                            linewidth=0, zorder=1)
            ax.plot(xs, h, color=style.SEABED["edgecolor"],
                    linewidth=style.SEABED["linewidth"], zorder=1)
            drawn["seabed"] = True
            continue
        else:  # pragma: no cover
            continue
        ax.add_patch(p)
        drawn["obstacle"] = True
    return drawn


def view_limits(points: Sequence[np.ndarray], world: Any, axes: tuple[int, int],
                *, margin: float = 0.06, reach: float = 0.3, min_extent: float = 0.0,
                grow_up: bool = False, ceiling: float | None = None,
                ) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits for the view of coordinates ``axes`` (e.g. (0, 1) top, (0, 2) side).

    The box of ``points`` (paths, start, goal) grows to include the obstacles' bounding
    boxes, but never by more than ``reach`` times its largest size on each side (the
    seabed's height range always counts in a side view); then each axis gets a ``margin``
    (a fraction of its own size, at least 1 m). An axis shorter than ``min_extent`` (m)
    is widened, about its centre, or only upwards with ``grow_up`` (a side view keeps the
    seabed at the bottom). ``ceiling`` caps the upper limit of the second axis (the sea
    surface, z = 0, in a side view) unless a point lies above it.
    """
    ax = list(axes)
    P = np.concatenate([np.asarray(p, dtype=float).reshape(-1, np.shape(p)[-1])
                        for p in points])
    P = P[np.all(np.isfinite(P), axis=1)][:, ax]
    lo, hi = P.min(axis=0), P.max(axis=0)
    top_point = float(hi[1])
    size = max(float(np.max(hi - lo)), 1.0)
    lo_cap, hi_cap = lo - reach * size, hi + reach * size
    for ob in world:
        b_lo, b_hi = ob.bounds()
        if isinstance(ob, geometry.Heightfield):
            if ax[1] == 2:  # side view: the seabed's height range
                lo[1] = min(lo[1], b_lo[2])
            continue
        lo = np.minimum(lo, np.maximum(b_lo[ax], lo_cap))
        hi = np.maximum(hi, np.minimum(b_hi[ax], hi_cap))
    pad = margin * np.maximum(hi - lo, 1.0 / margin)
    lo, hi = lo - pad, hi + pad
    for k in range(2):
        if hi[k] - lo[k] < min_extent:
            if grow_up and k == 1:
                hi[k] = lo[k] + min_extent
            else:
                mid = 0.5 * (lo[k] + hi[k])
                lo[k], hi[k] = mid - min_extent / 2.0, mid + min_extent / 2.0
    if ceiling is not None and top_point <= ceiling:
        hi[1] = min(hi[1], ceiling + pad[1])
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))
