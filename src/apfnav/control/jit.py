"""Compiled kernels for the controller's hot path (optional: ``pip install ".[fast]"``).

At the memory sizes of a vehicle (tens of stored coordinates) a numpy step costs what its
~50 numpy calls cost, not their arithmetic. With `numba <https://numba.pydata.org>`_
installed, four loops replace them:

- :func:`merge`: the merge of :meth:`apfnav.control.memory.ObstacleMemory.add` (nearest entry of
  each detection, running mean, merge count, time last seen);
- :func:`insert_full`: the capacity rule of ``add`` when the list is full (rank, then
  distance, stable);
- :func:`field_pass`: the controller's per-step pass over the stored coordinates: the
  forget rule of :meth:`~apfnav.control.memory.ObstacleMemory.forget`, the confirmation rule
  (``ControllerConfig.confirm_hits``), the weights of
  :mod:`apfnav.control.weights` and the repulsion of
  :func:`apfnav.control.field.repulsion`, in one loop;
- :func:`closest_approach`: the reachable descent's distances from the samples of its
  predicted paths to the stored coordinates (:func:`apfnav.control.descent.reachable.path_costs`),
  reduced as they are formed instead of held as a (paths x samples x coordinates) array;
- :func:`track_kernel`: a whole step of the paper's controller (gradient descent, the
  compiled obstacle pass, no speed control; in track mode or in an escape, whose vector
  is then formed in Python): goal geometry, heading reference, merge,
  thinning and insertion (the capacity rule included), forget-weigh-push, the braking
  turn, the destination weight and pull, the field, its goal-ward component and its
  direction, in one call (one numba dispatch, about 1 us, instead of two or three plus
  about 15 small numpy calls); it calls the kernels above and gives the stage-by-stage
  compiled step's results bit for bit. Its dot products of 2- and 3-vectors round as
  ``numpy.dot`` does here (:func:`dot_mode`, probed once; when numpy's rounding is of
  neither known kind the controller keeps the stage-by-stage step);
- :func:`gradient_kernel`: :func:`apfnav.control.field.gradient` at one point, in the
  summation order of numpy's ``einsum`` (checked against it once, at the first call).

They compute the same formulas in the same order as the numpy code; results agree with
it to rounding (the numpy code's BLAS products may round differently in the last bit), so
a closed-loop run with and without the kernels can differ in late digits. Same input, same
output, either way. :func:`closest_approach` forms its dot products as fused multiply-adds
in coordinate order, as OpenBLAS's x86-64 kernels do: with that BLAS its results are the
numpy code's bit for bit up to 195 stored coordinates (beyond, OpenBLAS rounds some
columns of its product unfused).

The kernels are used when numba imports and the environment variable ``APFNAV_JIT`` is not
``0``; :func:`enabled` tells, :func:`set_enabled` overrides (for controllers and memories
constructed afterwards: each fixes its choice when constructed). Each kernel is compiled,
or loaded from numba's disk cache, by the first object constructed that calls it (15-25 s
the first time after install, 5-40 ms a kernel from the cache): a controller on the
one-call step loads :func:`track_kernel` only, a stage-by-stage controller the four stage
kernels, a memory built alone all five (:func:`warm_up` does it explicitly), for the float64 arrays
the controller passes (one signature each), so no control step pays for it (the
controller converts its inputs to the one compiled signature of :func:`track_kernel`).
Cache loads skip numba's registry refresh (:func:`lean_cache_loads`, about 0.3 s a
process), which only a compilation needs.
:func:`apfnav.control.field.gradient` imports numba (and compiles or loads its kernel) at
its first one-point call when the kernels are enabled. numba is never imported otherwise.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = ["enabled", "set_enabled", "warm_up", "deferred_warm_up", "lean_cache_loads",
           "KERNELS", "merge", "insert_full", "field_pass",
           "closest_approach", "track_kernel", "dot_mode", "FIELD_PARAMS", "TRACK_PARAMS",
           "TRACK_OUT", "fma", "register_fma"]

FIELD_PARAMS = ("r2_min", "prio_slope", "prio_offset", "reach_slope", "path_scale",
                "approach_distance", "approach_gain", "approach_cap", "forget2", "confirm")
"""Order of the entries of :func:`field_pass`'s ``params`` array."""

TRACK_PARAMS = FIELD_PARAMS + ("merge2", "max_count", "merge_distance", "by_goal", "w_d",
                               "near_goal_distance", "adapt", "w_d_fixed", "min_distance",
                               "braking_factor", "dot_fma", "escape_goal_factor")
"""Order of the entries of :func:`track_kernel`'s ``params`` array (:data:`FIELD_PARAMS`
first)."""

TRACK_OUT = ("r_d", "w_d", "goalward", "count")
"""The scalars at the head of :func:`track_kernel`'s ``out`` array; then, D entries each,
the offset to the destination, the goal direction, the heading reference, the push, the
attraction, the field ``v`` and a scratch vector."""

_state: dict[str, Any] = {}


def enabled() -> bool:
    """True when the compiled kernels are used (numba importable, ``APFNAV_JIT`` != 0)."""
    if "on" not in _state:
        on = os.environ.get("APFNAV_JIT", "1").strip() != "0"
        if on:
            try:
                import numba  # noqa: F401
            except ImportError:
                on = False
            except Exception as exc:  # a broken install (e.g. numba too old for numpy)
                warnings.warn(f"apfnav.control.jit: numba does not import ({exc}); using numpy",
                              RuntimeWarning, stacklevel=2)
                on = False
        if on:
            lean_cache_loads()
        _state["on"] = on
    return _state["on"]


def lean_cache_loads() -> bool:
    """Let numba load a kernel from its disk cache without first loading every one of its
    own implementation registries (``target_context.refresh()``: about 0.3 s of imports,
    which only a compilation needs; numba's compiler still refreshes before it compiles).
    The loaded machine code is the same; only the runtime a cached kernel links against
    (numba's NRT and its hash secrets) is initialised first. Any failure of the lean load
    falls back to numba's own (refresh, then load). Installed once per process; returns
    whether it is installed (False when numba's cache class is not the one expected, or
    with the environment variable ``APFNAV_JIT_LEAN=0``)."""
    if "lean" in _state:
        return _state["lean"]
    if os.environ.get("APFNAV_JIT_LEAN", "1").strip() == "0":
        _state["lean"] = False
        return False
    ok = False
    try:
        from numba.core import caching
        from numba.core.runtime import rtsys

        cache_cls = caching.Cache
        full = cache_cls.load_overload
        if getattr(cache_cls, "_load_overload", None) is not None and not getattr(
                full, "_apfnav_lean", False):

            def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
                try:
                    rtsys.initialize(target_context)
                    import numba.cpython.hashing  # noqa: F401  (symbols a kernel may use)

                    with self._guard_against_spurious_io_errors():
                        return self._load_overload(sig, target_context)
                except Exception:  # anything unexpected: numba's own way
                    return full(self, sig, target_context)

            load_overload._apfnav_lean = True  # type: ignore[attr-defined]
            cache_cls.load_overload = load_overload
        ok = True
    except Exception:  # another numba layout: keep numba's own loading
        ok = False
    _state["lean"] = ok
    return ok


def set_enabled(on: bool | None) -> None:
    """Use the kernels (True; needs numba), the numpy code (False), or decide again from
    the environment (None). Controllers and memories constructed afterwards follow it
    (each keeps the choice made when it was constructed)."""
    if on is None:
        _state.pop("on", None)
        return
    if on:
        try:
            import numba  # noqa: F401
        except ImportError as exc:
            raise ImportError(
                'apfnav.control.jit: numba is not installed (pip install ".[fast]" from the '
                'apfnav checkout)'
            ) from exc
        lean_cache_loads()
    _state["on"] = bool(on)


def _compiled() -> tuple[Any, Any, Any, Any, Any]:
    """The compiled (merge, field_pass, insert_full, closest_approach, track), compiled once
    per process."""
    if "kernels" not in _state:
        from numba import njit

        register_fma()
        kernels = tuple(
            njit(cache=True, nogil=True)(f)
            for f in (_merge_py, _field_pass_py, _insert_full_py, _closest_approach_py,
                      _dot_py))
        # the track kernel calls the others: they are resolved as globals when it compiles
        g = globals()
        g["_merge_k"], g["_field_pass_k"], g["_insert_full_k"], _, g["_dot_k"] = kernels
        _state["kernels"] = kernels[:4] + tuple(
            njit(cache=True, nogil=True)(f) for f in (_track_py, _gradient_py))
    return _state["kernels"]


def gradient_kernel() -> Any:
    """The compiled :func:`_gradient_py` (:func:`apfnav.control.field.gradient` for one
    point on float64 arrays), compiled at its first call; None when the kernels are off."""
    return _compiled()[5] if enabled() else None


def dot_mode() -> bool | None:
    """How ``numpy.dot`` of two float64 2- and 3-vectors rounds here: True when it is a
    chain of fused multiply-adds in coordinate order (OpenBLAS's x86-64 kernels), False
    when each product and sum is rounded (a plain loop), None when it is neither (the
    controller then does not use :func:`track_kernel`). Probed once per process on fixed
    vectors where the two differ."""
    if "dot" not in _state:
        rng = np.random.default_rng(20260)
        fused = plain = True
        for dim in (2, 3):
            for _ in range(64):
                a, b = rng.normal(size=dim) * 7.0, rng.normal(size=dim) * 7.0
                ref = float(np.dot(a, b))
                fused &= ref == _dot_chain(a.tolist(), b.tolist(), True)
                plain &= ref == _dot_chain(a.tolist(), b.tolist(), False)
        _state["dot"] = True if fused and not plain else False if plain and not fused else None
    return _state["dot"]


def _dot_chain(a: list[float], b: list[float], fused: bool) -> float:
    """``sum a_i b_i`` from 0.0 in coordinate order, fused or rounded (plain Python)."""
    s = 0.0
    for ai, bi in zip(a, b, strict=True):
        s = fma(ai, bi, s) if fused else s + ai * bi
    return s


def fma(a: float, b: float, c: float) -> float:
    """``a * b + c`` rounded once (a fused multiply-add); compiled, the processor's (or
    libm's) ``fma``."""
    if hasattr(math, "fma"):  # Python >= 3.13
        return math.fma(a, b, c)
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c  # inf / NaN propagate as in a fused multiply-add
    try:
        return float(Fraction(a) * Fraction(b) + Fraction(c))
    except OverflowError:  # beyond the float range: +-inf, as a fused multiply-add gives
        return a * b + c


def register_fma() -> None:
    """Give :func:`fma` its numba implementation, LLVM's ``llvm.fma.f64`` (once a
    process; :mod:`apfnav.sim.jit_raycast` uses the same :func:`fma`)."""
    if _state.get("fma"):
        return
    _state["fma"] = True
    from numba import types
    from numba.extending import intrinsic, overload

    @intrinsic
    def llvm_fma(typingctx, a, b, c):
        sig = types.float64(types.float64, types.float64, types.float64)
        return sig, lambda context, builder, signature, args: builder.fma(*args)

    @overload(fma)
    def _fma_numba(a, b, c):
        return lambda a, b, c: llvm_fma(a, b, c)


# _merge_py: from this many stored entries, and detections, times 3^(D-1) (the runs of
# three cells searched) the nearest-entry search uses the grid; below, building it costs
# more than it saves (measured, compiled: 100 entries x 580 detections in 2D 90 -> 36 us;
# 200 x 10 in 3D 4.6 -> 17 us with the grid, so the scan)
_MERGE_GRID_MIN = 16
_MERGE_GRID_DETECTIONS = 32
KERNELS = ("merge", "field_pass", "insert_full", "closest_approach", "track")
"""The names :func:`warm_up` takes: the four stage kernels, then :func:`track_kernel`."""
OPTIONAL_KERNELS = ("reachable",)
"""Names :func:`warm_up` also takes, never warmed by default: ``"reachable"``, the
kernels of :mod:`apfnav.control.jit_reachable` (``geometry``, ``bounds``, ``score``:
the reachable descent's predicted paths, second bound and scores) and its einsum probe,
for a controller whose descent is reachable."""


def warm_up(kernels: tuple[str, ...] | None = None) -> bool:
    """Compile the kernels now, or load them from numba's disk cache (a no-op without
    numba); returns :func:`enabled`.

    Args:
        kernels: names from :data:`KERNELS` and :data:`OPTIONAL_KERNELS`; None: all of
            :data:`KERNELS`, unless called inside :func:`deferred_warm_up` (a controller
            being built, which then warms only the kernels its step calls).
    """
    if not enabled():
        return False
    if kernels is None:
        if _state.get("defer", 0):
            return True
        kernels = KERNELS
    bad = [k for k in kernels if k not in KERNELS + OPTIONAL_KERNELS]
    if bad:
        raise ValueError(f"kernels: expected names from {KERNELS + OPTIONAL_KERNELS}, "
                         f"got {bad}")
    warm = _state.setdefault("warmed", set())
    todo = [k for k in kernels if k not in warm]
    if not todo:
        return True
    dim = 3  # every array argument has the same numba type in 2D and 3D
    rec = np.zeros((2, dim + 5))
    rec[:, dim] = 1.0
    rec[:, dim + 3] = 1.0
    fixed = np.ones(dim)
    fixed.flags.writeable = False  # a controller's destination is read-only
    for name in todo:
        if name in OPTIONAL_KERNELS:
            load = _optional_warm_ups.get(name)
            if load is None:
                raise ValueError(f"kernels: {name!r} is registered when its module is "
                                 "imported (apfnav.control.jit_reachable); import it first")
            load()
        elif name == "merge":
            merge(rec, 1, np.zeros((1, dim)), 1.0, 0.0, 16.0, np.zeros(1, dtype=np.bool_))
        elif name == "field_pass":
            field_pass(rec, 1, np.ones(dim), np.ones(dim), np.ones(dim),
                       np.ones(len(FIELD_PARAMS)), True, True, np.zeros(dim),
                       np.zeros(2, dtype=np.bool_))
        elif name == "insert_full":
            insert_full(rec.copy(), 1, rec[:1].copy(), np.zeros(dim), fixed, True)
        elif name == "closest_approach":
            closest_approach(np.ones((2, dim)), 1, np.ones((dim, 2)), np.ones(2), np.ones(2),
                             1.0, np.empty((2, 2)), np.empty((2, 1), dtype=np.bool_))
        else:  # the controller's types: a read-only destination, writable everything else
            r = rec.copy()
            r[:, dim + 2] = 1.0
            track_kernel()(r, 1, np.ones((1, dim)), 0.0, np.zeros(dim), fixed, np.ones(dim),
                           True, np.ones(dim), True, False, np.ones(len(TRACK_PARAMS)),
                           np.empty(len(TRACK_OUT) + 7 * dim), np.zeros(4, dtype=np.bool_),
                           np.empty((4, dim)), np.empty(dim))
        warm.add(name)
    return True


def register_warm_up(name: str, load: Callable[[], None]) -> None:
    """Register ``load`` (no arguments) as the warm-up of the optional kernel set ``name``
    (one of :data:`OPTIONAL_KERNELS`): the module that owns those kernels registers it
    when imported (:mod:`apfnav.control.jit_reachable` does, for ``"reachable"``), so this
    module does not import it."""
    if name not in OPTIONAL_KERNELS:
        raise ValueError(f"name: expected one of {OPTIONAL_KERNELS}, got {name!r}")
    _optional_warm_ups[name] = load


_optional_warm_ups: dict[str, Callable[[], None]] = {}
""":func:`register_warm_up`'s loaders, by name."""


class deferred_warm_up:  # noqa: N801  (used as a context manager, like a function)
    """``with deferred_warm_up(): ...``: inside, ``warm_up()`` without names loads nothing
    (a controller builds its memory, obstacle stage and descent in it, then warms only the
    kernels its step calls: :func:`track_kernel` alone for the paper's logic)."""

    def __enter__(self) -> None:
        _state["defer"] = _state.get("defer", 0) + 1

    def __exit__(self, *exc: object) -> None:
        _state["defer"] -= 1


def track_kernel() -> Any:
    """The compiled :func:`_track_py`: one step of the paper's controller (merge,
    insert, forget, weigh, push, braking, destination weight and pull, the field, its
    goal-ward component and its direction) in one call; see
    :meth:`apfnav.AvoidanceController.step`. The dispatcher itself, to be called directly
    (one numba dispatch per step)."""
    return _compiled()[4]


def merge(rec: np.ndarray, n: int, det: np.ndarray, merge2: float, t: float,
          max_count: float, merged: np.ndarray) -> int:
    """Merge detections into the record matrix of an ObstacleMemory, in place.

    Args:
        rec: (capacity, D + 5) record matrix (coordinates, count, last seen, pinned, gain,
            virtual); rows ``[:n]`` are live.
        n: live rows (>= 1).
        det: (k, D) finite detections, m.
        merge2: squared merge distance, m^2.
        t: time, s.
        max_count: cap on the merge count.
        merged: (k,) bool output, True for the detections merged.

    Returns:
        How many detections merged.
    """
    return _compiled()[0](rec, n, det, merge2, t, max_count, merged)


def insert_full(rec: np.ndarray, n: int, new: np.ndarray, position: np.ndarray,
                destination: np.ndarray, by_goal: bool) -> int:
    """Insert the rows ``new`` (k, D + 5) into a full record matrix, keeping the ``capacity``
    most relevant of the ``n + k`` rows in their order (the rule of
    :class:`~apfnav.control.memory.ObstacleMemory`: pinned first, then ahead of the vehicle relative
    to ``destination`` (if ``by_goal``), then nearer; exact ties keep the older row).
    Returns the number of rows kept. A read-only ``position`` or ``destination`` (a
    controller's destination is) is copied first, so one compiled signature serves all."""
    if not position.flags.writeable:
        position = position.copy()
    if not destination.flags.writeable:
        destination = destination.copy()
    return _compiled()[2](rec, n, new, position, destination, by_goal)


def field_pass(rec: np.ndarray, n: int, x: np.ndarray, g: np.ndarray, h: np.ndarray,
               params: np.ndarray, keep_pinned: bool, can_forget: bool, push: np.ndarray,
               drop: np.ndarray) -> int:
    """Forget rule, weights and repulsion over the live rows of a record matrix.

    Args:
        rec, n: as in :func:`merge`.
        x: (D,) vehicle position, m.
        g: (D,) unit direction to the destination.
        h: (D,) unit heading reference.
        params: (len(FIELD_PARAMS),) constants, in :data:`FIELD_PARAMS` order.
        keep_pinned: pinned rows are never forgotten.
        can_forget: False when the destination direction is undefined (at the goal).
        push: (D,) output, ``-sum_i w_i grad P_i`` over the rows kept, 1/m^2.
        drop: (>= n,) bool output, True for the rows to forget (they add no push).

    Returns:
        How many rows are to be forgotten.
    """
    return _compiled()[1](rec, n, x, g, h, params, keep_pinned, can_forget, push, drop)


def closest_approach(flat: np.ndarray, samples: int, points_t: np.ndarray, p2: np.ndarray,
                     r2: np.ndarray, contact2: float, closest2: np.ndarray,
                     hit: np.ndarray) -> None:
    """Squared distances between path samples and stored coordinates, reduced (the kernel
    of :func:`apfnav.control.descent.reachable.path_costs`; D = 2 or 3).

    Each squared distance is ``(-2 p.q + |p|^2) + |q|^2`` with ``p.q`` summed by fused
    multiply-adds in coordinate order; the minima propagate NaN, as numpy's do.

    Args:
        flat: (K S, D) C-contiguous path samples, ``samples`` per path in path order, m.
        samples: S, samples per path.
        points_t: (D, M) C-contiguous coordinates (transposed), m.
        p2: (K S,) ``|p|^2`` of the samples, m^2.
        r2: (M,) ``|q|^2`` of the coordinates, m^2.
        contact2: squared contact distance, m^2.
        closest2: (K, M) output: each path's smallest squared distance to each
            coordinate, m^2.
        hit: (K, S) bool output: the smallest squared distance of the sample to a
            coordinate is below ``contact2``.
    """
    _compiled()[3](flat, samples, points_t, p2, r2, contact2, closest2, hit)


# -- the kernels, as plain Python (numba compiles them; they also run uncompiled) ---------
def _merge_py(rec, n, det, merge2, t, max_count, merged):  # pragma: no cover - compiled
    k, D = det.shape
    nearest = np.empty(k, np.int64)
    hits = 0
    # The nearest entry of each detection, where it is closer than the merge distance
    # (elsewhere it is not used): over the entries of the 3^D grid cells around the
    # detection's, cells of side the merge distance (+1e-4, beyond every rounding: an
    # entry whose computed squared distance is below merge2 lies in them), the lowest
    # index among equal distances, as the scan over every entry gives. The scan itself
    # for few entries or coordinates too large (or not finite) for exact cell indices.
    cell = math.sqrt(merge2) * (1.0 + 1e-4)
    runs3 = 3 ** (D - 1)
    grid = (n >= _MERGE_GRID_MIN * runs3 and k >= _MERGE_GRID_DETECTIONS * runs3
            and cell > 0.0 and cell < np.inf)
    if grid:
        inv = 1.0 / cell
        ce = np.empty((n, D), np.int64)
        lo = np.empty(D, np.int64)
        hi = np.empty(D, np.int64)
        for j in range(n):
            for d in range(D):
                v = rec[j, d] * inv
                if not abs(v) < 1e8:
                    grid = False
                    break
                c = np.int64(math.floor(v))
                ce[j, d] = c
                if j == 0 or c < lo[d]:
                    lo[d] = c
                if j == 0 or c > hi[d]:
                    hi[d] = c
            if not grid:
                break
    if grid:
        span = 1.0
        for d in range(D):
            span *= float(hi[d] - lo[d] + 3)
        grid = span < 4e18  # the keys fit in int64
    if grid:
        stride = np.empty(D, np.int64)
        size = 1
        for d in range(D - 1, -1, -1):
            stride[d] = size
            size *= hi[d] - lo[d] + 3  # a padding cell each side: the neighbours' keys
        keys = np.empty(n, np.int64)
        for j in range(n):
            key = 0
            for d in range(D):
                key += (ce[j, d] - lo[d] + 1) * stride[d]
            keys[j] = key
        # entries by key (a bottom-up merge sort: numpy's argsort and searchsorted would
        # make a cache load import numba's array-math registries, ~0.3 s)
        order = np.arange(n)
        tmp = np.empty(n, np.int64)
        width = 1
        while width < n:
            for left in range(0, n, 2 * width):
                mid = min(left + width, n)
                right = min(left + 2 * width, n)
                i, j, o = left, mid, left
                while i < mid and j < right:
                    if keys[order[j]] < keys[order[i]]:
                        tmp[o] = order[j]
                        j += 1
                    else:
                        tmp[o] = order[i]
                        i += 1
                    o += 1
                while i < mid:
                    tmp[o] = order[i]
                    i += 1
                    o += 1
                while j < right:
                    tmp[o] = order[j]
                    j += 1
                    o += 1
            order, tmp = tmp, order
            width *= 2
        sk = np.empty(n, np.int64)
        for i in range(n):
            sk[i] = keys[order[i]]
        cd = np.empty(D, np.int64)
        for a in range(k):
            best = np.inf
            bj = 0
            inside = True
            for d in range(D):
                v = det[a, d] * inv
                if not abs(v) < 1e8:
                    inside = False
                    break
                c = np.int64(math.floor(v))
                if c < lo[d] - 1 or c > hi[d] + 1:  # no entry in a neighbouring cell
                    inside = False
                    break
                cd[d] = c - lo[d] + 1
            if inside:
                # the 3^(D-1) runs of 3 consecutive keys (the last axis has stride 1)
                runs = 1
                for _ in range(D - 1):
                    runs *= 3
                for r in range(runs):
                    key = 0
                    ok = True
                    rr = r
                    for d in range(D - 1):
                        c = cd[d] + rr % 3 - 1
                        rr //= 3
                        if c < 0 or c > hi[d] - lo[d] + 2:
                            ok = False
                        key += c * stride[d]
                    if not ok:
                        continue
                    key += cd[D - 1]
                    i0, hi0 = 0, n  # the first sorted key >= key - 1
                    while i0 < hi0:
                        mid = (i0 + hi0) // 2
                        if sk[mid] < key - 1:
                            i0 = mid + 1
                        else:
                            hi0 = mid
                    i1 = i0
                    while i1 < n and sk[i1] <= key + 1:
                        i1 += 1
                    for i in range(i0, i1):
                        j = order[i]
                        s = 0.0
                        for d in range(D):
                            q = det[a, d] - rec[j, d]
                            s += q * q
                        if s < best or (s == best and j < bj):
                            best = s
                            bj = j
            nearest[a] = bj
            merged[a] = best < merge2
            if merged[a]:
                hits += 1
    else:
        for a in range(k):
            best = np.inf
            bj = 0
            for j in range(n):
                s = 0.0
                for d in range(D):
                    q = det[a, d] - rec[j, d]
                    s += q * q
                if s < best:
                    best = s
                    bj = j
            nearest[a] = bj
            merged[a] = best < merge2
            if merged[a]:
                hits += 1
    if hits == 0:
        return 0
    count = np.zeros(n, np.int64)
    unique = True
    for a in range(k):
        if merged[a]:
            count[nearest[a]] += 1
            if count[nearest[a]] > 1:
                unique = False
    if unique:  # each merged detection has its own entry: the running mean
        for a in range(k):
            if merged[a]:
                j = nearest[a]
                c1 = rec[j, D] + 1.0
                for d in range(D):
                    rec[j, d] += (det[a, d] - rec[j, d]) / c1
                rec[j, D] = min(c1, max_count)
                rec[j, D + 1] = t
        return hits
    sums = np.zeros((n, D))
    for a in range(k):
        if merged[a]:
            for d in range(D):
                sums[nearest[a], d] += det[a, d]
    for j in range(n):
        if count[j]:
            c = rec[j, D]
            h = float(count[j])
            for d in range(D):
                rec[j, d] = (c * rec[j, d] + sums[j, d]) / (c + h)
            rec[j, D] = min(c + h, max_count)
            rec[j, D + 1] = t
    return hits


def _field_pass_py(rec, n, x, g, h, params, keep_pinned, can_forget, push,
                   drop):  # pragma: no cover - compiled
    D = x.shape[0]
    r2_min, prio_slope, prio_offset, reach_slope = params[0], params[1], params[2], params[3]
    path_scale, approach_distance, approach_gain = params[4], params[5], params[6]
    approach_cap, forget2, confirm = params[7], params[8], params[9]
    for d in range(D):
        push[d] = 0.0
    dropped = 0
    for i in range(n):
        d2 = 0.0
        along = 0.0
        toward = 0.0
        for d in range(D):
            o = rec[i, d] - x[d]
            d2 += o * o
            along += o * g[d]
            toward += o * h[d]
        if (can_forget and along < 0.0 and d2 > forget2
                and not (keep_pinned and rec[i, D + 2] > 0.5)):
            drop[i] = True
            dropped += 1
            continue
        drop[i] = False
        if rec[i, D] < confirm:  # not confirmed yet (ControllerConfig.confirm_hits)
            continue
        r2 = max(d2, r2_min)
        r = np.sqrt(r2)
        inv_r = 1.0 / r
        cos = toward * inv_r
        w = cos * prio_slope + prio_offset
        w *= max(min(r * reach_slope + 4.0, 1.0), 0.0)
        ahead_on_line = max(along, 0.0)
        w /= max(r2 - ahead_on_line * ahead_on_line, 0.0) * path_scale + 1.0
        if approach_gain > 0.0:
            rise = min(max(inv_r * approach_distance - 1.0, 0.0), approach_cap)
            a = max(cos, 0.0)
            w *= a * a * rise * approach_gain + 1.0
        w *= rec[i, D + 3]
        c = inv_r * inv_r * inv_r * w
        for d in range(D):
            push[d] -= c * (rec[i, d] - x[d])
    return dropped


def _insert_full_py(rec, n, new, position, destination, by_goal):  # pragma: no cover
    cap = rec.shape[0]
    D = position.shape[0]
    total = n + new.shape[0]
    rows = np.empty((total, rec.shape[1]))
    rows[:n] = rec[:n]
    rows[n:] = new
    dist2 = np.empty(total)
    rank = np.ones(total)
    for i in range(total):
        s = 0.0
        along = 0.0
        for d in range(D):
            o = rows[i, d] - position[d]
            s += o * o
            along += o * (destination[d] - position[d])
        dist2[i] = s
        if by_goal and along < 0.0:
            rank[i] = 2.0
        if rows[i, D + 2] > 0.5:
            rank[i] = 0.0
    # lexicographic (rank, dist2), stable: a stable sort by the minor key, then the major
    order = np.argsort(dist2, kind="mergesort")
    order = order[np.argsort(rank[order], kind="mergesort")]
    keep = np.sort(order[: min(cap, total)])
    m = keep.shape[0]
    for i in range(m):
        rec[i] = rows[keep[i]]
    return m


def _closest_approach_py(flat, samples, points_t, p2, r2, contact2, closest2,
                         hit):  # pragma: no cover - compiled
    """:func:`closest_approach`, as plain Python (the arguments are its own)."""
    n, D = flat.shape
    M = points_t.shape[1]
    q0, q1, q2 = points_t[0], points_t[1], points_t[D - 1]
    for k in range(n // samples):
        c = closest2[k]
        for m in range(M):
            c[m] = np.inf
        for s in range(samples):
            i = k * samples + s
            a0, a1, a2, p2_i = flat[i, 0], flat[i, 1], flat[i, D - 1], p2[i]
            near = 0
            n_nan = 0
            for m in range(M):
                dot = fma(a1, q1[m], a0 * q0[m])
                if D == 3:
                    dot = fma(a2, q2[m], dot)
                v = (dot * -2.0 + p2_i) + r2[m]
                cm = c[m]
                c[m] = v if (v < cm or v != v) else cm  # NaN sticks, as in np.minimum
                near += v < contact2
                n_nan += v != v
            hit[k, s] = n_nan == 0 and near > 0  # the row's minimum (NaN if any) < contact2


def _dot_py(a, b, fused):  # pragma: no cover - compiled
    """``numpy.dot`` of two float64 vectors as :func:`dot_mode` found it rounds."""
    s = 0.0
    for i in range(a.shape[0]):
        s = fma(a[i], b[i], s) if fused else s + a[i] * b[i]
    return s


def _track_py(rec, n, det, t, x, dest, last, has_last, vel, has_vel, escaping, prm, out,
              flags, work, d_out):  # pragma: no cover - compiled
    """One step of :class:`~apfnav.AvoidanceController` on the record matrix of its memory
    (``step`` with the gradient descent, the compiled obstacle pass and no speed control, up
    to the deadlock monitor), the same formulas in the same order.

    Args:
        rec, n: as in :func:`merge` (``n`` may be 0).
        det: (k, D) detections (rows with NaN or inf are dropped here), m.
        t: time, s.
        x: (D,) vehicle position; dest: (D,) destination, m.
        last: (D,) the last command (used when ``has_last``).
        vel: (D,) the vehicle's velocity, m/s (used when ``has_vel``).
        escaping: in Figure 3's escape: "ahead" is the goal direction, pinned coordinates
            are kept, no braking turn, the destination weight lowered; ``goalward`` and
            ``d_out`` are then not the step's (the escape's vector is formed after).
        prm: (len(TRACK_PARAMS),) constants in :data:`TRACK_PARAMS` order.
        out: (4 + 7 D,) output, :data:`TRACK_OUT` then the vectors (and D of scratch).
        flags: (>= max(capacity, k),) bool scratch.
        work: (>= k, D) scratch for the detections kept (nothing is allocated unless the
            memory is full and detections are to be inserted).
        d_out: (D,) output: the commanded unit direction.

    Returns:
        The number of stored coordinates after the step.
    """
    D = x.shape[0]
    fused = prm[20] > 0.5
    rel = out[4:4 + D]
    g = out[4 + D:4 + 2 * D]
    h = out[4 + 2 * D:4 + 3 * D]
    push = out[4 + 3 * D:4 + 4 * D]
    attract = out[4 + 4 * D:4 + 5 * D]
    v = out[4 + 5 * D:4 + 6 * D]
    # the goal geometry (ControllerBase._goal_geometry)
    for i in range(D):
        rel[i] = dest[i] - x[i]
    r = np.sqrt(_dot_k(rel, rel, fused))
    if r > 1e-12:
        inv = 1.0 / r
        for i in range(D):
            g[i] = rel[i] * inv
    else:
        for i in range(D):
            g[i] = last[i] if has_last else (1.0 if i == 0 else 0.0)
    # the heading reference (motion.heading_reference with the last command or g)
    moving = False
    if has_vel and not escaping:
        nv = np.sqrt(_dot_k(vel, vel, fused))
        if nv > 1e-6 and np.isfinite(nv):
            for i in range(D):
                h[i] = vel[i] / nv
            moving = True
    if escaping:
        for i in range(D):
            h[i] = g[i]
    elif not moving:
        for i in range(D):
            h[i] = last[i] if has_last else g[i]
    # 1. the stored coordinate list (ObstacleMemory.add)
    k = det.shape[0]
    finite = 0
    for a in range(k):
        ok = True
        for i in range(D):
            if not np.isfinite(det[a, i]):
                ok = False
        finite += ok
    if finite < k:  # a sensor's no-returns: dropped
        keep = work[:finite]
        j = 0
        for a in range(k):
            ok = True
            for i in range(D):
                if not np.isfinite(det[a, i]):
                    ok = False
            if ok:
                keep[j] = det[a]
                j += 1
        det = keep
        k = finite
    if k and n:
        merged = flags[:k]
        hits = _merge_k(rec, n, det, prm[10], t, prm[11], merged)
        if hits == k:
            k = 0
        elif hits:
            rest = work[:k - hits]  # (in place when det is work already: j <= a)
            j = 0
            for a in range(k):
                if not merged[a]:
                    rest[j] = det[a]
                    j += 1
            det = rest
            k = k - hits
    if k:
        md = prm[12]
        use = flags[:k]  # thin to one per merge cube (the first in input order wins)
        m = k
        for a in range(k):
            use[a] = True
            if k > 1:
                for b in range(a):
                    if use[b]:
                        same = True
                        for i in range(D):
                            if np.floor(det[a, i] / md) != np.floor(det[b, i] / md):
                                same = False
                                break
                        if same:
                            use[a] = False
                            m -= 1
                            break
        cap = rec.shape[0]
        if n + m > cap:
            new = np.empty((m, D + 5))
            j = 0
            for a in range(k):
                if use[a]:
                    for i in range(D):
                        new[j, i] = det[a, i]
                    new[j, D], new[j, D + 1], new[j, D + 2] = 1.0, t, 0.0
                    new[j, D + 3], new[j, D + 4] = 1.0, 0.0
                    j += 1
            n = _insert_full_k(rec, n, new, x, dest, prm[13] > 0.5)
        else:
            for a in range(k):
                if use[a]:
                    for i in range(D):
                        rec[n, i] = det[a, i]
                    rec[n, D], rec[n, D + 1], rec[n, D + 2] = 1.0, t, 0.0
                    rec[n, D + 3], rec[n, D + 4] = 1.0, 0.0
                    n += 1
    # 2. forget, weigh and push (obstacles.CompiledObstacles.update)
    for i in range(D):
        push[i] = 0.0
    if n:
        drop = flags[:n]
        if _field_pass_k(rec, n, x, g, h, prm[:10], escaping, r > 1e-12, push, drop):
            j = 0
            for a in range(n):
                if not drop[a]:
                    if j != a:
                        rec[j] = rec[a]
                    j += 1
            n = j
        if n == 0:
            for i in range(D):
                push[i] = 0.0
    bf = prm[19]
    if n and bf < 1.0 and not escaping:  # obstacles.steer_instead_of_braking
        brake = _dot_k(push, h, fused)
        if brake < 0.0:
            moved = (1.0 - bf) * brake
            side = out[4 + 6 * D:4 + 7 * D]
            for i in range(D):
                side[i] = push[i] - brake * h[i]
            ns = np.sqrt(_dot_k(side, side, fused))
            if ns > 1e-9 * -brake:
                for i in range(D):
                    side[i] = side[i] / ns
            elif D == 2:  # deadlock.perpendicular_basis(h)[0], left of the heading
                side[0] = -h[1]
                side[1] = h[0]
            else:  # np.cross((0, 0, 1), h), normalised, else +y
                side[0] = 0.0 * h[2] - 1.0 * h[1]
                side[1] = 1.0 * h[0] - 0.0 * h[2]
                side[2] = 0.0 * h[1] - 0.0 * h[0]
                nl = np.sqrt(_dot_k(side, side, fused))
                if nl > 1e-9:
                    for i in range(D):
                        side[i] = side[i] / nl
                else:
                    side[0], side[1], side[2] = 0.0, 1.0, 0.0
            for i in range(D):
                push[i] = push[i] - moved * h[i] - moved * side[i]
    # 3. the destination weight (weights.destination_weight) and pull (field.attraction)
    if prm[16] > 0.5:
        rr = r if r > prm[15] else prm[15]
        w_d = prm[14] * rr * rr
    else:
        w_d = prm[17]
    if escaping:
        w_d *= prm[21]
    rc = prm[18] if prm[18] > r else r
    c = w_d / (rc * rc * rc)
    for i in range(D):
        attract[i] = c * rel[i]
        v[i] = attract[i] + push[i]
    # 4. the gradient descent: the field as it is; its goal-ward part and its direction
    out[0], out[1], out[2], out[3] = r, w_d, _dot_k(v, g, fused), n
    nn = np.sqrt(_dot_k(v, v, fused))
    if nn > 1e-12 and np.isfinite(nn):
        inv = 1.0 / nn
        for i in range(D):
            d_out[i] = v[i] * inv
    else:
        for i in range(D):
            d_out[i] = last[i] if has_last else g[i]
    return n


def _gradient_py(x, obs, dest, w, scalar_w, w_all, w_d, r_min,
                 out):  # pragma: no cover - compiled
    """``field.gradient`` at one point ``x`` (D,) = 2 or 3, ``obs`` (M, D), M >= 1,
    ``dest`` (D,), weights ``w`` (M,) (or ``w_all`` for all when ``scalar_w``), into
    ``out`` (D,); in the order of numpy's ``einsum`` loops (a squared norm sums coordinates
    0 and 2 first in 3D; the weighted sum over the obstacles runs in their order). Returns
    False, ``out`` untouched, for shapes it does not cover."""
    D = x.shape[0]
    M = obs.shape[0]
    if (D != 2 and D != 3) or M == 0 or obs.shape[1] != D or dest.shape[0] != D or (
            out.shape[0] != D or (not scalar_w and w.shape[0] != M)):
        return False
    rel = np.empty(D)
    for d in range(D):
        out[d] = 0.0
    for m in range(M):
        for d in range(D):
            rel[d] = x[d] - obs[m, d]
        if D == 3:
            s = (rel[0] * rel[0] + rel[2] * rel[2]) + rel[1] * rel[1]
        else:
            s = rel[0] * rel[0] + rel[1] * rel[1]
        r = np.sqrt(s)
        rc = r if (r > r_min or r != r) else r_min  # np.maximum: NaN propagates
        c = (w_all if scalar_w else w[m]) * (1.0 / (rc * rc * rc))
        for d in range(D):
            out[d] += c * rel[d]
    for d in range(D):
        rel[d] = x[d] - dest[d]
        out[d] = -out[d]
    if D == 3:
        s = (rel[0] * rel[0] + rel[2] * rel[2]) + rel[1] * rel[1]
    else:
        s = rel[0] * rel[0] + rel[1] * rel[1]
    r = np.sqrt(s)
    rc = r if (r > r_min or r != r) else r_min
    c = w_d * (1.0 / (rc * rc * rc))
    for d in range(D):
        out[d] = out[d] + c * rel[d]
    return True


# uncompiled, the track kernel calls the plain-Python kernels (_compiled() rebinds these)
_merge_k, _field_pass_k, _insert_full_k = _merge_py, _field_pass_py, _insert_full_py
_dot_k = _dot_py
