"""The vehicle state passed between vehicle, sensor, controller and recorder.

World frame: x, y horizontal, z up (depth = -z), metres, seconds, radians.
In 2D the position and velocity have shape (2,), and only ``yaw`` of the attitude is used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["VehicleState", "new_state"]


@dataclass(frozen=True, slots=True)
class VehicleState:
    """A snapshot of a vehicle at time ``t``.

    Attributes:
        t: simulation time, s.
        position: (D,) world-frame position, m.
        velocity: (D,) world-frame velocity, m/s.
        attitude: (3,) roll, pitch, yaw, rad (ZYX Euler, yaw from +x towards +y,
            pitch positive nose up). 2D vehicles use yaw only; roll = pitch = 0.
        speed: forward speed through the water (surge), m/s.
        actuators: (K,) actuator positions in the units named by the vehicle's
            ``actuator_names`` (fins in rad; thrust in N or rev/s).
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    attitude: np.ndarray
    speed: float
    actuators: np.ndarray

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return int(self.position.shape[0])

    @property
    def yaw(self) -> float:
        """Heading, rad, from +x towards +y."""
        return float(self.attitude[2])

    @property
    def pitch(self) -> float:
        """Pitch, rad, positive nose up."""
        return float(self.attitude[1])


_NEW = object.__new__
_SET = tuple(VehicleState.__dict__[name].__set__ for name in
             ("t", "position", "velocity", "attitude", "speed", "actuators"))


def new_state(t: float, position: np.ndarray, velocity: np.ndarray, attitude: np.ndarray,
              speed: float, actuators: np.ndarray) -> VehicleState:
    """``VehicleState(t, position, velocity, attitude, speed, actuators)`` without the
    frozen dataclass's ``__init__`` (its slots set directly: about half the cost; a
    vehicle's compiled step makes one per dynamics step). The caller passes a float
    ``t`` and ``speed`` and the arrays as they are to be kept."""
    s = _NEW(VehicleState)
    st, sp, sv, sa, ss, sx = _SET
    st(s, t)
    sp(s, position)
    sv(s, velocity)
    sa(s, attitude)
    ss(s, speed)
    sx(s, actuators)
    return s
