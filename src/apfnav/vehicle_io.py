"""Vehicle adapters (sonar returns to world points, a direction to autopilot set-points):
:mod:`apfnav.control.vehicle_io`, re-exported."""

from apfnav.control.vehicle_io import (
    FRAMES,
    SetPoints,
    attitude_from_ned,
    beams_to_points,
    direction_to_setpoints,
    ned_enu,
)

__all__ = [
    "FRAMES",
    "SetPoints",
    "attitude_from_ned",
    "beams_to_points",
    "direction_to_setpoints",
    "ned_enu",
]
