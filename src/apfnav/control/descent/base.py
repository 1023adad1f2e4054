"""The interface every descent implements, and the step's geometry they read.

A descent turns this step's field ``v = -grad P`` into the commanded direction. It has
three hooks, called by :meth:`apfnav.AvoidanceController.step` in this order:

- :meth:`Descent.track` in track mode, before the deadlock monitor sees the command;
- :meth:`Descent.escaping` on the escape's vector (Figure 3), in an escape;
- :meth:`Descent.refine` on the normalised command, last.

:class:`~apfnav.control.descent.gradient.Gradient` (eq. 4, the paper) leaves all three as
they are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from apfnav.control.obstacles import ObstacleTerms

__all__ = ["Descent", "DescentBase", "StepGeometry"]


@dataclass(slots=True)
class StepGeometry:
    """What one step knows when the descent runs (world frame, m).

    Attributes:
        x: (D,) vehicle position.
        g: (D,) unit goal direction.
        r_d: distance to the destination.
        w_d: this step's destination weight (after adaptation and any escape lowering).
        heading: (D,) unit "ahead" of the obstacle weights.
        state: the vehicle state given to ``step`` (or None).
        last: the previous step's command (None at the first step).
        obstacles: this step's :class:`~apfnav.control.obstacles.ObstacleTerms`.
        solid: (M', D) offsets of the coordinates that block the way (sensed, confirmed),
            when the descent or the speed control needs them, else None.
    """

    x: np.ndarray
    g: np.ndarray
    r_d: float
    w_d: float
    heading: np.ndarray
    state: object | None
    last: np.ndarray | None
    obstacles: ObstacleTerms
    solid: np.ndarray | None = None


class Descent(Protocol):
    """A way of turning the field into a moving direction."""

    needs_free_way: bool
    """Whether :attr:`StepGeometry.solid` must be filled in."""

    def reset(self) -> None:
        """Forget any state kept between steps."""

    def begin(self, s: StepGeometry) -> None:
        """Start a step (before any hook)."""

    def track(self, v: np.ndarray, s: StepGeometry) -> np.ndarray:
        """The (unnormalised) command in track mode from the field ``v``."""

    def escaping(self, v: np.ndarray, s: StepGeometry) -> np.ndarray:
        """The (unnormalised) command in an escape from the escape's vector ``v``."""

    def refine(self, d: np.ndarray, s: StepGeometry, tracking: bool,
               stored: int) -> np.ndarray:
        """The final unit command from the normalised ``d``; ``tracking``: in track mode
        after this step's escape logic; ``stored``: coordinates in memory now."""


class DescentBase:
    """Every hook leaves its input as it is (eq. 4); a descent overrides the hooks it
    acts in."""

    needs_free_way = False

    def reset(self) -> None:
        """Nothing kept between steps."""

    def begin(self, s: StepGeometry) -> None:
        """Nothing to prepare."""

    def track(self, v: np.ndarray, s: StepGeometry) -> np.ndarray:
        """``v`` as it is."""
        return v

    def escaping(self, v: np.ndarray, s: StepGeometry) -> np.ndarray:
        """``v`` as it is."""
        return v

    def refine(self, d: np.ndarray, s: StepGeometry, tracking: bool,
               stored: int) -> np.ndarray:
        """``d`` as it is."""
        return d
