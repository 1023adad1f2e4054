"""The stored obstacle coordinate list of the paper's section 3.

The controller keeps at most ``capacity`` obstacle coordinates (world frame, m) in an
array ``(M, D)``. Each control step:

1. **Merge** (:meth:`ObstacleMemory.add`): a detection closer than ``merge_distance`` to a
   stored entry is merged into the nearest one (the entry becomes the running mean of the
   detections it absorbed, its own mass capped at :data:`MAX_MERGE_COUNT`, and its
   ``last_seen`` time is refreshed). The remaining detections are thinned to at most one per
   cube of side ``merge_distance`` (the first in input order wins) and inserted.
2. **Capacity**: when inserting would exceed ``capacity``, the least relevant unpinned
   entries are dropped, old and new alike. Relevance rule (``relevance = "goal"``, the
   default): an entry *behind* the vehicle relative to the destination
   (``(p - x) . (x_d - x) < 0``) is less relevant than any entry ahead; among equals, the
   one farther from the vehicle is less relevant; exact ties keep the older entry. With
   ``relevance = "distance"`` only the distance counts (a vehicle that backs away from the
   destination, e.g. in an escape, keeps the obstacles it is backing towards). Pinned
   entries are never dropped (if everything is pinned the new detections are dropped
   instead).
3. **Forget** (:meth:`ObstacleMemory.forget`): an unpinned entry behind the vehicle
   relative to the destination and farther than ``forget_distance`` from it is an obstacle
   already avoided, and is removed.

Pinning (:meth:`ObstacleMemory.pin_near`) keeps the approaching obstacle stored during a
deadlock escape (paper Figure 3); when the escape ends the seen entries are unpinned
(:meth:`ObstacleMemory.unpin_seen`), the virtual obstacle at the deadlock point stays.
Everything is deterministic and array-backed: one record
matrix ``(capacity, D + 5)`` holds, per row, the coordinate, the merge count, the time last
seen, the pinned flag, the weight gain and the virtual flag (an entry stored by
:meth:`ObstacleMemory.pin_point`, not seen by the sensor), so a compaction is a single
array operation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from apfnav.control import jit
from apfnav.errors import ConfigError

__all__ = ["ObstacleMemory", "MAX_MERGE_COUNT", "warm_up_thinning"]

MAX_MERGE_COUNT = 16
"""Cap on the mass of an entry in its running mean: a new hit always moves it by >= 1/17."""

_THIN: dict[str, Any] = {}


def _first_per_cell_py(points: np.ndarray, merge_distance: float
                       ) -> np.ndarray:  # pragma: no cover - compiled
    """:meth:`ObstacleMemory._first_per_cell` of (k, D) points, k >= 1, compiled: the same
    cube indices (``floor(p / merge_distance)``), the same mixed-radix keys and the first
    point of each key by a stable sort, as ``numpy.unique(..., return_index=True)``
    finds them; sorted indices (int64)."""
    k, D = points.shape
    cells = np.empty((k, D), np.int64)
    for i in range(k):
        for d in range(D):
            cells[i, d] = np.int64(np.floor(points[i, d] / merge_distance))
    key = np.zeros(k, np.int64)
    for d in range(D):
        lo = cells[0, d]
        hi = cells[0, d]
        for i in range(k):
            lo = min(lo, cells[i, d])
            hi = max(hi, cells[i, d])
        span = hi - lo + 1
        for i in range(k):
            key[i] = (cells[i, d] - lo) if d == 0 else key[i] * span + (cells[i, d] - lo)
    order = np.argsort(key, kind="mergesort")
    first = np.empty(k, np.int64)
    m = 0
    for j in range(k):
        if j == 0 or key[order[j]] != key[order[j - 1]]:
            first[m] = order[j]
            m += 1
    return np.sort(first[:m])


def _thin_kernel() -> Any:
    """The compiled :func:`_first_per_cell_py` (compiled, or loaded from numba's disk
    cache, at the first call)."""
    k = _THIN.get("kernel")
    if k is None:
        from numba import njit

        k = njit(cache=True, nogil=True)(_first_per_cell_py)
        k(np.zeros((2, 2)), 1.0)  # the one signature used (float64 C arrays, 2D and 3D)
        _THIN["kernel"] = k
    return k


def warm_up_thinning() -> bool:
    """Load the compiled thinning kernel of :meth:`ObstacleMemory.add` now (a memory built
    alone does; a controller's lookahead descent and speed control, whose steps add to
    the memory stage by stage, do when built; otherwise the first thinning of more than
    32 detections loads it); False when the kernels are off."""
    if not jit.enabled():
        return False
    _thin_kernel()
    return True

class ObstacleMemory:
    """Fixed-capacity, array-backed list of stored obstacle coordinates.

    Args:
        dimension: 2 or 3.
        capacity: maximum number of stored coordinates (>= 1).
        merge_distance: detections closer than this (m) to an entry merge into it (> 0).
        forget_distance: entries behind the vehicle and farther than this (m) are
            forgotten (> 0; ``inf`` never forgets).
        relevance: ``"goal"`` or ``"distance"``, the capacity rule (module docstring).
        use_jit: run the merge and the capacity rule as compiled kernels
            (:mod:`apfnav.control.jit`); ``None``: if :func:`apfnav.control.jit.enabled` says so
            when the
            memory is created (the kernels are then compiled here, not in a step).
    """

    def __init__(
        self, dimension: int, capacity: int, merge_distance: float, forget_distance: float,
        relevance: str = "goal", use_jit: bool | None = None,
    ) -> None:
        if dimension not in (2, 3):
            raise ConfigError(f"dimension: expected 2 or 3, got {dimension!r}")
        if isinstance(capacity, bool) or not (
            isinstance(capacity, int | np.integer) and capacity >= 1
        ):
            raise ConfigError(f"capacity: expected an integer >= 1, got {capacity!r}")
        if not (merge_distance > 0 and np.isfinite(merge_distance)):
            raise ConfigError(
                f"merge_distance: expected a finite value > 0, got {merge_distance!r}"
            )
        if not forget_distance > 0:
            raise ConfigError(f"forget_distance: expected > 0, got {forget_distance!r}")
        if relevance not in ("goal", "distance"):
            raise ConfigError(f"relevance: expected 'goal' or 'distance', got {relevance!r}")
        self.relevance = relevance
        self.dimension = D = int(dimension)
        self.capacity = int(capacity)
        self.merge_distance = float(merge_distance)
        self.forget_distance = float(forget_distance)
        self._forget2 = self.forget_distance**2
        self._merge2 = self.merge_distance**2
        self._jit = jit.enabled() if use_jit is None else bool(use_jit)
        if self._jit:
            jit.warm_up()
            if not jit._state.get("defer"):  # built alone, not inside a controller's set-up
                _thin_kernel()
        self._rec = np.zeros((self.capacity, D + 5))
        self._C, self._T, self._P, self._G, self._V = D, D + 1, D + 2, D + 3, D + 4  # columns
        self._n = 0

    # -- views -------------------------------------------------------------------------
    def __len__(self) -> int:
        return self._n

    def _column(self, col: slice | int) -> np.ndarray:
        v = self._rec[: self._n, col]
        v.flags.writeable = False
        return v

    @property
    def points(self) -> np.ndarray:
        """(M, D) stored coordinates, m (a read-only view; copy before keeping it)."""
        return self._column(slice(0, self.dimension))

    def offsets_from(self, position: np.ndarray) -> np.ndarray:
        """(M, D) stored coordinates minus ``position`` (D,), m (a new array)."""
        return self._rec[: self._n, : self.dimension] - position

    @property
    def uses_jit(self) -> bool:
        """Whether this memory runs the compiled kernels (fixed when it was constructed)."""
        return self._jit

    @property
    def record_matrix(self) -> np.ndarray:
        """The (capacity, D + 5) record matrix itself (rows ``[:len(self)]`` live; columns:
        coordinates, merge count, time last seen, pinned, gain, virtual), for compiled
        kernels (:mod:`apfnav.control.jit`). Do not resize it."""
        return self._rec

    def discard(self, drop: np.ndarray) -> None:
        """Remove the entries where the (M,) bool mask ``drop`` is True (order kept)."""
        self._compact(~np.asarray(drop, dtype=bool))

    @property
    def pinned(self) -> np.ndarray:
        """(M,) bool, True for pinned entries."""
        return self._rec[: self._n, self._P] > 0.5

    @property
    def virtual(self) -> np.ndarray:
        """(M,) bool, True for virtual entries (stored by :meth:`pin_point`)."""
        return self._rec[: self._n, self._V] > 0.5

    @property
    def counts(self) -> np.ndarray:
        """(M,) detections each entry has absorbed (capped at :data:`MAX_MERGE_COUNT`;
        virtual entries hold the cap), read-only view."""
        return self._column(self._C)

    @property
    def gains(self) -> np.ndarray:
        """(M,) weight multiplier of each entry: 1 for detections, more for virtual ones."""
        return self._column(self._G)

    @property
    def last_seen(self) -> np.ndarray:
        """(M,) time each entry was last detected, s (read-only view)."""
        return self._column(self._T)

    def reset(self) -> None:
        """Forget everything."""
        self._n = 0

    # -- update ------------------------------------------------------------------------
    def add(
        self, detections: np.ndarray, t: float, position: np.ndarray, destination: np.ndarray
    ) -> None:
        """Merge or insert finite world-frame detections ``(N, D)`` seen at time ``t`` (s).

        ``position`` and ``destination`` (D,) define relevance when the list is full.
        """
        k = detections.shape[0]
        if k == 0:
            return
        n, D = self._n, self.dimension
        if n and self._jit:
            if not (detections.dtype == np.float64 and detections.flags.c_contiguous
                    and detections.flags.writeable):  # the kernel's compiled array type
                detections = np.array(detections, dtype=np.float64, order="C")
            merged = np.empty(k, dtype=np.bool_)
            hits = jit.merge(self._rec, n, detections, self._merge2, t,
                             float(MAX_MERGE_COUNT), merged)
            if hits == k:
                return
            if hits:
                detections = detections[~merged]
                k = detections.shape[0]
        elif n:
            rec = self._rec[:n]
            diff = detections[:, None, :] - rec[None, :, :D]
            d2 = np.einsum("nmd,nmd->nm", diff, diff)
            nearest = d2.argmin(axis=1)
            merged = d2[np.arange(k), nearest] < self._merge2
            hits = np.count_nonzero(merged)
            if hits:
                every = hits == k
                j = nearest if every else nearest[merged]
                det = detections if every else detections[merged]
                jl = j.tolist()
                if len(set(jl)) == len(jl):
                    # common case: each merged detection has its own entry
                    rows = rec[j]
                    c1 = rows[:, D] + 1.0
                    rows[:, :D] += (det - rows[:, :D]) / c1[:, None]
                    np.minimum(c1, MAX_MERGE_COUNT, out=rows[:, D])
                    rows[:, D + 1] = t
                    rec[j] = rows
                else:
                    sums = np.zeros((n, D))
                    np.add.at(sums, j, det)
                    counts = np.bincount(j, minlength=n)
                    idx = np.flatnonzero(counts)
                    c, h = rec[idx, D], counts[idx]
                    rec[idx, :D] = (c[:, None] * rec[idx, :D] + sums[idx]) / (c + h)[:, None]
                    rec[idx, D] = np.minimum(c + h, MAX_MERGE_COUNT)
                    rec[j, D + 1] = t
                if every:
                    return
                detections = detections[~merged]
                k = detections.shape[0]
        if k > 1:  # thin to one per merge cube (first in input order wins)
            detections = detections[self._first_per_cell(detections)]
            k = detections.shape[0]
        new = np.empty((k, D + 5))
        new[:, :D] = detections
        new[:, D:] = (1.0, t, 0.0, 1.0, 0.0)
        if n + k > self.capacity:
            if self._jit:
                self._n = jit.insert_full(
                    self._rec, n, new, np.ascontiguousarray(position, dtype=np.float64),
                    np.ascontiguousarray(destination, dtype=np.float64),
                    self.relevance == "goal")
            else:
                self._insert_full(new, position, destination)
        else:
            self._rec[n : n + k] = new
            self._n = n + k

    def _first_per_cell(self, points: np.ndarray) -> np.ndarray:
        """Sorted indices of the first point in each cube of side ``merge_distance``."""
        if points.shape[0] <= 32:  # a sonar's few returns: a dict of cube indices is cheaper
            first: dict[tuple[float, ...], int] = {}
            for i, cell in enumerate(np.floor(points / self.merge_distance).tolist()):
                first.setdefault(tuple(cell), i)
            return np.fromiter(first.values(), dtype=np.intp, count=len(first))
        if (self._jit and points.dtype == np.float64 and points.flags.c_contiguous
                and points.flags.writeable):  # the kernel's one compiled array type
            return _thin_kernel()(points, self.merge_distance)
        cells = np.floor(points / self.merge_distance).astype(np.int64)
        cells -= cells.min(axis=0)
        span = cells.max(axis=0) + 1
        key = cells[:, 0]
        for d in range(1, self.dimension):  # exact mixed-radix key of the cube
            key = key * span[d] + cells[:, d]
        _, first = np.unique(key, return_index=True)
        first.sort()
        return first

    def _insert_full(self, new: np.ndarray, position: np.ndarray, destination: np.ndarray) -> None:
        D = self.dimension
        rec = np.concatenate([self._rec[: self._n], new])
        rel = rec[:, :D] - position
        dist2 = np.einsum("md,md->m", rel, rel)
        rank = np.ones(rec.shape[0])  # pinned 0, then ahead 1, then behind 2
        if self.relevance == "goal":
            rank[rel @ (destination - position) < 0.0] = 2.0
        rank[rec[:, D + 2] > 0.5] = 0.0
        # by rank, then distance; lexsort is stable: exact ties keep the older entry
        keep = np.sort(np.lexsort((dist2, rank))[: self.capacity])
        m = keep.shape[0]
        self._rec[:m] = rec[keep]
        self._n = m

    def forget(
        self,
        position: np.ndarray,
        destination: np.ndarray,
        *,
        keep_pinned: bool = True,
        offsets: np.ndarray | None = None,
        dist2: np.ndarray | None = None,
        along: np.ndarray | None = None,
    ) -> np.ndarray:
        """Remove entries behind the vehicle and farther than ``forget_distance``.

        Pinned entries are kept unless ``keep_pinned`` is False (the controller passes
        False once an escape is over, so that a passed obstacle is forgotten as usual).
        The caller may pass what it has already computed: ``offsets`` (M, D), the stored
        points minus ``position``; ``dist2`` (M,), their squared norms; ``along`` (M,),
        their projections on the direction to ``destination`` (any positive multiple).
        Returns the (M_old,) bool mask of the entries kept (old order).
        """
        n = self._n
        if n == 0:
            return np.zeros(0, dtype=bool)
        if along is None or dist2 is None:
            rel = self._rec[:n, : self.dimension] - position if offsets is None else offsets
            if dist2 is None:
                dist2 = np.einsum("md,md->m", rel, rel)
            if along is None:
                along = rel @ (destination - position)
        drop = along < 0.0
        drop &= dist2 > self._forget2
        if np.count_nonzero(drop):
            if keep_pinned:
                drop &= self._rec[:n, self._P] < 0.5
            keep = ~drop
            if not keep.all():
                self._compact(keep)
            return keep
        return ~drop

    def _compact(self, keep: np.ndarray) -> None:
        rows = self._rec[: self._n][keep]
        m = rows.shape[0]
        self._rec[:m] = rows
        self._n = m

    # -- pinning -----------------------------------------------------------------------
    def pin_near(self, position: np.ndarray, radius: float) -> int:
        """Pin every entry within ``radius`` (m) of ``position``; returns how many are pinned."""
        n = self._n
        if n:
            rel = self._rec[:n, : self.dimension] - position
            near = np.einsum("md,md->m", rel, rel) <= radius * radius
            self._rec[:n, self._P][near] = 1.0
        return int((self._rec[:n, self._P] > 0.5).sum())

    def unpin_seen(self) -> int:
        """Unpin the entries the sensor saw (virtual ones stay pinned), as an escape ends:
        they compete for capacity and are forgotten as any other again, so a full memory
        cannot refuse what the sensor sees next. Returns how many stay pinned."""
        n = self._n
        if n:
            seen = self._rec[:n, self._V] < 0.5
            self._rec[:n, self._P][seen] = 0.0
        return int((self._rec[:n, self._P] > 0.5).sum())

    def pin_point(self, point: np.ndarray, t: float, gain: float = 1.0) -> None:
        """Store ``point`` (D,) as a pinned entry with weight multiplier ``gain``.

        Used for a virtual obstacle at a deadlock position; evicts the unpinned entry
        farthest from ``point`` when full (nothing is stored if everything is pinned).
        """
        point = np.asarray(point, dtype=float).reshape(self.dimension)
        n = self._n
        if n >= self.capacity:
            unpinned = np.flatnonzero(self._rec[:n, self._P] < 0.5)
            if unpinned.size == 0:
                return
            rel = self._rec[unpinned, : self.dimension] - point
            victim = unpinned[np.argmax(np.einsum("md,md->m", rel, rel))]
            keep = np.ones(n, dtype=bool)
            keep[victim] = False
            self._compact(keep)
            n = self._n
        self._rec[n, : self.dimension] = point
        self._rec[n, self.dimension :] = (MAX_MERGE_COUNT, t, 1.0, gain, 1.0)
        self._n = n + 1
