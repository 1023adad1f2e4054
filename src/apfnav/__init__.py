"""apfnav: obstacle avoidance for autonomous robots with the potential method.

The controller library (numpy only) is importable on its own::

    from apfnav import AvoidanceController, ControllerConfig
    ctrl = AvoidanceController(ControllerConfig(sensor_range=30.0), destination=[150, 0, -40])
    cmd = ctrl.step(position, detections, t)   # cmd.direction: unit vector, world frame

The simulator and experiment helpers (``load_scenario``, ``simulate``) are loaded lazily so
that importing the controller pulls in nothing but numpy.
"""

from __future__ import annotations

from typing import Any

from apfnav.control.config import ControllerConfig
from apfnav.control.controller import AvoidanceController, Command, PlainPotential
from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ApfnavError, ConfigError, InputError, ScenarioError

__version__ = "0.2.0.dev0"

__all__ = [
    "AvoidanceController",
    "PlainPotential",
    "ControllerConfig",
    "Command",
    "VehicleProfile",
    "SensorProfile",
    "ApfnavError",
    "ConfigError",
    "InputError",
    "ScenarioError",
    "load_scenario",
    "simulate",
    "__version__",
]

_LAZY = {
    "load_scenario": ("apfnav.scenarios", "load_scenario"),
    "simulate": ("apfnav.scenarios.run", "simulate"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'apfnav' has no attribute {name!r}")
