"""Compiled ray casting (optional: ``pip install ".[fast]"``): every world primitive, all of
a sensor's rays against all of a world's obstacles in one call.

The numpy kernels of :mod:`apfnav.sim.world` (and the planar LiDAR's sparse disc path of
:class:`~apfnav.sim.sensors.LidarSensor`) stay the reference and the fallback. With `numba
<https://numba.pydata.org>`_ installed, :meth:`World.raycast <apfnav.sim.world.World.raycast>`,
:meth:`Obstacle.raycast <apfnav.sim.world.Obstacle.raycast>` and the LiDAR use the loops of
this module instead:

- :func:`pack` flattens a world's obstacles once (on its first compiled cast) into arrays:
  the convex pieces of every analytic primitive (planes ``n . x <= c`` and an optional
  quadric, the decomposition of :class:`~apfnav.sim.world._ConvexRayKernel`: spheres,
  circles and points are a quadric, boxes and oriented boxes 6 planes, cylinders a quadric
  and two caps, prisms and polygons convex pieces with caps) and the grids of the height
  fields;
- :func:`cast_world` casts every ray against every obstacle in obstacle order and keeps
  the first hit (ties to the lower index), as ``World.raycast`` does;
- :func:`cast_discs` is the LiDAR's sparse disc path;
- :func:`kernels` gives the compiled functions to other compiled code (a whole-run loop).

Rays whose segment ``[0, max_range]`` misses an obstacle's bounding ball (inflated by a
relative 1e-6, far beyond any rounding) skip it: the exact cast would give inf there too.

Same formulas, same order, so the ranges are the numpy code's bit for bit: each dot
product that numpy forms by OpenBLAS (the plane and quadric terms) is rounded as
OpenBLAS's x86-64 kernels round it, which depends on the product's shape and the plane's
column in numpy's stacked kernel (``dgemm`` and ``ddot``: fused multiply-adds in
coordinate order; ``dgemv`` of one origin or of one column: other orders, see
:func:`_blas_mode`); sums over coordinates run left to right, as numpy's; the height
field's march and refinement reproduce the numpy code's vectorised blocks (the
refinement's pass count depends on the widest bracket of the rays that found the seabed in
the same block). With another BLAS a dot product may round differently in the last bit,
and a range then differs by a few units in the last place (the tests allow a relative
1e-12 there).

The kernels are used when :func:`enabled`: :func:`apfnav.control.jit.enabled` (numba
importable, ``APFNAV_JIT`` != 0; :func:`apfnav.control.jit.set_enabled` overrides), or
:func:`set_enabled` for the ray casts alone; checked at every cast. They are compiled by
:func:`warm_up` (a sensor's constructor calls it, and a world's first compiled cast, so no
scan of a run pays for it): about 15-25 s the first time on a 2-core machine, about 0.1 s
from numba's disk cache once numba itself is loaded. A world or obstacle of a kind the
kernels do not know (a subclass with its own ray kernel) keeps the numpy path.
numba is never imported otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from apfnav.control.jit import fma as _fma  # one fused multiply-add for all kernels
from apfnav.control.jit import register_fma as _register_fma

__all__ = ["enabled", "set_enabled", "warm_up", "pack", "cast_world", "cast_obstacles",
           "cast_discs", "kernels", "Packed"]

_TINY = 1e-30  # as apfnav.sim.world._TINY
_MARCH_BLOCK = 64  # as apfnav.sim.world._MARCH_BLOCK
_REFINE_SPLIT = 17  # as apfnav.sim.world._REFINE_SPLIT
_REFINE_TOL = 1e-4  # as apfnav.sim.world._REFINE_TOL

_state: dict[str, Any] = {}

_WORLD_TYPES: dict[str, type] = {}
"""The obstacle classes :func:`pack` and :func:`warm_up` need, registered by
:mod:`apfnav.sim.world` when it is imported (this module does not import it: it imports
this one)."""


def register_world_types(**types: type) -> None:
    """Register obstacle classes by name (``Box``, ``Circle``, ``Heightfield``, ``Sphere``);
    called once by :mod:`apfnav.sim.world`."""
    _WORLD_TYPES.update(types)

Packed = tuple[np.ndarray, np.ndarray]
"""What :func:`pack` gives: a float64 and an int64 buffer holding the tables kind, ref,
pfirst, pcount, pquad, N, off, QC, QM, Qr2, modes, meta, bsph, hpar, hint, coef (the int
buffer's header gives each table's offset and shape)."""


def enabled() -> bool:
    """True when the compiled casts are used: :func:`apfnav.control.jit.enabled` (numba
    importable, ``APFNAV_JIT`` != 0), unless :func:`set_enabled` overrides it."""
    on = _state.get("force")
    if on is not None:
        return on
    from apfnav.control import jit

    return jit.enabled()


def set_enabled(on: bool | None) -> None:
    """Use the compiled ray casts (True; needs numba) or the numpy ones (False), whatever
    :func:`apfnav.control.jit.enabled` says, or follow it again (None). For the ray casts
    only (the controllers keep their own choice): benchmarks and tests compare the two
    this way. Checked at every cast."""
    if on:
        import numba  # noqa: F401  (ImportError without the fast extra)
    _state["force"] = None if on is None else bool(on)


def pack(obstacles: Sequence[Any], dimension: int) -> Packed:
    """Flatten obstacles of one dimension into the buffers :func:`cast_world` reads
    (:data:`Packed`). The tables:

    Per obstacle ``i``: ``kind[i]`` 0 (convex pieces) or 1 (height field), ``ref[i]`` its
    first piece or its height field, ``pcount``-style counts follow. Per piece: first
    plane, plane count, quadric index or -1. Planes: outward normals ``N`` (F, D) and
    offsets ``off`` (F,), the piece is ``N x <= off``; ``modes`` (F, 2) how numpy's BLAS
    rounds each plane's dot products (for one and for many rays, by the plane's column in
    numpy's stacked kernel) and ``meta`` (that kernel's plane and quadric counts); ``bsph``
    (n, 4) a bounding ball (centre, radius) of each convex obstacle, for culling. Quadrics:
    centre ``QC`` (Q, D), axis mask ``QM`` (Q, D), squared radius ``Qr2`` (Q,). Height
    fields: ``hpar`` (H, 8) floats (origin x, y, 1 / spacing, last grid coordinate x, y,
    min and max height, spacing), ``hint`` (H, 4) ints (last cell x, y, cell row stride,
    first cell in ``coef``) and ``coef`` (cells, 4) the bilinear coefficients of every
    cell.
    """
    Heightfield = _WORLD_TYPES["Heightfield"]

    D = int(dimension)
    n = len(obstacles)
    kind = np.zeros(n, np.int64)
    ref = np.zeros(n, np.int64)
    npc = np.zeros(n, np.int64)
    bsph = np.zeros((n, 4))  # bounding balls of the convex obstacles: centre, radius
    pfirst, pcount, pquad = [], [], []
    normals, offsets, qc, qm, qr2 = [], [], [], [], []
    hpar, hint, coefs = [], [], []
    # The plane columns of numpy's stacked convex kernel (_ConvexRayKernel.stack: the
    # polytopes, then the quadric obstacles, each in obstacle order): numpy's BLAS rounds
    # a plane's dot products by its column.
    convex = [i for i, ob in enumerate(obstacles) if not isinstance(ob, Heightfield)]
    order = [i for i in convex if obstacles[i]._pieces()[0][2] is None]
    order += [i for i in convex if obstacles[i]._pieces()[0][2] is not None]
    first_col = {}
    F = 0
    for i in order:
        first_col[i] = F
        F += sum(Nrm.shape[0] for Nrm, _, _ in obstacles[i]._pieces())
    cols = []
    f = 0
    cells = 0
    for i, ob in enumerate(obstacles):
        if isinstance(ob, Heightfield):
            kind[i] = 1
            ref[i] = len(hpar)
            hpar.append([ob.origin[0], ob.origin[1], ob._inv_s, ob._fmax[0], ob._fmax[1],
                         ob._hmin, ob._hmax, ob.spacing])
            hint.append([ob._imax[0], ob._imax[1], ob._cell_stride[0], cells])
            coefs.append(ob._coef)
            cells += ob._coef.shape[0]
            continue
        ref[i] = len(pfirst)
        pieces = ob._pieces()
        npc[i] = len(pieces)
        quad = pieces[0][2]
        if len(pieces) == 1 and quad is not None and np.all(np.asarray(quad[1]) == 1.0):
            centre, radius = np.asarray(quad[0], dtype=float), float(quad[2])  # a ball
        else:
            lo, hi = ob.bounds()
            centre, radius = (lo + hi) / 2.0, float(np.linalg.norm(hi - lo)) / 2.0
        bsph[i, :D] = centre
        bsph[i, 3] = radius
        local = first_col[i]
        for Nrm, c, quad in pieces:
            cols.extend(range(local, local + Nrm.shape[0]))
            local += Nrm.shape[0]
            pfirst.append(f)
            pcount.append(Nrm.shape[0])
            normals.append(np.asarray(Nrm, dtype=float).reshape(-1, D))
            offsets.append(np.asarray(c, dtype=float).reshape(-1))
            f += Nrm.shape[0]
            if quad is None:
                pquad.append(-1)
            else:
                pquad.append(len(qc))
                qc.append(np.asarray(quad[0], dtype=float))
                qm.append(np.asarray(quad[1], dtype=float))
                qr2.append(quad[2] ** 2)  # as _ConvexRayKernel.stack
    c64 = np.ascontiguousarray
    return _flatten(
        kind, np.stack([ref, npc], axis=1),
        np.array(pfirst, np.int64), np.array(pcount, np.int64), np.array(pquad, np.int64),
        c64(np.concatenate(normals)) if normals else np.zeros((0, D)),
        c64(np.concatenate(offsets)) if offsets else np.zeros(0),
        c64(np.array(qc, dtype=float).reshape(-1, D)),
        c64(np.array(qm, dtype=float).reshape(-1, D)),
        np.array(qr2, dtype=float),
        np.array([[_blas_mode(1, F, c), _blas_mode(2, F, c)] for c in cols],
                 np.int64).reshape(-1, 2),
        np.array([F, len(qc)], np.int64), bsph,
        c64(np.array(hpar, dtype=float).reshape(-1, 8)),
        c64(np.array(hint, dtype=np.int64).reshape(-1, 4)),
        c64(np.concatenate(coefs)) if coefs else np.zeros((0, 4)),
    )


_INTS = ("kind", "ref", "pfirst", "pcount", "pquad", "modes", "meta", "hint")
_FLOATS = ("N", "off", "QC", "QM", "Qr2", "bsph", "hpar", "coef")
_ORDER = ("kind", "ref", "pfirst", "pcount", "pquad", "N", "off", "QC", "QM", "Qr2", "modes",
          "meta", "bsph", "hpar", "hint", "coef")
_HEAD = 4 * len(_ORDER)  # per table: offset, rows, columns (0 for 1D), and a spare


def _flatten(*tables: np.ndarray) -> Packed:
    """The tables (in _ORDER) as one int64 and one float64 buffer (a kernel call's
    arguments cost time each): the int buffer starts with a header of (offset, rows,
    columns) per table."""
    ints = [t for name, t in zip(_ORDER, tables, strict=True) if name in _INTS]
    floats = [t for name, t in zip(_ORDER, tables, strict=True) if name in _FLOATS]
    head = np.zeros(_HEAD, np.int64)
    pos = {"i": _HEAD, "f": 0}
    for k, (name, t) in enumerate(zip(_ORDER, tables, strict=True)):
        buf = "i" if name in _INTS else "f"
        head[4 * k] = pos[buf]
        head[4 * k + 1] = t.shape[0]
        head[4 * k + 2] = t.shape[1] if t.ndim == 2 else 0
        pos[buf] += t.size
    it = np.concatenate([head] + [np.ravel(t).astype(np.int64) for t in ints])
    fl = np.concatenate([np.zeros(0)] + [np.ravel(t).astype(float) for t in floats])
    return np.ascontiguousarray(fl), np.ascontiguousarray(it)


def cast_world(packed: Packed, o: np.ndarray, d: np.ndarray, max_range: float,
               dist: np.ndarray, hit: np.ndarray, normalize: bool = False) -> bool:
    """First hit of each ray over the packed obstacles, in place.

    Args:
        packed: :func:`pack` of the obstacles.
        o: (R, D) or (1, D) C-contiguous writable float64 ray origins, m.
        d: (R, D) C-contiguous writable float64 unit directions; with ``normalize`` any
            directions, divided by their norms first as :meth:`World.raycast
            <apfnav.sim.world.World.raycast>` does.
        max_range: finite range >= 0, m.
        dist: (R,) output: distance to the first hit, inf where none in [0, max_range],
            0 where the origin is inside (or on) a solid, m.
        hit: (R,) int64 output: index of the obstacle hit (the lowest of equal
            distances), -1 where none.
        normalize: normalise ``d`` (into a scratch array) first.

    Returns:
        False (outputs undefined) when ``normalize`` finds a zero or non-finite direction.
    """
    return _compiled()(packed[0], packed[1], o, d, normalize, float(max_range), dist, hit,
                       _NO_T, False)


def cast_obstacles(packed: Packed, o: np.ndarray, d: np.ndarray, max_range: float,
                   T: np.ndarray, normalize: bool = False) -> bool:
    """Distance (R, n) of each ray to each packed obstacle, in place (as
    :func:`cast_world`, without the reduction over obstacles)."""
    return _compiled()(packed[0], packed[1], o, d, normalize, float(max_range), _NO_DIST,
                       _NO_HIT, T, True)


def cast_discs(pos: np.ndarray, yaw: float, off0: float, step: float, n: int, full: bool,
               C: np.ndarray, r: np.ndarray, dirs: np.ndarray, max_range: float,
               T: np.ndarray) -> bool:
    """The planar LiDAR's sparse disc path (see :class:`~apfnav.sim.sensors.LidarSensor`).

    Args:
        pos: (2,) sensor position, m.
        yaw: heading, rad.
        off0, step: first ray's offset from the heading and the spacing of the rays, rad.
        n: rays (>= 2).
        full: True for a full-circle scan (ray indices wrap).
        C, r: (M, 2) disc centres and (M,) radii, m.
        dirs: (n, 2) unit ray directions.
        max_range: range, m.
        T: (n,) output: distance to the nearest disc hit per ray, inf where none, m.

    Returns:
        False (T untouched) when the sensor is inside (or on) a disc: the caller then
        uses the general cast.
    """
    return _compiled("discs")(pos, float(yaw), float(off0), float(step), int(n), bool(full),
                                C, r, dirs, float(max_range), T)


def kernels() -> dict[str, Any]:
    """The compiled kernels themselves, for other compiled code (a whole-run loop calls
    them from its own numba functions, with no dispatch cost): ``"cast"`` with arguments
    ``(fl, it, o, d, normalize, max_range, dist, hit, T, each)`` (``fl, it`` =
    :func:`pack`; ``each`` False fills ``dist``, ``hit`` as :func:`cast_world`, True fills
    ``T`` as :func:`cast_obstacles`; returns False on a bad direction when
    ``normalize``), and ``"discs"`` with the arguments of :func:`cast_discs`. Needs
    numba."""
    return {"cast": _compiled("cast"), "discs": _compiled("discs")}


def warm_up(lidar: bool = False) -> bool:
    """Compile the kernels now (a no-op without numba or with ``APFNAV_JIT=0``): the
    world cast, and with ``lidar`` the LiDAR's disc path too. Returns :func:`enabled`."""
    if not enabled():
        return False
    if lidar and not _state.get("warm_discs"):
        cast_discs(np.zeros(2), 0.0, -1.0, 1.0, 3, False, np.array([[5.0, 0.0]]), np.ones(1),
                   np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]]), 10.0, np.empty(3))
        _state["warm_discs"] = True
    if _state.get("warm"):
        return True
    Box, Circle, Heightfield, Sphere = (_WORLD_TYPES[k] for k in
                                        ("Box", "Circle", "Heightfield", "Sphere"))
    for D, obs in ((3, [Sphere([5.0, 0.0, 0.0], 1.0), Box([3, -1, -1], [4, 1, 1]),
                        Heightfield([-10.0, -10.0], 5.0, np.zeros((3, 3)))]),
                   (2, [Circle([5.0, 0.0], 1.0)])):
        P = pack(obs, D)
        dirs = np.zeros((2, D))
        dirs[:, 0] = 1.0
        for o in (np.zeros((1, D)), np.zeros((2, D))):
            cast_world(P, o, dirs, 10.0, np.empty(2), np.empty(2, np.int64))
            cast_obstacles(P, o, dirs, 10.0, np.empty((2, len(obs))))
    _state["warm"] = True
    return True


# --------------------------------------------------------------------------- compilation


_NO_T = np.empty((0, 0))
_NO_DIST = np.empty(0)
_NO_HIT = np.empty(0, np.int64)


def _compiled(name: str = "cast") -> Any:
    """A compiled kernel ("cast" or "discs"), compiled (or loaded from numba's disk cache)
    on first use, once per process."""
    kernels = _state.setdefault("kernels", {})
    if name not in kernels:
        from numba import njit
        from numba.extending import register_jitable

        if not _state.get("helpers"):
            _register_fma()
            for helper in (_npmax, _npmin, _dot, _misses, _hf_h, _hf_cast, _table1, _table2,
                           _cast_tables):
                register_jitable(helper)
            _state["helpers"] = True
        fn = _cast_py if name == "cast" else _cast_discs_py
        kernels[name] = njit(cache=True, nogil=True)(fn)
    return kernels[name]


# -- the kernels, as plain Python (numba compiles them) -------------------------------------
# numpy's np.maximum / np.minimum: the first argument on ties, NaN propagates.


def _npmax(a, b):  # pragma: no cover - compiled
    return a if (a >= b or a != a) else b


def _npmin(a, b):  # pragma: no cover - compiled
    return a if (a <= b or a != a) else b


def _blas_mode(rows: int, F: int, col: int) -> int:
    """How numpy's ``(rows, D) @ (D, F)`` rounds column ``col`` (OpenBLAS's x86-64
    kernels): 0 as ``ddot`` and ``dgemm`` do (fused multiply-adds in coordinate order; also
    ``dgemv``'s last F % 4 columns of a one-row product), 1 as ``dgemv`` does a one-row
    product, 2 as ``dgemv`` does a one-column product."""
    if rows == 1:
        if F == 1:
            return 0
        return 1 if col < F - F % 4 else 0
    return 2 if F == 1 else 0


def _dot(x0, x1, x2, y0, y1, y2, D, mode):  # pragma: no cover - compiled
    """x . y (D = 2: x2, y2 unused) rounded as OpenBLAS rounds it in ``mode``
    (:func:`_blas_mode`)."""
    if mode == 0:
        s = _fma(x1, y1, x0 * y0)
        return _fma(x2, y2, s) if D == 3 else s
    s = _fma(x0, y0, x1 * y1)
    if D == 3:
        return s + x2 * y2 if mode == 1 else _fma(x2, y2, s)
    return s


def _misses(o0, o1, o2, d0, d1, d2, c0, c1, c2, rad,
            max_range):  # pragma: no cover - compiled
    """True when the segment o + t d, t in [0, max_range] (d unit), passes farther than
    rad (inflated by a relative 1e-6 and 1e-9 m) from c: the ball cannot be hit."""
    w0 = c0 - o0
    w1 = c1 - o1
    w2 = c2 - o2
    ww = w0 * w0 + w1 * w1 + w2 * w2
    tc = w0 * d0 + w1 * d1 + w2 * d2
    if tc <= 0.0:
        dist2 = ww
    elif tc >= max_range:
        e0 = w0 - max_range * d0
        e1 = w1 - max_range * d1
        e2 = w2 - max_range * d2
        dist2 = e0 * e0 + e1 * e1 + e2 * e2
    else:
        dist2 = ww - tc * tc
    lim = rad + 1e-6 * (math.sqrt(ww) + rad) + 1e-9
    return dist2 > lim * lim


def _hf_h(x, y, X0, Y0, inv_s, fmax0, fmax1, imax0, imax1, stride, c0,
          coef):  # pragma: no cover - compiled
    """Bilinear, clamped height at (x, y) (Heightfield._h, the same operations)."""
    f0 = _npmin(_npmax((x - X0) * inv_s, 0.0), fmax0)
    f1 = _npmin(_npmax((y - Y0) * inv_s, 0.0), fmax1)
    i0 = min(int(f0), imax0)
    i1 = min(int(f1), imax1)
    u = f0 - i0
    v = f1 - i1
    row = c0 + i0 * stride + i1
    return coef[row, 0] + u * coef[row, 1] + v * (coef[row, 2] + u * coef[row, 3])


def _hf_cast(h, o, d, max_range, hpar, hint, coef, out):  # pragma: no cover - compiled
    """Heightfield._raycast of all rays against height field h, into out (R,): the
    numpy code's blocks of march samples and its refinement passes, reproduced."""
    R = d.shape[0]
    shared = o.shape[0] == 1
    X0, Y0, inv_s, fmax0, fmax1 = hpar[h, 0], hpar[h, 1], hpar[h, 2], hpar[h, 3], hpar[h, 4]
    hmin, hmax, spacing = hpar[h, 5], hpar[h, 6], hpar[h, 7]
    imax0, imax1, stride, c0 = hint[h, 0], hint[h, 1], hint[h, 2], hint[h, 3]
    ta = np.empty(R)
    tb = np.empty(R)
    act = np.empty(R, np.int64)
    na = 0
    for i in range(R):
        oi = 0 if shared else i
        ox, oy, oz = o[oi, 0], o[oi, 1], o[oi, 2]
        dz = d[i, 2]
        g0 = 1.0
        if oz <= hmax:
            g0 = oz - _hf_h(ox, oy, X0, Y0, inv_s, fmax0, fmax1, imax0, imax1, stride, c0,
                            coef)
        out[i] = 0.0 if g0 <= 0.0 else np.inf
        down = dz < 0.0
        dz_safe = dz if down else -1.0
        if oz > hmax:
            ta[i] = (hmax - oz) / dz_safe if down else np.inf
        else:
            ta[i] = 0.0
        tb[i] = _npmin((hmin - oz) / dz_safe if down else np.inf, max_range)
        if g0 > 0.0 and ta[i] <= tb[i]:
            act[na] = i
            na += 1
    step = spacing / 2.0
    k0 = 0
    lo = np.empty(R)
    hb = np.empty(R)
    rows = np.empty(R, np.int64)
    frac = np.arange(1, _REFINE_SPLIT + 1) / (_REFINE_SPLIT + 1)
    log_split = math.log(_REFINE_SPLIT + 1)
    while na > 0:
        span = tb[act[0]] - ta[act[0]]
        for a in range(1, na):
            span = _npmax(span, tb[act[a]] - ta[act[a]])
        n = int(min(float(_MARCH_BLOCK), math.ceil(span / step) - k0 + 1.0))
        nf = 0
        keep = 0
        for a in range(na):
            i = act[a]
            oi = 0 if shared else i
            ox, oy, oz = o[oi, 0], o[oi, 1], o[oi, 2]
            dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
            prev = 0.0
            t = 0.0
            found = False
            for s in range(n + 1):
                t = _npmin(ta[i] + (k0 + s) * step, tb[i])
                gap = (oz + t * dz) - _hf_h(ox + t * dx, oy + t * dy, X0, Y0, inv_s, fmax0,
                                            fmax1, imax0, imax1, stride, c0, coef)
                if gap <= 0.0:
                    found = True
                    rows[nf] = i
                    hb[nf] = t
                    lo[nf] = prev if s > 0 else t
                    nf += 1
                    break
                prev = t
            if not found and t < tb[i]:
                act[keep] = i
                keep += 1
        na = keep
        k0 += n
        if nf == 0:
            continue
        width = hb[0] - lo[0]
        for a in range(1, nf):
            width = _npmax(width, hb[a] - lo[a])
        passes = 0
        if not width <= _REFINE_TOL:
            passes = math.ceil(math.log(width / _REFINE_TOL) / log_split)
        for a in range(nf):
            i = rows[a]
            oi = 0 if shared else i
            ox, oy, oz = o[oi, 0], o[oi, 1], o[oi, 2]
            dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
            x = lo[a]
            y = hb[a]
            for _ in range(passes):
                w = y - x
                first = _REFINE_SPLIT
                t = x
                tprev = x
                for j in range(_REFINE_SPLIT):
                    tprev = t
                    t = x + w * frac[j]
                    gap = (oz + t * dz) - _hf_h(ox + t * dx, oy + t * dy, X0, Y0, inv_s,
                                                fmax0, fmax1, imax0, imax1, stride, c0, coef)
                    if gap <= 0.0:
                        first = j
                        break
                if first < _REFINE_SPLIT:
                    y = t
                    if first > 0:
                        x = tprev
                else:
                    x = t  # no sign change inside: the last interior point
            out[i] = 0.5 * (x + y)


def _table1(buf, it, k):  # pragma: no cover - compiled
    """Table k of _ORDER (1D) as a view of its buffer."""
    a = it[4 * k]
    return buf[a:a + it[4 * k + 1]]


def _table2(buf, it, k):  # pragma: no cover - compiled
    """Table k of _ORDER (2D) as a view of its buffer."""
    a = it[4 * k]
    rows = it[4 * k + 1]
    cols = it[4 * k + 2]
    return buf[a:a + rows * cols].reshape((rows, cols))


def _cast_py(fl, it, o, draw, normalize, max_range, dist, hit, T,
             each):  # pragma: no cover - compiled
    """:func:`cast_world` (``each`` False: dist, hit) or :func:`cast_obstacles` (``each``
    True: T): the packed tables unpacked as views, then :func:`_cast_tables`."""
    R, D = draw.shape
    du = np.empty((R, D)) if normalize else draw
    return _cast_tables(
        _table1(it, it, 0), _table2(it, it, 1), _table1(it, it, 2), _table1(it, it, 3),
        _table1(it, it, 4), _table2(fl, it, 5), _table1(fl, it, 6), _table2(fl, it, 7),
        _table2(fl, it, 8), _table1(fl, it, 9), _table2(it, it, 10), _table1(it, it, 11),
        _table2(fl, it, 12), _table2(fl, it, 13), _table2(it, it, 14), _table2(fl, it, 15),
        o, draw, du, normalize, max_range, dist, hit, T, each)


def _cast_tables(kind, ref, pfirst, pcount, pquad, N, off, QC, QM, Qr2, modes, meta, bsph,
                 hpar, hint, coef, o, draw, du, normalize, max_range, dist, hit, T,
                 each):  # pragma: no cover - compiled
    """The cast over the packed tables (see :func:`pack`). The convex pieces are written
    out here, not in helpers: a helper call with array arguments costs its reference
    counting, per ray and piece."""
    R, D = draw.shape
    d = draw
    if normalize:  # _as_rays: d / sqrt(sum(d * d, axis=1)), the sum left to right
        for r in range(R):
            s = draw[r, 0] * draw[r, 0]
            for k in range(1, D):
                s = s + draw[r, k] * draw[r, k]
            nrm = math.sqrt(s)
            if not (nrm > 0.0 and nrm < np.inf):
                return False
            for k in range(D):
                du[r, k] = draw[r, k] / nrm
        d = du
    n = kind.shape[0]
    Ro = o.shape[0]
    TH = np.empty((hpar.shape[0], R))
    for i in range(n):
        if kind[i] == 1:
            _hf_cast(ref[i, 0], o, d, max_range, hpar, hint, coef, TH[ref[i, 0]])
    md = 0 if R == 1 else 1  # the columns of modes: one-row / many-row products
    mo = 0 if Ro == 1 else 1
    one_quadric = meta[1] == 1
    # Culling: an obstacle whose bounding ball (inflated by a relative 1e-6, far beyond
    # any rounding of the exact cast) misses the ray's segment [0, max_range] gets inf,
    # as the exact cast gives it. With one origin, the ball out of range skips all rays.
    near = np.ones(n, np.bool_)
    if Ro == 1:
        for i in range(n):
            if kind[i] == 0:
                w0 = bsph[i, 0] - o[0, 0]
                w1 = bsph[i, 1] - o[0, 1]
                w2 = bsph[i, 2] - o[0, 2] if D == 3 else 0.0
                dc = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
                rad = bsph[i, 3]
                near[i] = dc <= rad + max_range + 1e-6 * (dc + rad + max_range) + 1e-9
    for r in range(R):
        oi = 0 if Ro == 1 else r
        o0, o1 = o[oi, 0], o[oi, 1]
        d0, d1 = d[r, 0], d[r, 1]
        o2 = o[oi, 2] if D == 3 else 0.0
        d2 = d[r, 2] if D == 3 else 0.0
        best = np.inf
        bj = -1
        for i in range(n):
            if kind[i] == 1:
                v = TH[ref[i, 0], r]
            elif not near[i] or _misses(o0, o1, o2, d0, d1, d2, bsph[i, 0], bsph[i, 1],
                                        bsph[i, 2] if D == 3 else 0.0, bsph[i, 3],
                                        max_range):
                v = np.inf
            else:
                p0 = ref[i, 0]
                v = np.inf
                for p in range(p0, p0 + ref[i, 1]):
                    # _ConvexRayKernel.raycast: planes (slabs), then the quadric, _finish
                    tn = -np.inf
                    tf = np.inf
                    f0 = pfirst[p]
                    for f in range(f0, f0 + pcount[p]):
                        n0, n1 = N[f, 0], N[f, 1]
                        n2 = N[f, 2] if D == 3 else 0.0
                        nd = _dot(d0, d1, d2, n0, n1, n2, D, modes[f, md])
                        if nd == 0.0:
                            nd = _TINY
                        t = (off[f] - _dot(o0, o1, o2, n0, n1, n2, D, modes[f, mo])) / nd
                        if nd < 0.0:
                            tn = _npmax(tn, t)
                        else:
                            tf = _npmin(tf, t)
                    q = pquad[p]
                    if q >= 0:
                        # a: exact products (a 0/1 mask), any order rounds alike; c: left
                        # to right (numpy's sum); b: (Q, D) @ (D, 1) per ray, by dgemv
                        # (ddot for a single quadric)
                        m0 = o0 - QC[q, 0]
                        m1 = o1 - QC[q, 1]
                        mM0 = m0 * QM[q, 0]
                        mM1 = m1 * QM[q, 1]
                        a = d0 * d0 * QM[q, 0] + d1 * d1 * QM[q, 1]
                        c = mM0 * m0 + mM1 * m1
                        m2 = 0.0
                        mM2 = 0.0
                        if D == 3:
                            m2 = o2 - QC[q, 2]
                            mM2 = m2 * QM[q, 2]
                            a = a + d2 * d2 * QM[q, 2]
                            c = c + mM2 * m2
                        b = _dot(mM0, mM1, mM2, d0, d1, d2, D, 0 if one_quadric else 2)
                        a = a + 1e-300
                        c = c - Qr2[q]
                        disc = b * b - a * c
                        sq = math.sqrt(disc) if disc >= 0.0 else np.nan  # NaN: a miss
                        inv_a = 1.0 / a
                        tn = _npmax(tn, -(b + sq) * inv_a)
                        tf = _npmin(tf, (sq - b) * inv_a)
                    t = _npmax(tn, 0.0)
                    if not (tn <= tf and tf >= 0.0 and t <= max_range):
                        t = np.inf
                    v = t if p == p0 else _npmin(v, t)
            if each:
                T[r, i] = v
            elif bj < 0 or v < best or (v != v and best == best):  # np.argmin: first min
                best = v
                bj = i
        if not each:
            dist[r] = best
            hit[r] = bj if best != np.inf else -1
    return True


def _cast_discs_py(pos, yaw, off0, step, n, full, C, r, dirs, max_range,
                   T):  # pragma: no cover - compiled
    """LidarSensor._raycast's disc path, one disc at a time in the numpy code's order."""
    M = C.shape[0]
    for k in range(n):
        T[k] = np.inf
    for j in range(M):
        rx = C[j, 0] - pos[0]
        ry = C[j, 1] - pos[1]
        if rx * rx + ry * ry <= r[j] * r[j]:
            return False
    two_pi = 2.0 * math.pi
    nshift = 1 if full else 3
    for si in range(nshift):
        shift = 0.0 if full else (si - 1) * two_pi
        for j in range(M):
            rx = C[j, 0] - pos[0]
            ry = C[j, 1] - pos[1]
            dd = math.sqrt(rx * rx + ry * ry)
            if not dd - r[j] <= max_range:
                continue
            half = math.asin(r[j] / dd)
            u = math.atan2(ry, rx) - yaw
            u = (u + math.pi) % two_pi - math.pi
            lo = int(math.ceil((u + shift - half - off0) / step)) - 1
            hi = int(math.floor((u + shift + half - off0) / step)) + 1
            if not full:
                lo = max(lo, 0)
                hi = min(hi, n - 1)
            mx = pos[0] - C[j, 0]
            my = pos[1] - C[j, 1]
            c = (mx * mx + my * my) - r[j] * r[j]
            for kk in range(lo, hi + 1):
                k = kk % n if full else kk
                dx = dirs[k, 0]
                dy = dirs[k, 1]
                a = (dx * dx + dy * dy) + 1e-300
                b = mx * dx + my * dy
                sq = math.sqrt(b * b - a * c) if b * b - a * c >= 0.0 else np.nan
                tn = -(b + sq) / a
                tf = (sq - b) / a
                t = _npmax(tn, 0.0)
                if not (tn <= tf and tf >= 0.0 and t <= max_range):
                    t = np.inf
                T[k] = _npmin(T[k], t)
    return True
