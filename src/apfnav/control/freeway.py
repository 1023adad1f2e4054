"""Free way: how far the vehicle's hull can move along a direction before it touches a
stored coordinate (used by the lookahead descent and the speed control)."""

from __future__ import annotations

import numpy as np

__all__ = ["corridor_gap", "blocking_offsets"]


def corridor_gap(offsets: np.ndarray, direction: np.ndarray, radius: float) -> np.ndarray:
    """Free distance along each unit ``direction`` (K, D) (or one (D,)) before a disc (ball)
    of ``radius`` around the vehicle touches one of the coordinates at ``offsets`` (M, D)
    from it, m: ``min_i a_i - sqrt(radius^2 - l_i^2)`` over the coordinates ahead
    (``a_i = o_i . u > 0``) and within the corridor (``l_i^2 = |o_i|^2 - a_i^2 < radius^2``);
    ``inf`` where none is in the way, ``<= 0`` where the disc already overlaps one ahead.
    Shape (K,) (a float for one direction)."""
    U = np.atleast_2d(direction)
    along = offsets @ U.T  # (M, K)
    lat2 = np.einsum("md,md->m", offsets, offsets)[:, None] - along * along
    rad2 = radius * radius
    threat = (along > 0.0) & (lat2 < rad2)
    gap = np.where(threat, along - np.sqrt(np.maximum(rad2 - lat2, 0.0)), np.inf)
    out = gap.min(axis=0) if offsets.shape[0] else np.full(U.shape[0], np.inf)
    return float(out[0]) if np.ndim(direction) == 1 else out


def blocking_offsets(offsets: np.ndarray, virtual: np.ndarray, counts: np.ndarray,
                     confirm_hits: int) -> np.ndarray:
    """The rows of ``offsets`` (M, D) that block the way: sensed (not ``virtual``) and
    confirmed (``counts >= confirm_hits``) coordinates."""
    blocks = ~virtual
    if confirm_hits > 1:
        blocks &= counts >= confirm_hits
    return offsets if blocks.all() else offsets[blocks]
