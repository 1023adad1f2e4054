"""World geometry: obstacles, signed distances and ray casting.

World frame: x, y horizontal, **z up**, metres. 3D obstacles take (N, 3) points, 2D
obstacles (N, 2) points. Every obstacle offers

- ``signed_distance(points) -> (N,)``: distance to the surface, negative inside, metres;
- ``raycast(origins, directions, max_range) -> (R,)``: distance along each ray to the
  first surface point in ``[0, max_range]``, ``np.inf`` where there is none, ``0.0``
  where the origin is inside (or on) the solid;
- ``bounds() -> (lo, hi)``: axis-aligned bounding box, metres.

Single points ``(D,)`` and single rays are accepted and treated as a batch of one (the
result then has shape ``(1,)``). Ray directions are normalised internally; one origin
``(D,)`` may be shared by many directions. ``max_range`` must be finite and ``>= 0``.

Implementation: every obstacle family has a vectorised *kernel* that works on the
stacked parameters of many obstacles at once, so :class:`World` evaluates each family
in one pass (a few dozen numpy calls in total) instead of one pass per obstacle.
Signed distances are exact for every primitive; :class:`Heightfield` uses a
conservative (never too large) approximation, see its docstring.

With numba installed (the ``fast`` extra) and ``APFNAV_JIT`` not ``0``, ``raycast`` of a
world or an obstacle runs the compiled kernel of :mod:`apfnav.sim.jit_raycast` instead
(all rays against all obstacles in one call, the world packed into flat arrays on its first
cast); its ranges are these kernels' bit for bit, and the numpy kernels stay the
reference and the fallback.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from apfnav.errors import ConfigError, InputError
from apfnav.sim import jit_raycast
from apfnav.sim.checks import finite_number

__all__ = [
    "Obstacle",
    "Sphere",
    "Box",
    "OBox",
    "Cylinder",
    "Prism",
    "Heightfield",
    "Point",
    "Circle",
    "Polygon",
    "World",
]

_TINY = 1e-30  # stands in for a zero ray-direction component in slab tests
_CHUNK = 1 << 20  # max (points x edges) elements evaluated at once for polygons
_RHO_FACTORS = 0.5 ** np.arange(6)  # heightfield SDF: horizontal radii |g| / 2^k tried
_MARCH_BLOCK = 64  # heightfield ray marching: samples per vectorised block
_REFINE_SPLIT = 17  # heightfield ray refinement: interior points per bisection pass
_REFINE_TOL = 1e-4  # heightfield ray refinement: final bracket width, m


# --------------------------------------------------------------------------- validation


def _config_vector(owner: str, name: str, value: Any, size: int | None = None) -> np.ndarray:
    """A read-only finite float vector, or ConfigError naming ``owner.name``."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(
            f"{owner}.{name}: expected a vector of finite numbers, got {value!r}"
        ) from None
    expected = f"({size},)" if size is not None else "(2,) or (3,)"
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        raise ConfigError(f"{owner}.{name}: expected shape {expected}, got {arr.shape}")
    if size is None and arr.shape[0] not in (2, 3):
        raise ConfigError(f"{owner}.{name}: expected shape {expected}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{owner}.{name}: expected finite values, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _config_z_range(owner: str, z_min: Any, z_max: Any) -> tuple[float, float]:
    lo = finite_number(z_min, "z_min", owner=owner)
    hi = finite_number(z_max, "z_max", owner=owner)
    if not lo < hi:
        raise ConfigError(f"{owner}.z_max: expected z_max > z_min = {lo}, got {hi}")
    return lo, hi


def _config_polygon(owner: str, name: str, value: Any) -> np.ndarray:
    """A read-only (K, 2) simple polygon; a repeated closing vertex is dropped."""
    try:
        V = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(
            f"{owner}.{name}: expected (K, 2) finite numbers, got {value!r}"
        ) from None
    if V.ndim != 2 or V.shape[1] != 2:
        raise ConfigError(f"{owner}.{name}: expected shape (K, 2), got {V.shape}")
    if not np.all(np.isfinite(V)):
        raise ConfigError(f"{owner}.{name}: expected finite values")
    if V.shape[0] > 3 and np.array_equal(V[0], V[-1]):
        V = V[:-1]
    K = V.shape[0]
    if K < 3:
        raise ConfigError(f"{owner}.{name}: expected at least 3 vertices, got {K}")
    E = np.roll(V, -1, axis=0) - V
    lengths = np.hypot(E[:, 0], E[:, 1])
    scale = float(np.max(np.abs(V - V.mean(axis=0)))) or 1.0
    if np.any(lengths <= 1e-12 * scale):
        i = int(np.argmax(lengths <= 1e-12 * scale))
        raise ConfigError(f"{owner}.{name}: vertices {i} and {(i + 1) % K} coincide")
    # Adjacent edges must not fold back onto each other.
    Ein, Eout = np.roll(E, 1, axis=0), E
    cross = Ein[:, 0] * Eout[:, 1] - Ein[:, 1] * Eout[:, 0]
    dot = np.sum(Ein * Eout, axis=1)
    fold = (np.abs(cross) <= 1e-12 * np.roll(lengths, 1) * lengths) & (dot < 0)
    if np.any(fold):
        raise ConfigError(
            f"{owner}.{name}: expected a simple polygon, the edges fold back at vertex "
            f"{int(np.argmax(fold))}"
        )
    # Non-adjacent edges must not touch (orientation tests, all pairs at once).
    A, B = V, V + E

    def orient(P, Q, R):  # sign of cross(Q - P, R - P), broadcast over (K, K)
        return np.sign(
            (Q[..., 0] - P[..., 0]) * (R[..., 1] - P[..., 1])
            - (Q[..., 1] - P[..., 1]) * (R[..., 0] - P[..., 0])
        )

    a, b = A[:, None, :], B[:, None, :]
    c, d = A[None, :, :], B[None, :, :]
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)

    def on_seg(P, Q, R, o):  # R collinear with and within segment PQ
        return (
            (o == 0)
            & (np.minimum(P[..., 0], Q[..., 0]) <= R[..., 0])
            & (R[..., 0] <= np.maximum(P[..., 0], Q[..., 0]))
            & (np.minimum(P[..., 1], Q[..., 1]) <= R[..., 1])
            & (R[..., 1] <= np.maximum(P[..., 1], Q[..., 1]))
        )

    touch = on_seg(a, b, c, o1) | on_seg(a, b, d, o2) | on_seg(c, d, a, o3) | on_seg(c, d, b, o4)
    idx = np.arange(K)
    gap = np.abs(idx[:, None] - idx[None, :])
    non_adjacent = (gap > 1) & (gap < K - 1)
    bad = (proper | touch) & non_adjacent
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        raise ConfigError(
            f"{owner}.{name}: expected a simple polygon, edges {int(i)} and {int(j)} intersect"
        )
    area2 = float(np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1]))
    if abs(area2) <= 1e-12 * scale * scale:
        raise ConfigError(f"{owner}.{name}: expected a polygon with non-zero area")
    V = np.ascontiguousarray(V)
    V.setflags(write=False)
    return V


# --------------------------------------------------------------------------- inputs


def _as_points(points: Any, dim: int) -> np.ndarray:
    """(N, dim) float array from (N, dim) or (dim,) input, or InputError."""
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != dim:
        raise InputError(f"points: expected shape (N, {dim}) or ({dim},), got {np.shape(points)}")
    return p


def _as_rays(origins: Any, directions: Any, max_range: Any, dim: int):
    """Validated (origins (R, dim), unit directions (R, dim), max_range float)."""
    d = np.asarray(directions, dtype=float)
    if d.ndim == 1:
        d = d[None, :]
    if d.ndim != 2 or d.shape[1] != dim:
        raise InputError(
            f"directions: expected shape (R, {dim}) or ({dim},), got {np.shape(directions)}"
        )
    n = np.sqrt(np.sum(d * d, axis=1))
    if not np.all((n > 0.0) & np.isfinite(n)):
        raise InputError("directions: expected finite non-zero vectors")
    d = d / n[:, None]
    o = np.asarray(origins, dtype=float)
    if o.ndim == 1:
        o = o[None, :]
    if o.ndim != 2 or o.shape[1] != dim or o.shape[0] not in (1, d.shape[0]):
        raise InputError(
            f"origins: expected shape ({d.shape[0]}, {dim}), (1, {dim}) or ({dim},), "
            f"got {np.shape(origins)}"
        )
    try:
        r = float(max_range)
    except (TypeError, ValueError):
        raise InputError(f"max_range: expected a finite number >= 0, got {max_range!r}") from None
    if not (math.isfinite(r) and r >= 0.0):
        raise InputError(f"max_range: expected a finite number >= 0, got {max_range!r}")
    return o, d, r


# --------------------------------------------------------------------------- helpers


def _rays_unchecked(origins: Any, directions: Any, max_range: Any, dim: int):
    """(origins (R|1, dim), raw directions (R, dim), max_range) as C-contiguous writable
    float64 arrays for the compiled cast (which normalises the directions), or None when
    anything is off (then :func:`_as_rays` names the problem)."""
    if type(max_range) is not float:
        try:
            max_range = float(max_range)
        except (TypeError, ValueError):
            return None
    if not (max_range >= 0.0 and max_range < math.inf):
        return None
    try:
        d = np.asarray(directions, dtype=float)
        o = np.asarray(origins, dtype=float)
    except (TypeError, ValueError):
        return None
    if d.ndim == 1:
        d = d[None, :]
    if o.ndim == 1:
        o = o[None, :]
    if d.ndim != 2 or d.shape[1] != dim or d.shape[0] == 0:
        return None
    if o.ndim != 2 or o.shape[1] != dim or o.shape[0] not in (1, d.shape[0]):
        return None
    return _c_writable(o), _c_writable(d), max_range


def _jit_pack_or_false(obstacles: Sequence[Any], dim: int) -> tuple | bool:
    """The compiled kernels' packed arrays of ``obstacles`` (compiling the kernels on the
    first world), or False when one is of a kind they do not know."""
    for ob in obstacles:
        known = (ob._ray_kernel is _ConvexRayKernel and ob.__dict__.get("_piece_list")
                 is not None) or (isinstance(ob, Heightfield)
                                  and ob._ray_kernel is _HeightfieldKernel)
        if not known:
            return False
    packed = jit_raycast.pack(obstacles, dim)
    jit_raycast.warm_up()
    return packed


def _c_writable(a: np.ndarray) -> np.ndarray:
    """``a`` itself if C-contiguous and writable, else a copy (the one array type the
    compiled kernels are compiled for)."""
    if a.flags.c_contiguous and a.flags.writeable:
        return a
    return np.array(a, order="C")


def _finish(tnear: np.ndarray, tfar: np.ndarray, max_range: float) -> np.ndarray:
    """First hit of rays with convex intervals [tnear, tfar]: t, or inf if none in range.

    NaN bounds (a missed quadric) compare False and give inf.
    """
    t = np.maximum(tnear, 0.0)
    hit = (tnear <= tfar) & (tfar >= 0.0) & (t <= max_range)
    return np.where(hit, t, np.inf)


def _combine_extrusion(d2: np.ndarray, dz: np.ndarray) -> np.ndarray:
    """Exact SDF of (2D shape with SDF d2) x (z slab with SDF dz)."""
    outside = np.hypot(np.maximum(d2, 0.0), np.maximum(dz, 0.0))
    return outside + np.minimum(np.maximum(d2, dz), 0.0)


def _cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _convex_pieces(V: np.ndarray) -> list[np.ndarray]:
    """Counter-clockwise convex polygons whose union is the simple polygon V (K, 2).

    The polygon itself if it is convex, otherwise the triangles of an ear clipping.
    """
    area2 = float(np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1]))
    if area2 < 0.0:
        V = V[::-1]
    scale = float(np.max(np.abs(V - V.mean(axis=0))))
    eps = 1e-12 * scale * scale
    idx = list(range(V.shape[0]))

    def turn(k: int) -> float:
        n = len(idx)
        a, b, c = V[idx[k - 1]], V[idx[k]], V[idx[(k + 1) % n]]
        return _cross2(b - a, c - b)

    # Straight-angle vertices change nothing: drop them.
    k = 0
    while k < len(idx) and len(idx) > 3:
        if abs(turn(k)) <= eps:
            del idx[k]
        else:
            k += 1
    if all(turn(k) > 0.0 for k in range(len(idx))):
        return [np.ascontiguousarray(V[idx])]
    pieces = []
    while len(idx) > 3:
        n = len(idx)
        for k in range(n):
            cr = turn(k)
            if abs(cr) <= eps:  # became straight after an earlier clip
                del idx[k]
                break
            if cr < 0.0:
                continue
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % n]
            others = V[[j for j in idx if j not in (i0, i1, i2)]]
            a, b, c = V[i0], V[i1], V[i2]
            # Closed point-in-triangle test of every other remaining vertex.
            s1 = (b[0] - a[0]) * (others[:, 1] - a[1]) - (b[1] - a[1]) * (others[:, 0] - a[0])
            s2 = (c[0] - b[0]) * (others[:, 1] - b[1]) - (c[1] - b[1]) * (others[:, 0] - b[0])
            s3 = (a[0] - c[0]) * (others[:, 1] - c[1]) - (a[1] - c[1]) * (others[:, 0] - c[0])
            if np.any((s1 >= -eps) & (s2 >= -eps) & (s3 >= -eps)):
                continue
            pieces.append(np.array([a, b, c]))
            del idx[k]
            break
        else:  # pragma: no cover - only for numerically degenerate input
            raise ConfigError("vertices: could not triangulate the polygon (nearly degenerate)")
    last = V[idx]
    if abs(_cross2(last[1] - last[0], last[2] - last[1])) > eps:
        pieces.append(np.ascontiguousarray(last))
    return pieces


def _polygon_planes(P: np.ndarray, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Outward edge normals (K, dim) and offsets (K,) of a CCW convex polygon P (K, 2)."""
    E = np.roll(P, -1, axis=0) - P
    N = np.zeros((P.shape[0], dim))
    N[:, 0], N[:, 1] = E[:, 1], -E[:, 0]
    return N, np.sum(N[:, :2] * P, axis=1)


# --------------------------------------------------------------------------- kernels
# A kernel works on the stacked parameters of n obstacles of one family:
#   stack(obstacles) -> params
#   sdf(params, points (N, D)) -> (N, n)                                  (sdf kernels)
#   raycast(params, origins (R|1, D), unit directions (R, D), max_range) -> (R, n)
#                                                                          (ray kernels)


class _ConvexRayKernel:
    """Ray casting for every primitive as a union of convex pieces.

    A piece is an intersection of half-spaces n . x <= c (any dimension), optionally
    also intersected with a quadric |M * (x - C)|^2 <= r^2 (M a 0/1 axis mask: a ball
    for M = 1, a vertical infinite cylinder for M = (1, 1, 0)). Boxes are 6 planes,
    prisms and polygons are convex pieces (ear-clipping triangles if not convex) with
    caps, cylinders are a quadric with two cap planes, spheres/circles a quadric with an
    always-true plane. Each ray's entry/exit parameters are the max/min over the planes
    of a piece (slab method generalised), so one pass covers every primitive.
    """

    @staticmethod
    def stack(obs: Sequence[Any]):
        # Polytopes first, then quadric pieces (at most one piece per quadric obstacle).
        order = [i for i, ob in enumerate(obs) if ob._pieces()[0][2] is None]
        order += [i for i, ob in enumerate(obs) if ob._pieces()[0][2] is not None]
        normals, offsets, pstarts, ostarts, quads = [], [], [], [], []
        f = 0
        for i in order:
            ostarts.append(len(pstarts))
            for N, c, quad in obs[i]._pieces():
                pstarts.append(f)
                normals.append(N)
                offsets.append(c)
                f += N.shape[0]
                if quad is not None:
                    quads.append(quad)
        NT = np.ascontiguousarray(np.concatenate(normals).T)  # (D, F)
        Q = len(quads)
        params = {
            "NT": NT,
            "off": np.concatenate(offsets),
            "pstarts": np.array(pstarts, dtype=np.intp),
            "ostarts": np.array(ostarts, dtype=np.intp) if len(pstarts) > len(obs) else None,
            "Q": Q,
            "inverse": None if order == list(range(len(obs))) else np.argsort(order),
        }
        if Q:
            params["C"] = np.array([q[0] for q in quads])  # (Q, D)
            params["M"] = np.array([q[1] for q in quads])  # (Q, D)
            params["MT"] = np.ascontiguousarray(params["M"].T)
            params["r2"] = np.array([q[2] ** 2 for q in quads])
        return params

    @staticmethod
    def raycast(P: dict, o: np.ndarray, d: np.ndarray, max_range: float) -> np.ndarray:
        nd = d @ P["NT"]  # (R, F)
        nd = np.where(nd == 0.0, _TINY, nd)  # parallel: inside the half-space or never
        t = (P["off"] - o @ P["NT"]) / nd
        enter = nd < 0.0
        tn = np.maximum.reduceat(np.where(enter, t, -np.inf), P["pstarts"], axis=1)
        tf = np.minimum.reduceat(np.where(enter, np.inf, t), P["pstarts"], axis=1)
        Q = P["Q"]
        if Q:
            m = o[:, None, :] - P["C"]  # (R|1, Q, D)
            mM = m * P["M"]
            a = (d * d) @ P["MT"] + 1e-300  # > 0 even for a vertical ray and a cylinder
            b = (mM @ d[:, :, None])[..., 0]  # (R, Q)
            c = (mM * m).sum(axis=-1) - P["r2"]
            with np.errstate(invalid="ignore"):
                sq = np.sqrt(b * b - a * c)  # NaN where the ray misses the quadric
            inv_a = 1.0 / a
            q = tn.shape[1] - Q
            tn[:, q:] = np.maximum(tn[:, q:], -(b + sq) * inv_a)
            tf[:, q:] = np.minimum(tf[:, q:], (sq - b) * inv_a)
        res = _finish(tn, tf, max_range)
        if P["ostarts"] is not None:
            res = np.minimum.reduceat(res, P["ostarts"], axis=1)
        if P["inverse"] is not None:
            res = res[:, P["inverse"]]
        return res


class _BallKernel:
    """Signed distance of spheres, circles and points (n-balls)."""

    @staticmethod
    def stack(obs: Sequence[Any]):
        if len(obs) == 1:  # one obstacle's own parameters: the same values, no copy
            return obs[0]._center[None, :], np.array([obs[0].radius])
        return np.stack([o._center for o in obs]), np.array([o.radius for o in obs])

    @staticmethod
    def sdf(params, p: np.ndarray) -> np.ndarray:
        C, r = params
        m = p[:, None, :] - C[None, :, :]
        return np.sqrt(np.sum(m * m, axis=-1)) - r


class _BoxKernel:
    """Signed distance of boxes rotated by yaw about z (axis-aligned boxes: yaw 0)."""

    @staticmethod
    def stack(obs: Sequence[Any]):
        C = np.stack([o._center for o in obs])
        H = np.stack([o._half for o in obs])
        cs = np.array([o._cos for o in obs])
        sn = np.array([o._sin for o in obs])
        return C, H, cs, sn

    @staticmethod
    def sdf(params, p: np.ndarray) -> np.ndarray:
        C, H, cs, sn = params
        m = p[:, None, :] - C[None, :, :]
        x, y = m[..., 0], m[..., 1]
        local = np.stack((cs * x + sn * y, cs * y - sn * x, m[..., 2]), axis=-1)
        q = np.abs(local) - H
        outside = np.sqrt(np.sum(np.maximum(q, 0.0) ** 2, axis=-1))
        return outside + np.minimum(np.max(q, axis=-1), 0.0)


class _CylinderKernel:
    """Signed distance of vertical capped cylinders."""

    @staticmethod
    def stack(obs: Sequence[Any]):
        C = np.stack([o.center for o in obs])
        r = np.array([o.radius for o in obs])
        zlo = np.array([o.z_min for o in obs])
        zhi = np.array([o.z_max for o in obs])
        return C[:, 0], C[:, 1], r, zlo, zhi

    @staticmethod
    def sdf(params, p: np.ndarray) -> np.ndarray:
        cx, cy, r, zlo, zhi = params
        d2 = np.hypot(p[:, 0:1] - cx, p[:, 1:2] - cy) - r
        z = p[:, 2:3]
        return _combine_extrusion(d2, np.maximum(zlo - z, z - zhi))


class _PolyKernel:
    """Exact signed distance of 2D simple polygons and of their vertical extrusions."""

    @staticmethod
    def stack(obs: Sequence[Any]):
        A = np.concatenate([o.vertices for o in obs])
        B = np.concatenate([np.roll(o.vertices, -1, axis=0) for o in obs])
        counts = np.array([o.vertices.shape[0] for o in obs])
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        Evec = B - A
        dy = Evec[:, 1]
        slope = np.where(dy != 0.0, Evec[:, 0] / np.where(dy != 0.0, dy, 1.0), 0.0)
        extruded = obs[0].dimension == 3
        return {
            "ax": A[:, 0],
            "ay": A[:, 1],
            "by": B[:, 1],
            "ex": Evec[:, 0],
            "ey": Evec[:, 1],
            "ee": np.sum(Evec * Evec, axis=1),
            "slope": slope,
            "starts": starts,
            "zlo": np.array([o.z_min for o in obs]) if extruded else None,
            "zhi": np.array([o.z_max for o in obs]) if extruded else None,
            "n": len(obs),
        }

    @staticmethod
    def _sdf2(P: dict, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Exact 2D SDF of points x, y (N, 1) to each polygon: (N, n)."""
        apx = x - P["ax"]
        apy = y - P["ay"]
        h = np.clip((apx * P["ex"] + apy * P["ey"]) / P["ee"], 0.0, 1.0)
        qx = apx - h * P["ex"]
        qy = apy - h * P["ey"]
        dist = np.sqrt(np.minimum.reduceat(qx * qx + qy * qy, P["starts"], axis=-1))
        # Point in polygon by crossing parity (half-open rule on y).
        cond = (P["ay"] > y) != (P["by"] > y)
        cross = (cond & (x < P["ax"] + (y - P["ay"]) * P["slope"])).astype(np.int32)
        inside = (np.add.reduceat(cross, P["starts"], axis=-1) & 1).astype(bool)
        return np.where(inside, -dist, dist)

    @staticmethod
    def sdf(params, p: np.ndarray) -> np.ndarray:
        P = params
        step = max(1, _CHUNK // P["ax"].shape[0])
        out = np.empty((p.shape[0], P["n"]))
        for k in range(0, p.shape[0], step):  # chunks of points: bounded memory
            q = p[k : k + step]
            d2 = _PolyKernel._sdf2(P, q[:, 0:1], q[:, 1:2])
            if P["zlo"] is not None:
                z = q[:, 2:3]
                d2 = _combine_extrusion(d2, np.maximum(P["zlo"] - z, z - P["zhi"]))
            out[k : k + step] = d2
        return out


class _HeightfieldKernel:
    """Seabeds z = h(x, y); evaluated one heightfield at a time."""

    @staticmethod
    def stack(obs: Sequence[Any]):
        return tuple(obs)

    @staticmethod
    def sdf(params, p: np.ndarray) -> np.ndarray:
        return np.stack([hf._sdf(p) for hf in params], axis=-1)

    @staticmethod
    def lower_bound(params, p: np.ndarray) -> np.ndarray:
        """(N,) a cheap lower bound of the min of :meth:`sdf` over the group, m (-inf
        where none is known): :meth:`World.signed_distance` skips the exact values of
        points where it exceeds the other obstacles' minimum."""
        out = params[0]._sdf_lower_bound(p[:, 2])
        for hf in params[1:]:
            out = np.minimum(out, hf._sdf_lower_bound(p[:, 2]))
        return out

    @staticmethod
    def raycast(params, o: np.ndarray, d: np.ndarray, max_range: float) -> np.ndarray:
        if o.shape[0] != d.shape[0]:
            o = np.repeat(o, d.shape[0], axis=0)
        return np.stack([hf._raycast(o, d, max_range) for hf in params], axis=-1)


# --------------------------------------------------------------------------- obstacles


def _ball_pieces(center: np.ndarray, radius: float) -> list:
    """A ball as one quadric piece with an always-true plane (0 . x <= 1)."""
    D = center.shape[0]
    return [(np.zeros((1, D)), np.ones(1), (center, np.ones(D), radius))]


def _box_pieces(center: np.ndarray, half: np.ndarray, cs: float, sn: float) -> list:
    """A yaw-rotated box as 6 planes."""
    axes = np.array([[cs, sn, 0.0], [-sn, cs, 0.0], [0.0, 0.0, 1.0]])
    N = np.concatenate([-axes, axes])
    proj = axes @ center
    return [(N, np.concatenate([half - proj, half + proj]), None)]


class Obstacle:
    """Base class of every obstacle: a frozen, validated value with geometry queries.

    Subclasses provide ``dimension`` (2 or 3), ``bounds()`` and a vectorised kernel.
    Equality compares the (numpy) fields; obstacles are hashable.
    """

    _sdf_kernel: ClassVar[type]
    _ray_kernel: ClassVar[type] = _ConvexRayKernel
    dimension: int

    def signed_distance(self, points: Any) -> np.ndarray:
        """Signed distance of (N, D) or (D,) world points to the surface, m; < 0 inside."""
        p = _as_points(points, self.dimension)
        return self._sdf_kernel.sdf(self._sdf_params, p)[:, 0]

    def raycast(self, origins: Any, directions: Any, max_range: float) -> np.ndarray:
        """Distance (R,) to the first surface hit in [0, max_range], inf if none, m.

        ``origins`` (R, D), (1, D) or (D,); ``directions`` (R, D), normalised internally.
        An origin inside (or on) the solid gives 0.0.
        """
        packed = self._jit_packed() if jit_raycast.enabled() else None
        if packed is not None:
            rays = _rays_unchecked(origins, directions, max_range, self.dimension)
            if rays is not None:
                T = np.empty((rays[1].shape[0], 1))
                if jit_raycast.cast_obstacles(packed, *rays, T, normalize=True):
                    return T[:, 0]
        o, d, r = _as_rays(origins, directions, max_range, self.dimension)  # or the error
        if packed is not None:
            return self._raycast_jit(o, d, r)
        return self._ray_kernel.raycast(self._ray_params, o, d, r)[:, 0]

    def _jit_packed(self) -> tuple | None:
        """:func:`apfnav.sim.jit_raycast.pack` of this obstacle, made on first use; None
        for an obstacle the kernels do not know (a subclass with its own ray kernel)."""
        packed = self.__dict__.get("_jit_pack")
        if packed is None:
            packed = _jit_pack_or_false([self], self.dimension)
            object.__setattr__(self, "_jit_pack", packed)
        return packed or None

    def _raycast_jit(self, o: np.ndarray, d: np.ndarray, r: float) -> np.ndarray:
        """:meth:`raycast` of validated rays by the compiled kernel (same ranges)."""
        packed = self._jit_packed()
        if packed is None:
            return self._ray_kernel.raycast(self._ray_params, o, d, r)[:, 0]
        T = np.empty((d.shape[0], 1))
        jit_raycast.cast_obstacles(packed, _c_writable(o), _c_writable(d), r, T)
        return T[:, 0]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """Axis-aligned bounding box (lo (D,), hi (D,)), m."""
        raise NotImplementedError

    def _pieces(self) -> list[tuple[np.ndarray, np.ndarray, tuple | None]]:
        """Convex pieces for :class:`_ConvexRayKernel`: (normals (F, D), offsets (F,),
        quadric (center, mask, radius) or None)."""
        return self._piece_list

    def _finalise(self, pieces: list | None = None) -> None:
        object.__setattr__(self, "_piece_list", pieces)

    # The numpy kernels' parameters of this obstacle alone: made on first use (a World
    # stacks its obstacles itself, and the compiled casts read the pieces), so building
    # an obstacle costs only its validation and its pieces.
    @functools.cached_property
    def _sdf_params(self) -> Any:
        return self._sdf_kernel.stack([self])

    @functools.cached_property
    def _ray_params(self) -> Any:
        return self._ray_kernel.stack([self])

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self)
        )

    def __hash__(self) -> int:
        return hash(
            (type(self).__name__,)
            + tuple(np.asarray(getattr(self, f.name)).tobytes() for f in fields(self))
        )


@dataclass(frozen=True, eq=False)
class Sphere(Obstacle):
    """A 3D ball: ``center`` (3,) m, ``radius`` m (> 0)."""

    center: np.ndarray
    radius: float
    dimension: ClassVar[int] = 3
    _sdf_kernel: ClassVar[type] = _BallKernel

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _config_vector("Sphere", "center", self.center, 3))
        object.__setattr__(
            self, "radius",
            finite_number(self.radius, "radius", owner="Sphere", positive=True),
        )
        object.__setattr__(self, "_center", self.center)
        self._finalise(_ball_pieces(self.center, self.radius))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(center - radius, center + radius), m."""
        return self.center - self.radius, self.center + self.radius


@dataclass(frozen=True, eq=False)
class Circle(Obstacle):
    """A 2D disc: ``center`` (2,) m, ``radius`` m (> 0)."""

    center: np.ndarray
    radius: float
    dimension: ClassVar[int] = 2
    _sdf_kernel: ClassVar[type] = _BallKernel

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _config_vector("Circle", "center", self.center, 2))
        object.__setattr__(
            self, "radius",
            finite_number(self.radius, "radius", owner="Circle", positive=True),
        )
        object.__setattr__(self, "_center", self.center)
        self._finalise(_ball_pieces(self.center, self.radius))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(center - radius, center + radius), m."""
        return self.center - self.radius, self.center + self.radius


@dataclass(frozen=True, eq=False)
class Point(Obstacle):
    """A small ball (3D) or disc (2D) around ``position`` (2,) or (3,), ``radius`` m (> 0)."""

    position: np.ndarray
    radius: float = 0.1
    _sdf_kernel: ClassVar[type] = _BallKernel

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _config_vector("Point", "position", self.position))
        object.__setattr__(
            self, "radius",
            finite_number(self.radius, "radius", owner="Point", positive=True),
        )
        object.__setattr__(self, "_center", self.position)
        self._finalise(_ball_pieces(self.position, self.radius))

    @property
    def dimension(self) -> int:  # type: ignore[override]
        """2 or 3, from ``position``."""
        return int(self.position.shape[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(position - radius, position + radius), m."""
        return self.position - self.radius, self.position + self.radius


@dataclass(frozen=True, eq=False)
class Box(Obstacle):
    """An axis-aligned 3D box from ``min_corner`` (3,) to ``max_corner`` (3,), m."""

    min_corner: np.ndarray
    max_corner: np.ndarray
    dimension: ClassVar[int] = 3
    _sdf_kernel: ClassVar[type] = _BoxKernel

    def __post_init__(self) -> None:
        lo = _config_vector("Box", "min_corner", self.min_corner, 3)
        hi = _config_vector("Box", "max_corner", self.max_corner, 3)
        if not np.all(lo < hi):
            raise ConfigError(
                f"Box.max_corner: expected max_corner > min_corner on every axis, "
                f"got min_corner={lo.tolist()}, max_corner={hi.tolist()}"
            )
        object.__setattr__(self, "min_corner", lo)
        object.__setattr__(self, "max_corner", hi)
        object.__setattr__(self, "_center", (lo + hi) / 2.0)
        object.__setattr__(self, "_half", (hi - lo) / 2.0)
        object.__setattr__(self, "_cos", 1.0)
        object.__setattr__(self, "_sin", 0.0)
        self._finalise(_box_pieces(self._center, self._half, 1.0, 0.0))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min_corner, max_corner), m."""
        return self.min_corner.copy(), self.max_corner.copy()


@dataclass(frozen=True, eq=False)
class OBox(Obstacle):
    """A 3D box of full edge lengths ``size`` (3,) m about ``center`` (3,) m, rotated by
    ``yaw`` rad about the vertical axis through its centre (from +x towards +y)."""

    center: np.ndarray
    size: np.ndarray
    yaw: float = 0.0
    dimension: ClassVar[int] = 3
    _sdf_kernel: ClassVar[type] = _BoxKernel

    def __post_init__(self) -> None:
        c = _config_vector("OBox", "center", self.center, 3)
        size = _config_vector("OBox", "size", self.size, 3)
        if not np.all(size > 0.0):
            raise ConfigError(f"OBox.size: expected three lengths > 0, got {size.tolist()}")
        yaw = finite_number(self.yaw, "yaw", owner="OBox")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "yaw", yaw)
        object.__setattr__(self, "_center", c)
        object.__setattr__(self, "_half", size / 2.0)
        object.__setattr__(self, "_cos", math.cos(yaw))
        object.__setattr__(self, "_sin", math.sin(yaw))
        self._finalise(_box_pieces(c, self._half, self._cos, self._sin))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box around the rotated box, m."""
        hx, hy, hz = self._half
        ac, as_ = abs(self._cos), abs(self._sin)
        ext = np.array([ac * hx + as_ * hy, as_ * hx + ac * hy, hz])
        return self.center - ext, self.center + ext


@dataclass(frozen=True, eq=False)
class Cylinder(Obstacle):
    """A vertical capped cylinder: axis through ``center`` (2,) xy m, ``radius`` m,
    from ``z_min`` to ``z_max`` m."""

    center: np.ndarray
    radius: float
    z_min: float
    z_max: float
    dimension: ClassVar[int] = 3
    _sdf_kernel: ClassVar[type] = _CylinderKernel

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _config_vector("Cylinder", "center", self.center, 2))
        object.__setattr__(
            self, "radius",
            finite_number(self.radius, "radius", owner="Cylinder", positive=True),
        )
        lo, hi = _config_z_range("Cylinder", self.z_min, self.z_max)
        object.__setattr__(self, "z_min", lo)
        object.__setattr__(self, "z_max", hi)
        N = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
        quad = (np.append(self.center, 0.0), np.array([1.0, 1.0, 0.0]), self.radius)
        self._finalise([(N, np.array([-lo, hi]), quad)])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box, m."""
        r = self.radius
        return (
            np.array([self.center[0] - r, self.center[1] - r, self.z_min]),
            np.array([self.center[0] + r, self.center[1] + r, self.z_max]),
        )


@dataclass(frozen=True, eq=False)
class Polygon(Obstacle):
    """A 2D simple polygon (convex or not), ``vertices`` (K, 2) m, K >= 3, either
    orientation. A repeated closing vertex (last == first) is dropped."""

    vertices: np.ndarray
    dimension: ClassVar[int] = 2
    _sdf_kernel: ClassVar[type] = _PolyKernel

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _config_polygon("Polygon", "vertices", self.vertices))
        pieces = [(*_polygon_planes(P, 2), None) for P in _convex_pieces(self.vertices)]
        self._finalise(pieces)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min vertex, max vertex) per axis, m."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


@dataclass(frozen=True, eq=False)
class Prism(Obstacle):
    """A vertical extrusion of a simple polygon ``vertices`` (K, 2) m (convex or not)
    from ``z_min`` to ``z_max`` m (3D)."""

    vertices: np.ndarray
    z_min: float
    z_max: float
    dimension: ClassVar[int] = 3
    _sdf_kernel: ClassVar[type] = _PolyKernel

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _config_polygon("Prism", "vertices", self.vertices))
        lo, hi = _config_z_range("Prism", self.z_min, self.z_max)
        object.__setattr__(self, "z_min", lo)
        object.__setattr__(self, "z_max", hi)
        caps_n = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
        caps_c = np.array([-lo, hi])
        pieces = []
        for P in _convex_pieces(self.vertices):
            N, c = _polygon_planes(P, 3)
            pieces.append((np.vstack([N, caps_n]), np.concatenate([c, caps_c]), None))
        self._finalise(pieces)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box, m."""
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return np.append(lo, self.z_min), np.append(hi, self.z_max)


@dataclass(frozen=True, eq=False)
class Heightfield(Obstacle):
    """A seabed z = h(x, y), solid below (3D).

    ``heights[i][j]`` (NX, NY), NX, NY >= 2, is the seabed height z in m at
    ``(origin[0] + i * spacing, origin[1] + j * spacing)``; h is bilinear in between and
    outside the grid the edge heights extend (clamped), so the seabed never ends.

    ``signed_distance`` is a conservative approximation: with ``g = z - h(x, y)`` the
    vertical gap and ``L(rho)`` the largest slope |grad h| of the grid cells within
    horizontal distance ``rho`` of the point, surface points within ``rho`` are at least
    ``|g| / sqrt(1 + L(rho)**2)`` away and the others at least ``rho``; the value is the best
    of these bounds over ``rho = |g|, |g|/2, ..., |g|/32``. So it never exceeds the true
    distance in magnitude (a collision test never misses a contact), its sign is exact,
    and it is exact for a flat seabed and for a plane. Over smooth seabeds it is within
    a few tens of percent of the true distance; next to cliffs it underestimates more (a
    point may be reported closer than it is, never farther).

    ``raycast`` marches in steps of ``spacing / 2`` through the height band of the grid
    and refines the first crossing by bisection-style subdivision (each vectorised pass
    cuts the bracket into 18 equal parts and keeps the first sign change) to a bracket
    below 1e-4 m, reporting its midpoint; a ridge that the ray crosses within
    less than half a cell can be stepped over.
    """

    origin: np.ndarray
    spacing: float
    heights: np.ndarray
    dimension: ClassVar[int] = 3
    _sdf_kernel: ClassVar[type] = _HeightfieldKernel
    _ray_kernel: ClassVar[type] = _HeightfieldKernel

    def __post_init__(self) -> None:
        origin = _config_vector("Heightfield", "origin", self.origin, 2)
        spacing = finite_number(self.spacing, "spacing", owner="Heightfield", positive=True)
        try:
            H = np.array(self.heights, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(
                f"Heightfield.heights: expected an (NX, NY) array of finite numbers, "
                f"got {self.heights!r}"
            ) from None
        if H.ndim != 2 or H.shape[0] < 2 or H.shape[1] < 2:
            raise ConfigError(
                f"Heightfield.heights: expected shape (NX, NY) with NX, NY >= 2, got {H.shape}"
            )
        if not np.all(np.isfinite(H)):
            raise ConfigError("Heightfield.heights: expected finite values")
        H.setflags(write=False)
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "spacing", spacing)
        object.__setattr__(self, "heights", H)
        nx, ny = H.shape
        h00, h10, h01, h11 = H[:-1, :-1], H[1:, :-1], H[:-1, 1:], H[1:, 1:]
        # Per cell: h = c0 + u c1 + v (c2 + u c3), u, v in [0, 1] the in-cell coordinates.
        coef = np.stack([h00, h10 - h00, h01 - h00, h11 - h10 - h01 + h00], axis=-1)
        levels = self._slope_pyramid(H, spacing)
        cache = {
            "_hmin": float(H.min()),
            "_hmax": float(H.max()),
            "_coef": coef.reshape(-1, 4),
            "_cell_stride": np.array([ny - 1, 1], dtype=np.intp),
            "_inv_s": 1.0 / spacing,
            "_fmax": np.array([nx - 1.0, ny - 1.0]),
            "_imax": np.array([nx - 2, ny - 2], dtype=np.intp),
            "_slopes": levels.ravel(),
            # _sdf_lower_bound: a top above every computed height (the bilinear values
            # exceed max(H) by rounding only, ~1e-14 |H|) and 1 / sqrt(1 + max slope^2)
            # shrunk far beyond the rounding of _sdf's arithmetic
            "_lb_top": float(H.max()) + 1e-9 * (1.0 + float(np.abs(H).max())),
            "_lb_scale": (1.0 - 1e-9) / math.sqrt(1.0 + float(levels[0].max()) ** 2),
            "_levels": levels.shape[0],
            # floor(log2(w)) for window widths w = 0 .. max cells (w >= 1 in use)
            "_log2": np.array(
                [0] + [int(w).bit_length() - 1 for w in range(1, max(nx, ny) + 1)], dtype=np.intp
            ),
        }
        for key, value in cache.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, key, value)
        self._finalise()

    @staticmethod
    def _slope_pyramid(H: np.ndarray, s: float) -> np.ndarray:
        """(levels, NX-1, NY-1): max cell slope over [i, i+2^k) x [j, j+2^k) cell windows."""
        h00, h10, h01, h11 = H[:-1, :-1], H[1:, :-1], H[:-1, 1:], H[1:, 1:]
        gx0, gx1 = (h10 - h00) / s, (h11 - h01) / s  # d/dx along the cell's y = 0 / y = 1 edges
        gy0, gy1 = (h01 - h00) / s, (h11 - h10) / s  # d/dy along the cell's x = 0 / x = 1 edges
        # |grad h|^2 is convex over a bilinear cell, so its maximum is at a corner.
        S = np.sqrt(
            np.maximum.reduce([gx0**2 + gy0**2, gx0**2 + gy1**2, gx1**2 + gy0**2, gx1**2 + gy1**2])
        )
        a, b = S.shape
        levels = [S]
        size = 1
        while size < max(a, b):
            prev = levels[-1]
            ii = np.minimum(np.arange(a) + size, a - 1)
            jj = np.minimum(np.arange(b) + size, b - 1)
            levels.append(
                np.maximum(np.maximum(prev, prev[ii, :]), np.maximum(prev[:, jj], prev[ii][:, jj]))
            )
            size *= 2
        out = np.stack(levels)
        out.setflags(write=False)
        return out

    def height(self, xy: Any) -> np.ndarray:
        """Seabed height z, m, at (N, 2) or (2,) horizontal positions (clamped outside)."""
        p = np.asarray(xy, dtype=float)
        if p.ndim == 1:
            p = p[None, :]
        if p.ndim != 2 or p.shape[1] != 2:
            raise InputError(f"xy: expected shape (N, 2) or (2,), got {np.shape(xy)}")
        return self._h(p)

    def _h(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear, clamped height at (..., 2) horizontal positions."""
        f = (xy - self.origin) * self._inv_s  # grid coordinates
        f = np.minimum(np.maximum(f, 0.0), self._fmax)
        ij = np.minimum(f.astype(np.intp), self._imax)
        uv = f - ij
        c = self._coef[ij @ self._cell_stride]
        u, v = uv[..., 0], uv[..., 1]
        return c[..., 0] + u * c[..., 1] + v * (c[..., 2] + u * c[..., 3])

    def _sdf(self, p: np.ndarray) -> np.ndarray:
        g = p[:, 2] - self._h(p[:, :2])
        ag = np.abs(g)[:, None]
        rho = ag * _RHO_FACTORS  # horizontal radii |g| / 2^k: (N, K)
        a, b = self.heights.shape[0] - 1, self.heights.shape[1] - 1  # cells
        f = ((p[:, :2] - self.origin) * self._inv_s)[:, None, :]  # (N, 1, 2)
        r = (rho * self._inv_s)[..., None]  # (N, K, 1)
        cmax = self._imax
        lo = np.minimum(np.maximum(np.floor(f - r), 0.0), cmax).astype(np.intp)  # (N, K, 2)
        hi = np.minimum(np.maximum(np.floor(f + r), 0.0), cmax).astype(np.intp)
        # Max slope over the cell window: 4 overlapping squares of side 2^k of the table.
        k = self._log2[np.max(hi - lo, axis=-1) + 1]  # (N, K)
        far = np.maximum(hi - np.left_shift(1, k)[..., None] + 1, 0)
        corners = np.stack((lo, far), axis=-2)  # (N, K, 2 corners, 2 axes)
        rows = corners[..., 0] * b + (k * (a * b))[..., None]
        idx = rows[..., :, None] + corners[..., None, :, 1]  # (N, K, 2, 2)
        S = self._slopes[idx]
        L = np.maximum(
            np.maximum(S[..., 0, 0], S[..., 0, 1]), np.maximum(S[..., 1, 0], S[..., 1, 1])
        )
        # Surface points within rho are >= |g| / sqrt(1 + L^2) away, the others >= rho.
        bound = np.minimum(rho, ag / np.sqrt(1.0 + L * L))
        return np.copysign(np.max(bound, axis=1), g)

    def _sdf_lower_bound(self, z: np.ndarray) -> np.ndarray:
        """(N,) a lower bound of :meth:`_sdf` at heights ``z`` (N,) m, -inf at or below
        the top of the seabed: above it the gap g >= z - max(h), and _sdf's first radius
        (rho = |g|) gives at least |g| / sqrt(1 + L**2) with L <= the largest cell slope.
        The margins make it hold for the computed (rounded) values, so skipping _sdf
        where it exceeds another obstacle's distance leaves every minimum's bits."""
        gap = z - self._lb_top
        with np.errstate(invalid="ignore"):
            return np.where(gap > 0.0, gap * self._lb_scale, -np.inf)

    def _gap(self, o: np.ndarray, d: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Vertical gap z - h at o + t d; o, d (A, 3), t (A, M) -> (A, M)."""
        xy = o[:, None, :2] + t[..., None] * d[:, None, :2]
        return o[:, 2:3] + t * d[:, 2:3] - self._h(xy)

    def _raycast(self, o: np.ndarray, d: np.ndarray, max_range: float) -> np.ndarray:
        R = d.shape[0]
        out = np.full(R, np.inf)
        oz, dz = o[:, 2], d[:, 2]
        g0 = np.ones(R)  # gap at the origin; above the band it cannot be inside
        low = oz <= self._hmax
        if low.any():
            g0[low] = oz[low] - self._h(o[low, :2])
        out[g0 <= 0.0] = 0.0
        # Only the part of the ray inside the height band [hmin, hmax] can cross the surface.
        down = dz < 0.0
        dz_safe = np.where(down, dz, -1.0)
        ta = np.where(oz > self._hmax, np.where(down, (self._hmax - oz) / dz_safe, np.inf), 0.0)
        tb = np.minimum(np.where(down, (self._hmin - oz) / dz_safe, np.inf), max_range)
        act = np.flatnonzero((g0 > 0.0) & (ta <= tb))
        step = self.spacing / 2.0
        k0 = 0
        while act.size:
            oa, da, ta_a, tb_a = o[act], d[act], ta[act], tb[act]
            # March: samples k0 .. k0 + n (the first repeats the previous block's last).
            n = int(min(_MARCH_BLOCK, np.ceil(np.max(tb_a - ta_a) / step) - k0 + 1))
            t = np.minimum(ta_a[:, None] + (k0 + np.arange(n + 1)) * step, tb_a[:, None])
            below = self._gap(oa, da, t) <= 0.0
            found = below.any(axis=1)
            if np.any(found):
                rows = np.flatnonzero(found)
                first = np.argmax(below[rows], axis=1)
                hi = t[rows, first]
                lo = np.where(first > 0, t[rows, np.maximum(first - 1, 0)], hi)
                out[act[rows]] = self._refine(oa[rows], da[rows], lo, hi)
            act = act[~found & (t[:, -1] < tb_a)]
            k0 += n
        return out

    def _refine(self, o: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Shrink brackets [lo, hi] (gap > 0 at lo, <= 0 at hi) below 1e-4 m: each pass
        cuts them into 18 equal parts and keeps the first sign change (about four
        bisection steps at once). Returns the bracket midpoints."""
        width = float(np.max(hi - lo))
        if width <= _REFINE_TOL:
            return 0.5 * (lo + hi)
        passes = math.ceil(math.log(width / _REFINE_TOL) / math.log(_REFINE_SPLIT + 1))
        frac = np.arange(1, _REFINE_SPLIT + 1) / (_REFINE_SPLIT + 1)
        rows = np.arange(lo.shape[0])
        for _ in range(passes):
            t = lo[:, None] + (hi - lo)[:, None] * frac  # (A, SPLIT) interior points
            below = self._gap(o, d, t) <= 0.0
            any_below = below.any(axis=1)
            first = np.where(any_below, np.argmax(below, axis=1), _REFINE_SPLIT)
            new_hi = np.where(any_below, t[rows, np.minimum(first, _REFINE_SPLIT - 1)], hi)
            lo = np.where(first > 0, t[rows, np.maximum(first - 1, 0)], lo)
            hi = new_hi
        return 0.5 * (lo + hi)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Grid extent in x, y and the height range in z, m (the seabed extends beyond)."""
        nx, ny = self.heights.shape
        lo = np.array([self.origin[0], self.origin[1], self._hmin])
        hi = np.array(
            [
                self.origin[0] + (nx - 1) * self.spacing,
                self.origin[1] + (ny - 1) * self.spacing,
                self._hmax,
            ]
        )
        return lo, hi


# --------------------------------------------------------------------------- world


@dataclass(frozen=True)
class World:
    """An immutable set of obstacles of one ``dimension`` (2 or 3).

    Obstacles of the same family are stacked once at construction and evaluated together.
    """

    obstacles: tuple[Obstacle, ...]
    dimension: int

    def __post_init__(self) -> None:
        if isinstance(self.dimension, bool) or self.dimension not in (2, 3):
            raise ConfigError(f"World.dimension: expected 2 or 3, got {self.dimension!r}")
        object.__setattr__(self, "dimension", int(self.dimension))
        try:
            obs = tuple(self.obstacles)
        except TypeError:
            raise ConfigError(
                f"World.obstacles: expected a sequence of obstacles, got {self.obstacles!r}"
            ) from None
        for i, ob in enumerate(obs):
            if not isinstance(ob, Obstacle):
                raise ConfigError(f"World.obstacles[{i}]: expected an Obstacle, got {ob!r}")
            if ob.dimension != self.dimension:
                raise ConfigError(
                    f"World.obstacles[{i}]: {type(ob).__name__} is {ob.dimension}D but the "
                    f"world is {self.dimension}D"
                )
        object.__setattr__(self, "obstacles", obs)
        object.__setattr__(self, "_sdf_groups", self._group(obs, "_sdf_kernel"))

    @functools.cached_property
    def _ray_groups(self) -> tuple:
        """The numpy ray kernels' groups (:meth:`_group`), made on the first numpy cast
        (the compiled casts read the packed arrays instead)."""
        return self._group(self.obstacles, "_ray_kernel")

    @staticmethod
    def _group(obs: tuple[Obstacle, ...], attr: str) -> tuple:
        """(kernel, obstacle indices, stacked params) per kernel family."""
        groups: dict[type, list[int]] = {}
        for i, ob in enumerate(obs):
            groups.setdefault(getattr(ob, attr), []).append(i)
        return tuple(
            (kernel, np.array(idx, dtype=np.intp), kernel.stack([obs[i] for i in idx]))
            for kernel, idx in groups.items()
        )

    def __len__(self) -> int:
        return len(self.obstacles)

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self.obstacles)

    def __getitem__(self, i: int) -> Obstacle:
        return self.obstacles[i]

    def signed_distance(self, points: Any) -> np.ndarray:
        """Min signed distance (N,) over obstacles of (N, D) or (D,) points, m; inf if none.

        A costly family with a cheap lower bound (the seabeds) is evaluated only at the
        points where that bound does not exceed the other obstacles' minimum: elsewhere
        it cannot be the minimum, so the result has the same bits as evaluating all."""
        p = _as_points(points, self.dimension)
        if self._sdf_bounded:
            return self._signed_distance_bounded(p)
        out = np.full(p.shape[0], np.inf)
        for kernel, _, params in self._sdf_groups:
            out = np.minimum(out, np.min(kernel.sdf(params, p), axis=1))
        return out

    @functools.cached_property
    def _sdf_bounded(self) -> bool:
        """True if a family has a ``lower_bound`` and another family can exceed it."""
        groups = self._sdf_groups
        return len(groups) > 1 and any(hasattr(k, "lower_bound") for k, _, _ in groups)

    def _signed_distance_bounded(self, p: np.ndarray) -> np.ndarray:
        """:meth:`signed_distance` of (N, D) points: the families without a lower bound
        first, then the others only where their bound is not above that minimum (where
        it is, +inf stands in: it is not the minimum either way); then the same minimum
        in the same family order as the plain loop (signed zeros included)."""
        groups = self._sdf_groups
        n = p.shape[0]
        mins: list[np.ndarray | None] = [None] * len(groups)
        rest = np.full(n, np.inf)
        for i, (kernel, _, params) in enumerate(groups):
            if not hasattr(kernel, "lower_bound"):
                mins[i] = np.min(kernel.sdf(params, p), axis=1)
                rest = np.minimum(rest, mins[i])
        for i, (kernel, _, params) in enumerate(groups):
            if mins[i] is None:
                lb = kernel.lower_bound(params, p)
                # non-finite points: always the exact values
                need = ~((lb > rest) & np.isfinite(p).all(axis=1))
                if need.all():
                    mins[i] = np.min(kernel.sdf(params, p), axis=1)
                else:
                    m = np.full(n, np.inf)
                    idx = np.flatnonzero(need)
                    if idx.size:
                        m[idx] = np.min(kernel.sdf(params, p[idx]), axis=1)
                    mins[i] = m
        out = np.full(n, np.inf)
        for m in mins:
            out = np.minimum(out, m)
        return out

    def collides(self, points: Any, radius: float | np.ndarray = 0.0) -> np.ndarray:
        """(N,) bool: True where a ball of ``radius`` m (>= 0) at each point touches an
        obstacle (signed distance < radius)."""
        r = np.asarray(radius, dtype=float)
        if not np.all(np.isfinite(r) & (r >= 0.0)):
            raise InputError(f"radius: expected finite values >= 0, got {radius!r}")
        return self.signed_distance(points) < r

    def raycast(
        self, origins: Any, directions: Any, max_range: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """First hit of each ray over all obstacles.

        Returns (distances (R,) m, inf where no hit in [0, max_range]; hit_index (R,)
        int64, the index of the obstacle hit, -1 where none). Ties go to the lower index.
        """
        packed = self._jit_packed() if self.obstacles and jit_raycast.enabled() else None
        if packed is not None:  # validated and normalised by the kernel, else _as_rays
            rays = _rays_unchecked(origins, directions, max_range, self.dimension)
            if rays is not None:
                R = rays[1].shape[0]
                dist = np.empty(R)
                hit = np.empty(R, dtype=np.int64)
                if jit_raycast.cast_world(packed, *rays, dist, hit, normalize=True):
                    return dist, hit
        o, d, r = _as_rays(origins, directions, max_range, self.dimension)
        if packed is not None:
            return self._raycast_jit(o, d, r)
        return self._raycast_numpy(o, d, r)

    def _jit_packed(self) -> tuple | None:
        """:func:`apfnav.sim.jit_raycast.pack` of the obstacles, made on first use; None
        when an obstacle is of a kind the kernels do not know (the numpy path then)."""
        packed = self.__dict__.get("_jit_pack")
        if packed is None:
            packed = _jit_pack_or_false(self.obstacles, self.dimension)
            object.__setattr__(self, "_jit_pack", packed)
        return packed or None

    def _raycast_jit(self, o: np.ndarray, d: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`raycast` of validated rays (o (R|1, D), unit d (R, D), range r m) by
        the compiled kernel of :mod:`apfnav.sim.jit_raycast`; the world is packed into its
        flat arrays on the first call."""
        packed = self._jit_packed()
        if packed is None:
            return self._raycast_numpy(o, d, r)
        R = d.shape[0]
        dist = np.empty(R)
        hit = np.empty(R, dtype=np.int64)
        jit_raycast.cast_world(packed, _c_writable(o), _c_writable(d), r, dist, hit)
        return dist, hit

    def _raycast_numpy(
        self, o: np.ndarray, d: np.ndarray, r: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`raycast` of validated rays by the numpy kernels (the reference)."""
        R = d.shape[0]
        groups = self._ray_groups
        if not groups:
            return np.full(R, np.inf), np.full(R, -1, dtype=np.int64)
        if len(groups) == 1:
            kernel, _, params = groups[0]  # indices are 0..n-1 in order
            T = kernel.raycast(params, o, d, r)
        else:
            T = np.empty((R, len(self.obstacles)))
            for kernel, idx, params in groups:
                T[:, idx] = kernel.raycast(params, o, d, r)
        j = np.argmin(T, axis=1)
        dist = T[np.arange(R), j]
        hit = j.astype(np.int64)
        hit[dist == np.inf] = -1
        return dist, hit

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Union of the obstacles' bounding boxes (lo (D,), hi (D,)), m.

        An empty world gives lo = +inf, hi = -inf (an empty box).
        """
        lo = np.full(self.dimension, np.inf)
        hi = np.full(self.dimension, -np.inf)
        for ob in self.obstacles:
            a, b = ob.bounds()
            lo = np.minimum(lo, a)
            hi = np.maximum(hi, b)
        return lo, hi


jit_raycast.register_world_types(Box=Box, Circle=Circle, Heightfield=Heightfield, Sphere=Sphere)
