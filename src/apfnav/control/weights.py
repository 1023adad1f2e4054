"""Weighting coefficients of eq. 3, adapted to conditions (paper section 3).

Two pure functions; the controller calls them every step with geometry it has already
computed. Distances in metres; the weights are dimensionless multipliers except where a
formula says otherwise.

**Destination** (:func:`goal_weight`). Eq. 2 alone pulls with ``w_d / r_d^2``: a goal at
1000 m pulls 10^4 times weaker than one at 10 m, so one parameter set cannot serve both. The
nominal destination weight is therefore scheduled with the distance to the destination,

    w_d(r_d) = w_d * max(r_d, near_goal_distance)^2,

which makes the attractive gradient magnitude exactly ``w_d`` (1/m^2 units cancel: it is
the same number as the repulsion of one obstacle weight unit at 1 m) for
``r_d >= near_goal_distance``, and lets it grow as in eq. 2 inside that radius. During a
deadlock escape the controller multiplies it by ``escape_goal_factor`` (Figure 3).

**Obstacles** (:func:`obstacle_weights`). Each stored coordinate i at offset ``o_i`` from
the vehicle (distance ``r_i``, unit ``u_i``) gets

    w_i = W * priority_i * reach_i * path_i * approach_i

- ``W = w_o * reaction_distance^2``: one coordinate balances the far-goal pull of
  ``w_d = 1`` at ``sqrt(w_o) * reaction_distance``, whatever the vehicle's scale.
- ``priority_i = b + (1 - b) * (1 + cos_i) / 2`` with ``cos_i = u_i . h`` (``h`` the
  heading reference, unit) and ``b = behind_factor``: full weight straight ahead,
  ``b`` straight behind (obstacles already passed matter less).
- ``reach_i``: 1 up to ``0.75 * influence``, then linearly down to 0 at ``influence``
  (far coordinates have no effect; no jump when one enters the range).
- ``path_i = 1 / (1 + (l_i / path_halfwidth)^2)``, ``l_i`` the distance of the coordinate
  from the straight line through the vehicle towards the destination, counted only for
  coordinates ahead along that line (behind it, ``l_i`` is the full distance ``r_i``):
  obstacles off the path have lower avoidance priority.
- ``approach_i = 1 + approach_gain * max(cos_i, 0)^2 * min(max(d_a / r_i - 1, 0), 10)``,
  ``d_a = approach_distance``: the weight rises as the vehicle closes on a coordinate
  ahead, so that it turns away sooner (capped at ``1 + 10 approach_gain``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["goal_weight", "destination_weight", "obstacle_weights", "WeightKernel",
           "APPROACH_CAP"]

APPROACH_CAP = 10.0
"""Upper bound of ``d_a / r - 1`` in the approach factor."""


def goal_weight(distance_to_goal: float, w_d: float, near_goal_distance: float) -> float:
    """Nominal destination weight ``w_d * max(r_d, near_goal_distance)^2`` (m^2)."""
    r = distance_to_goal if distance_to_goal > near_goal_distance else near_goal_distance
    return w_d * r * r


def destination_weight(distance_to_goal: float, w_d: float, near_goal_distance: float,
                       adapt: bool, sensor_range: float, escape_factor: float | None) -> float:
    """This step's destination weight (m^2): :func:`goal_weight` when ``adapt``, else the
    fixed ``w_d * sensor_range^2``; times ``escape_factor`` during an escape (None
    otherwise)."""
    w = goal_weight(distance_to_goal, w_d, near_goal_distance) if adapt else (
        w_d * sensor_range**2
    )
    if escape_factor is not None:
        w *= escape_factor
    return w


def obstacle_weights(
    offsets: np.ndarray,
    distances: np.ndarray,
    heading: np.ndarray,
    goal_direction: np.ndarray,
    *,
    base: float,
    behind_factor: float,
    influence: float,
    path_halfwidth: float,
    approach_gain: float,
    approach_distance: float,
    min_distance: float,
) -> np.ndarray:
    """Per-coordinate weights ``w_i`` (see the module docstring), shape (M,).

    Args:
        offsets: (M, D) stored coordinate minus vehicle position, m.
        distances: (M,) norms of ``offsets``, m.
        heading: (D,) unit heading reference ``h``.
        goal_direction: (D,) unit vector towards the destination.
        base: ``W = w_o * reaction_distance^2``, m^2.
        behind_factor: ``b`` in [0, 1].
        influence: coordinates beyond this distance (m) get weight 0.
        path_halfwidth: m.
        approach_gain: >= 0.
        approach_distance: ``d_a``, m.
        min_distance: distances are clamped here, m.
    """
    distances = np.asarray(distances, dtype=float)
    kernel = WeightKernel(
        base=base, behind_factor=behind_factor, influence=influence,
        path_halfwidth=path_halfwidth, approach_gain=approach_gain,
        approach_distance=approach_distance, min_distance=min_distance,
    )
    return kernel(distances * distances, np.asarray(offsets @ heading, dtype=float),
                  np.asarray(offsets @ goal_direction, dtype=float))[0]


class WeightKernel:
    """:func:`obstacle_weights` with its parameters fixed, from precomputed projections:
    the controller's hot path.

    At the sizes of a vehicle's memory (tens of coordinates) the cost is the number of
    numpy calls, not the arithmetic, so the formula is written as few whole-array
    operations, most in place, with the constants stored once as 0-d arrays (a Python
    float costs a conversion in every call). Same keywords as :func:`obstacle_weights`.
    """

    def __init__(
        self, *, base: float, behind_factor: float, influence: float, path_halfwidth: float,
        approach_gain: float, approach_distance: float, min_distance: float,
    ) -> None:
        half = 0.5 * (1.0 - behind_factor)
        c = {
            "r2_min": min_distance * min_distance,
            "one": 1.0, "zero": 0.0, "four": 4.0,
            "prio_slope": half * base, "prio_offset": (behind_factor + half) * base,
            "reach_slope": -4.0 / influence,
            "path_scale": 1.0 / (path_halfwidth * path_halfwidth),
            "approach_distance": approach_distance, "approach_cap": APPROACH_CAP,
            "approach_gain": approach_gain,
        }
        self.constants: dict[str, float] = {k: float(v) for k, v in c.items()}
        """The prepared constants, by name (plain floats)."""
        for name, value in self.constants.items():
            setattr(self, "_" + name, np.array(value))
        self._approach = approach_gain > 0.0

    def __call__(self, dist2: np.ndarray, toward: np.ndarray,
                 along: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weights from precomputed geometry.

        Args:
            dist2: (M,) squared distances of the coordinates from the vehicle, m^2.
            toward: (M,) offsets projected on the heading reference, ``o_i . h``, m.
            along: (M,) offsets projected on the goal direction, ``o_i . g``, m.

        Returns:
            ``(w, inv_r)``: the (M,) weights and the (M,) inverse clamped distances
            ``1 / max(r_i, min_distance)``, 1/m (the repulsion needs them too).
        """
        mx, mn, mul = np.maximum, np.minimum, np.multiply
        one, zero = self._one, self._zero
        r2 = mx(dist2, self._r2_min)
        r = np.sqrt(r2)
        inv_r = np.divide(one, r)
        cos = mul(toward, inv_r)
        # priority, with the base weight folded in
        w = mul(cos, self._prio_slope)
        w += self._prio_offset
        # reach: 1 up to 0.75*influence, linear to 0 at influence
        r *= self._reach_slope
        r += self._four
        mn(r, one, out=r)
        mx(r, zero, out=r)
        w *= r
        # path: lateral distance from the line towards the destination for coordinates
        # ahead on it, the full distance behind it
        lat2 = mx(along, zero)
        lat2 *= lat2
        np.subtract(r2, lat2, out=lat2)
        mx(lat2, zero, out=lat2)  # >= 0 up to rounding for a unit goal direction
        lat2 *= self._path_scale
        lat2 += one
        w /= lat2
        if self._approach:
            rise = mul(inv_r, self._approach_distance)
            rise -= one
            mx(rise, zero, out=rise)
            mn(rise, self._approach_cap, out=rise)
            ahead = mx(cos, zero)
            ahead *= ahead
            ahead *= rise
            ahead *= self._approach_gain
            ahead += one
            w *= ahead
        return w, inv_r
