"""A perspective 3D view of 3D runs: paths over translucent obstacles and the seabed.

A complement to the top and side views of :mod:`apfnav.plots.paths` (those are the ones
to read distances from): every solid is drawn as its true surface (boxes, rotated boxes
and prisms as polygon faces, cylinders and spheres as meshes, the seabed as a surface
over the view), clipped to the region of the paths.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from apfnav.plots import style
from apfnav.plots.shapes import obox_corners, view_limits
from apfnav.sim import world as geometry

__all__ = ["plot_paths_3d"]

_FACE = {"facecolor": style.OBSTACLE["facecolor"], "edgecolor": style.OBSTACLE["edgecolor"],
         "alpha": 0.25, "linewidth": 0.4}


def _prism_faces(xy: np.ndarray, z0: float, z1: float) -> list[np.ndarray]:
    n = xy.shape[0]
    bottom = np.column_stack([xy, np.full(n, z0)])
    top = np.column_stack([xy, np.full(n, z1)])
    faces = [bottom, top]
    for k in range(n):
        j = (k + 1) % n
        faces.append(np.array([bottom[k], bottom[j], top[j], top[k]]))
    return faces


def _draw_obstacles(ax: Any, world: Any, lim: list[tuple[float, float]]) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    u = np.linspace(0.0, 2.0 * np.pi, 40)
    for ob in world:
        if isinstance(ob, geometry.Box):
            lo, hi = ob.min_corner, ob.max_corner
            xy = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
            faces = _prism_faces(xy, lo[2], hi[2])
        elif isinstance(ob, geometry.OBox):
            hz = ob.size[2] / 2.0
            faces = _prism_faces(obox_corners(ob), ob.center[2] - hz, ob.center[2] + hz)
        elif isinstance(ob, geometry.Prism):
            faces = _prism_faces(np.asarray(ob.vertices), ob.z_min, ob.z_max)
        elif isinstance(ob, geometry.Cylinder):
            zz = np.array([ob.z_min, ob.z_max])
            U, Z = np.meshgrid(u, zz)
            ax.plot_surface(ob.center[0] + ob.radius * np.cos(U),
                            ob.center[1] + ob.radius * np.sin(U), Z,
                            color=_FACE["facecolor"], alpha=_FACE["alpha"], linewidth=0)
            continue
        elif isinstance(ob, geometry.Sphere | geometry.Point):
            c = ob.center if isinstance(ob, geometry.Sphere) else ob.position
            v = np.linspace(0.0, np.pi, 20)
            U, V = np.meshgrid(u, v)
            ax.plot_surface(c[0] + ob.radius * np.cos(U) * np.sin(V),
                            c[1] + ob.radius * np.sin(U) * np.sin(V),
                            c[2] + ob.radius * np.cos(V),
                            color=_FACE["facecolor"], alpha=_FACE["alpha"], linewidth=0)
            continue
        elif isinstance(ob, geometry.Heightfield):
            # the grid's own nodes inside the view (h is bilinear between them), plus
            # the view's edges, so ridges are not smoothed away
            nx, ny = ob.heights.shape
            gx = ob.origin[0] + ob.spacing * np.arange(nx)
            gy = ob.origin[1] + ob.spacing * np.arange(ny)
            xs = np.unique(np.concatenate([[lim[0][0], lim[0][1]],
                                           gx[(gx > lim[0][0]) & (gx < lim[0][1])]]))
            ys = np.unique(np.concatenate([[lim[1][0], lim[1][1]],
                                           gy[(gy > lim[1][0]) & (gy < lim[1][1])]]))
            X, Y = np.meshgrid(xs, ys)
            H = ob.height(np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
            ax.plot_surface(X, Y, H, color=style.SEABED["facecolor"], alpha=0.5,
                            linewidth=0, rstride=1, cstride=1, zorder=0)
            continue
        else:  # pragma: no cover
            continue
        ax.add_collection3d(Poly3DCollection(faces, **_FACE))


def plot_paths_3d(results: Sequence[Any], path: Any = None, *, title: str | None = None,
                  width: float = 9.0, dpi: float = 150, elev: float = 25.0,
                  azim: float = -60.0):
    """Perspective view of one or more runs of one 3D scenario.

    Args:
        results: :class:`~apfnav.sim.simulate.SimResult` objects of one 3D scenario.
        path: save the figure there (written atomically) if given.
        title: figure title.
        width: figure width, inches.
        dpi: resolution of the saved file.
        elev, azim: viewing angles, degrees.

    Returns:
        the :class:`matplotlib.figure.Figure`.
    """
    from matplotlib.lines import Line2D

    results = list(results)
    if not results:
        raise ValueError("results: expected at least one SimResult, got none")
    sc = results[0].scenario
    if sc.dimension != 3:
        raise ValueError(f"results: a 3D view needs a 3D scenario, got {sc.dimension}D")
    if len({r.scenario.name for r in results}) > 1:
        raise ValueError("results: expected runs of one scenario")
    world = results[0].world
    pts = [r.trajectory.position for r in results]
    pts += [sc.start_position[None, :], sc.goal_position[None, :]]
    xl, yl = view_limits(pts, world, (0, 1), reach=0.15)
    xr = xl[1] - xl[0]
    xl, yl = view_limits(pts, world, (0, 1), reach=0.15, min_extent=0.35 * xr)
    _, zl = view_limits(pts, world, (0, 2), grow_up=True, ceiling=0.0,
                        min_extent=0.15 * xr)
    lim = [xl, yl, zl]
    fig = style.new_figure((width, 0.6 * width))
    # paths, start and goal always in front of the translucent surfaces (mplot3d's own
    # depth sorting misplaces lines against large surfaces)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    handles = []
    for k, r in enumerate(results):
        P = r.trajectory.position
        colour = style.color(r.controller, k)
        ax.plot(P[:, 0], P[:, 1], P[:, 2], color=colour, linewidth=2.0, zorder=10)
        handles.append(Line2D([], [], color=colour, linewidth=2,
                              label=style.label(r.controller)))
    s, g = sc.start_position, sc.goal_position
    ax.scatter(*s, color="white", edgecolor="black", s=50, depthshade=False, zorder=11)
    ax.scatter(*g, color=style.GOAL, edgecolor="black", marker="*", s=160, depthshade=False,
               zorder=11)
    handles += [Line2D([], [], marker="o", linestyle="none", color="black",
                       markerfacecolor="white", label="start"),
                Line2D([], [], marker="*", linestyle="none", markersize=12,
                       color=style.GOAL, markeredgecolor="black", label="goal")]
    _draw_obstacles(ax, world, lim)
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_zlim(*zl)
    spans = [b - a for a, b in lim]
    ax.set_box_aspect(tuple(spans))  # equal scale on the three axes
    from matplotlib.ticker import MaxNLocator

    ax.view_init(elev=elev, azim=azim)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    # the labels sit beyond the tick labels (mplot3d's default pad puts a long axis's
    # label on its middle tick)
    ax.set_xlabel("x [m]", labelpad=30)
    ax.set_ylabel("y [m]", labelpad=10)
    ax.set_zlabel("z [m]", labelpad=8)
    ax.set_title(title or f"{sc.name}: 3D view", fontsize=11)
    ax.legend(handles=handles, loc="upper left", fontsize=8)
    return style.finish(fig, path, dpi)
