"""Free way: how far the vehicle's hull can move along a direction before it touches a
stored coordinate (used by the lookahead descent and the speed control).

With the compiled kernels on (:func:`apfnav.control.jit.enabled`), :func:`corridor_gap`
forms the projections and squared norms with numpy as before and reduces them in one
compiled loop (:func:`_gap_min_py`) instead of six (M, K) numpy passes: the same
operations on the same numbers in the same order, so the same bits
(``tests/control/test_freeway.py``); :func:`warm_up` loads the kernel.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from apfnav.control import jit

__all__ = ["corridor_gap", "blocking_offsets", "warm_up"]

_state: dict[str, Any] = {}


def _gap_min_py(along: np.ndarray, sq: np.ndarray, rad2: float,
                out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out[k] = min_m gap[m, k]`` of :func:`corridor_gap` from ``along`` (M, K), the
    squared norms ``sq`` (M,) and ``rad2``, m: numpy's formulas element by element (no
    fused multiply-adds: numba does not contract), NaN propagating as numpy's min does."""
    M, K = along.shape
    for k in range(K):
        out[k] = np.inf
    for m in range(M):
        s = sq[m]
        for k in range(K):
            a = along[m, k]
            lat2 = s - a * a
            if a > 0.0 and lat2 < rad2:
                g = a - math.sqrt(max(rad2 - lat2, 0.0))
                o = out[k]
                if g < o or (g != g and o == o):
                    out[k] = g


def _kernel() -> Any:
    """The compiled :func:`_gap_min_py` (compiled or loaded from numba's disk cache at the
    first call), or None when the kernels are off."""
    if not jit.enabled():
        return None
    k = _state.get("gap")
    if k is None:
        from numba import njit

        k = _state["gap"] = njit(cache=True, nogil=True)(_gap_min_py)
        k(np.zeros((1, 1)), np.zeros(1), 1.0, np.empty(1))  # the one signature used
    return k


def warm_up() -> bool:
    """Load the compiled kernel now (a lookahead descent or a speed control does it when
    built, so that no control step pays for it); False when the kernels are off."""
    return _kernel() is not None


def corridor_gap(offsets: np.ndarray, direction: np.ndarray, radius: float) -> np.ndarray:
    """Free distance along each unit ``direction`` (K, D) (or one (D,)) before a disc (ball)
    of ``radius`` around the vehicle touches one of the coordinates at ``offsets`` (M, D)
    from it, m: ``min_i a_i - sqrt(radius^2 - l_i^2)`` over the coordinates ahead
    (``a_i = o_i . u > 0``) and within the corridor (``l_i^2 = |o_i|^2 - a_i^2 < radius^2``);
    ``inf`` where none is in the way, ``<= 0`` where the disc already overlaps one ahead.
    Shape (K,) (a float for one direction)."""
    U = np.atleast_2d(direction)
    along = offsets @ U.T  # (M, K)
    sq = np.einsum("md,md->m", offsets, offsets)
    rad2 = radius * radius
    kernel = _kernel() if offsets.shape[0] else None
    if kernel is not None and along.dtype == np.float64 and sq.dtype == np.float64:
        out = np.empty(U.shape[0])
        kernel(np.ascontiguousarray(along), sq, float(rad2), out)
    elif offsets.shape[0]:
        lat2 = sq[:, None] - along * along
        threat = (along > 0.0) & (lat2 < rad2)
        gap = np.where(threat, along - np.sqrt(np.maximum(rad2 - lat2, 0.0)), np.inf)
        out = gap.min(axis=0)
    else:
        out = np.full(U.shape[0], np.inf)
    return float(out[0]) if np.ndim(direction) == 1 else out


def blocking_offsets(offsets: np.ndarray, virtual: np.ndarray, counts: np.ndarray,
                     confirm_hits: int) -> np.ndarray:
    """The rows of ``offsets`` (M, D) that block the way: sensed (not ``virtual``) and
    confirmed (``counts >= confirm_hits``) coordinates."""
    blocks = ~virtual
    if confirm_hits > 1:
        blocks &= counts >= confirm_hits
    return offsets if blocks.all() else offsets[blocks]
