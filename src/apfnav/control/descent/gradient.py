"""The paper's descent (eq. 4): move along ``-grad P``, as it is."""

from __future__ import annotations

import numpy as np

from apfnav.control.descent.base import StepGeometry

__all__ = ["Gradient"]


class Gradient:
    """Eq. 4: the commanded direction is the field's (every hook returns its input)."""

    needs_free_way = False

    def reset(self) -> None:
        """Nothing to forget."""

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
