"""The world of a run as plotly traces, for the browser view (:mod:`apfnav.plots.html`).

3D worlds (world frame, z up, metres): every solid (box, oriented box, prism, cylinder,
sphere) as its true surface, all in one translucent ``Mesh3d``; the seabed (a
:class:`~apfnav.sim.world.Heightfield`) as a ``Surface`` over the view; small points as
markers. 2D worlds: circles and polygons as filled outlines in one ``Scatter``.
Functions return plain trace dictionaries (no plotly import here).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from apfnav.plots import style
from apfnav.plots.shapes import obox_corners
from apfnav.sim import world as geometry

__all__ = ["triangulate", "prism_mesh", "sphere_mesh", "world_traces_3d", "world_traces_2d"]

_MESH_COLOUR = style.OBSTACLE["facecolor"]
_SEABED_SCALE = [[0.0, "#a8875a"], [1.0, style.SEABED["facecolor"]]]
_MAX_SURFACE_NODES = 160
"""Most seabed nodes along one axis of the view (a finer grid is subsampled)."""


def _area2(V: np.ndarray) -> float:
    """Twice the signed area of the polygon ``V`` (n, 2) (> 0 counter-clockwise)."""
    x, y = V[:, 0], V[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _inside(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    """Whether ``p`` lies in the counter-clockwise triangle ``a, b, c`` (edges included)."""
    def side(u: np.ndarray, v: np.ndarray) -> float:
        return float((v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]))

    return side(a, b) >= 0.0 and side(b, c) >= 0.0 and side(c, a) >= 0.0


def triangulate(V: Any) -> np.ndarray:
    """Triangles (n - 2, 3) of vertex indices covering the simple polygon ``V`` (n, 2),
    convex or not (ear clipping), each counter-clockwise."""
    V = np.asarray(V, dtype=float)
    idx = list(range(V.shape[0]))
    if _area2(V) < 0.0:
        idx.reverse()
    tris: list[tuple[int, int, int]] = []
    while len(idx) > 3:
        m = len(idx)
        for a in range(m):
            i0, i1, i2 = idx[a - 1], idx[a], idx[(a + 1) % m]
            p0, p1, p2 = V[i0], V[i1], V[i2]
            if (p1[0] - p0[0]) * (p2[1] - p1[1]) - (p1[1] - p0[1]) * (p2[0] - p1[0]) <= 0.0:
                continue  # a reflex (or flat) corner is no ear
            if any(_inside(V[j], p0, p1, p2) for j in idx if j not in (i0, i1, i2)):
                continue
            tris.append((i0, i1, i2))
            idx.pop(a)
            break
        else:  # degenerate (collinear) remainder: a fan closes it
            break
    tris += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    return np.array(tris, dtype=np.int64).reshape(-1, 3)


def prism_mesh(xy: Any, z0: float, z1: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (2n, 3) and triangles of the vertical prism over the polygon ``xy`` (n, 2)
    from height ``z0`` to ``z1`` (m): bottom, top and the side walls."""
    xy = np.asarray(xy, dtype=float)
    n = xy.shape[0]
    V = np.vstack([np.column_stack([xy, np.full(n, z0)]), np.column_stack([xy, np.full(n, z1)])])
    cap = triangulate(xy)
    k = np.arange(n)
    j = (k + 1) % n
    sides = np.vstack([np.column_stack([k, j, j + n]), np.column_stack([k, j + n, k + n])])
    return V, np.vstack([cap[:, ::-1], cap + n, sides])


def sphere_mesh(center: Any, radius: float, n_lat: int = 10, n_lon: int = 20
                ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a latitude-longitude sphere (m)."""
    c = np.asarray(center, dtype=float)
    lat = np.linspace(0.0, math.pi, n_lat + 1)
    lon = np.linspace(0.0, 2.0 * math.pi, n_lon, endpoint=False)
    LAT, LON = np.meshgrid(lat, lon, indexing="ij")
    V = c + radius * np.column_stack([(np.sin(LAT) * np.cos(LON)).ravel(),
                                      (np.sin(LAT) * np.sin(LON)).ravel(),
                                      np.cos(LAT).ravel()])
    i, j = np.meshgrid(np.arange(n_lat), np.arange(n_lon), indexing="ij")
    a = i * n_lon + j
    b = i * n_lon + (j + 1) % n_lon
    T = np.vstack([np.column_stack([a.ravel(), (a + n_lon).ravel(), (b + n_lon).ravel()]),
                   np.column_stack([a.ravel(), (b + n_lon).ravel(), b.ravel()])])
    return V, T


def _circle(center: Any, radius: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    c = np.asarray(center, dtype=float)[:2]
    return c + radius * np.column_stack([np.cos(a), np.sin(a)])


def _solid_mesh(ob: Any, coarse: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """The surface mesh of one 3D solid, or None (not a solid drawn as a mesh)."""
    if isinstance(ob, geometry.Box):
        lo, hi = ob.min_corner, ob.max_corner
        xy = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        return prism_mesh(xy, lo[2], hi[2])
    if isinstance(ob, geometry.OBox):
        hz = ob.size[2] / 2.0
        return prism_mesh(obox_corners(ob), ob.center[2] - hz, ob.center[2] + hz)
    if isinstance(ob, geometry.Prism):
        return prism_mesh(ob.vertices, ob.z_min, ob.z_max)
    if isinstance(ob, geometry.Cylinder):
        return prism_mesh(_circle(ob.center, ob.radius, 16 if coarse else 32), ob.z_min,
                          ob.z_max)
    if isinstance(ob, geometry.Sphere):
        return sphere_mesh(ob.center, ob.radius, *((6, 12) if coarse else (10, 20)))
    return None


def _seabed_surface(hf: Any, lim: list[tuple[float, float]]) -> dict[str, Any]:
    """The seabed over the view's x-y limits: its grid nodes there (subsampled to at most
    :data:`_MAX_SURFACE_NODES` a side) and the view's edges."""
    nx, ny = hf.heights.shape
    gx = hf.origin[0] + hf.spacing * np.arange(nx)
    gy = hf.origin[1] + hf.spacing * np.arange(ny)
    axes = []
    for g, (a, b) in ((gx, lim[0]), (gy, lim[1])):
        inner = g[(g > a) & (g < b)]
        if inner.size > _MAX_SURFACE_NODES:
            inner = inner[:: int(math.ceil(inner.size / _MAX_SURFACE_NODES))]
        axes.append(np.unique(np.concatenate([[a, b], inner])))
    xs, ys = axes
    X, Y = np.meshgrid(xs, ys)
    H = hf.height(np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    return {"type": "surface", "x": np.round(xs, 3), "y": np.round(ys, 3),
            "z": np.round(H, 3), "colorscale": _SEABED_SCALE, "showscale": False,
            "opacity": 0.85, "name": "seabed", "showlegend": True, "hoverinfo": "skip",
            "lighting": {"ambient": 0.7, "diffuse": 0.6}}


def world_traces_3d(world: Any, lim: list[tuple[float, float]]) -> list[dict[str, Any]]:
    """Traces of a 3D world inside the view ``lim`` ([(x0, x1), (y0, y1), (z0, z1)], m):
    one mesh of every solid, a surface per seabed, one marker trace of the points."""
    solids = [ob for ob in world if not isinstance(ob, geometry.Heightfield | geometry.Point)]
    coarse = len(solids) > 200
    verts, tris, n = [], [], 0
    traces: list[dict[str, Any]] = []
    for ob in solids:
        mesh = _solid_mesh(ob, coarse)
        if mesh is None:  # pragma: no cover - every 3D solid is handled
            continue
        V, T = mesh
        verts.append(V)
        tris.append(T + n)
        n += V.shape[0]
    if verts:
        V = np.round(np.vstack(verts), 3).astype(np.float32)
        T = np.vstack(tris).astype(np.int32)
        traces.append({"type": "mesh3d", "x": V[:, 0], "y": V[:, 1], "z": V[:, 2],
                       "i": T[:, 0], "j": T[:, 1], "k": T[:, 2], "color": _MESH_COLOUR,
                       "opacity": 0.45, "flatshading": True, "name": "obstacles",
                       "showlegend": True, "hoverinfo": "skip"})
    for ob in world:
        if isinstance(ob, geometry.Heightfield):
            traces.append(_seabed_surface(ob, lim))
    points = np.array([ob.position for ob in world if isinstance(ob, geometry.Point)],
                      dtype=float).reshape(-1, 3)
    if points.shape[0]:
        traces.append({"type": "scatter3d", "mode": "markers", "x": points[:, 0],
                       "y": points[:, 1], "z": points[:, 2], "name": "point obstacles",
                       "marker": {"size": 3, "color": style.OBSTACLE["edgecolor"]},
                       "hoverinfo": "skip"})
    return traces


def world_traces_2d(world: Any) -> list[dict[str, Any]]:
    """One filled outline trace of every obstacle of a 2D world (circles, points as
    discs, polygons), separated by gaps."""
    xs: list[float | None] = []
    ys: list[float | None] = []
    for ob in world:
        if isinstance(ob, geometry.Circle):
            ring = _circle(ob.center, ob.radius)
        elif isinstance(ob, geometry.Point):
            ring = _circle(ob.position, ob.radius, 16)
        elif isinstance(ob, geometry.Polygon):
            ring = np.asarray(ob.vertices, dtype=float)
        else:  # pragma: no cover - a 2D world holds only these
            continue
        ring = np.round(np.vstack([ring, ring[:1]]), 3)
        xs += [*ring[:, 0].tolist(), None]
        ys += [*ring[:, 1].tolist(), None]
    if not xs:
        return []
    return [{"type": "scatter", "mode": "lines", "x": xs, "y": ys, "fill": "toself",
             "fillcolor": "rgba(154,154,154,0.55)", "name": "obstacles",
             "line": {"color": style.OBSTACLE["edgecolor"], "width": 1},
             "hoverinfo": "skip"}]
