"""The paper's descent (eq. 4): move along ``-grad P``, as it is."""

from __future__ import annotations

from apfnav.control.descent.base import DescentBase

__all__ = ["Gradient"]


class Gradient(DescentBase):
    """Eq. 4: the commanded direction is the field's (every hook returns its input)."""
