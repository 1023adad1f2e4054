"""Baselines with the same ``step()`` contract as the potential controllers.

- :class:`~apfnav.baselines.sequential.SequentialOperation`: the paper's sequential
  operation (turn, up, straight, down).
- :class:`~apfnav.PlainPotential` (in :mod:`apfnav.control.controller`): eq. 1-4 alone.
"""

from apfnav.baselines.sequential import SequentialConfig, SequentialOperation
from apfnav.control.controller import PlainPotential

__all__ = ["SequentialConfig", "SequentialOperation", "PlainPotential"]
