"""The simulated vehicle of a scenario, and the controller parameters it gives.

:func:`make_vehicle` builds the vehicle of ``scenario.vehicle`` at the start pose (for
the ``auv`` model its ``preset``, ``current``, ``course_compensation``, ``fin_max_deg``
and ``autopilot_speed``: :func:`auv_kwargs`);
:func:`vehicle_hints` reads the facts of the vehicle and its sensor that the potential
controllers take as parameters (:mod:`apfnav.sim.controllers` builds them from it, and
:func:`apfnav.sim.simulate.simulate` runs the vehicle).
"""

from __future__ import annotations

from typing import Any

from apfnav.control.config import ControllerConfig
from apfnav.errors import ConfigError
from apfnav.sim.vehicles import AUV, REMUS100, REMUS100_MSS, PointVehicle, Unicycle

__all__ = ["AUV_PRESETS", "auv_kwargs", "make_vehicle", "vehicle_hints"]


def vehicle_hints(scenario: Any, vehicle: Any = None) -> dict[str, float]:
    """Controller parameters that are facts of the vehicle and its sensor, not tuning.

    ``sensor_range`` is the scenario's sensor range; ``reaction_distance`` (m) and a
    ``deadlock_window`` (s) of at least ``reaction_time`` come from the vehicle model when
    it defines them (a torpedo AUV needs about its turning radius to react and about half
    a turn's time before "no progress" means a deadlock).
    """
    hints: dict[str, float] = {"sensor_range": float(scenario.sensor.range)}
    if vehicle is None:
        vehicle = make_vehicle(scenario)
    reaction = getattr(vehicle, "reaction_distance", None)
    if reaction is not None:
        hints["reaction_distance"] = float(reaction)
    reaction_time = getattr(vehicle, "reaction_time", None)
    if reaction_time is not None:
        hints["deadlock_window"] = max(ControllerConfig.deadlock_window, float(reaction_time))
    return hints


AUV_PRESETS: dict[str, Any] = {"auv": REMUS100_MSS, "auv-prestero": REMUS100}
"""``[vehicle] preset`` of the ``auv`` model -> its REMUS 100 parameter set: ``auv``
(Fossen 2021 / MSS, :data:`~apfnav.sim.vehicles.REMUS100_MSS`, the default) and
``auv-prestero`` (Prestero 2001, :data:`~apfnav.sim.vehicles.REMUS100`), as the presets
of :data:`apfnav.sim.identify.VEHICLE_PRESETS` build them."""


def auv_kwargs(v: Any) -> dict[str, Any]:
    """The :class:`~apfnav.sim.vehicles.AUV` keyword arguments of a ``[vehicle]`` table of
    model ``auv`` (SI units, radians; only what the table sets, so a table without the
    new keys builds exactly today's vehicle). ``course_compensation`` is passed only with
    a current."""
    kwargs: dict[str, Any] = {"speed": v.speed, "radius": v.radius}
    preset = getattr(v, "preset", None)
    if preset is not None and preset != "auv":
        kwargs["params"] = AUV_PRESETS[preset]
    if v.current is not None:
        kwargs["current"] = tuple(v.current)
        compensate = getattr(v, "course_compensation", None)
        kwargs["course_compensation"] = True if compensate is None else bool(compensate)
    if v.fin_max is not None:
        kwargs["fin_max"] = v.fin_max
    speed = getattr(v, "autopilot_speed", None)
    if speed is not None and speed != 1.0:
        kwargs["autopilot_speed"] = float(speed)
    return kwargs


def make_vehicle(scenario: Any):
    """The vehicle of ``scenario.vehicle``, reset at the start pose."""
    v = scenario.vehicle
    if v.model == "point":
        vehicle = PointVehicle(dimension=scenario.dimension, speed=v.speed, radius=v.radius)
    elif v.model == "auv":
        vehicle = AUV(**auv_kwargs(v))
    elif v.model == "unicycle":
        vehicle = Unicycle(speed=v.speed, radius=v.radius)
    else:  # pragma: no cover - the schema rejects other names
        raise ConfigError(f"vehicle.model: unknown model {v.model!r}")
    vehicle.reset(scenario.start_position, yaw=scenario.heading)
    return vehicle
