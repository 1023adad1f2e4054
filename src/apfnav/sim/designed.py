"""The designed parameter set of a scenario: the default of every simulated run.

:func:`scenario_design` identifies the scenario's vehicle in the simulator
(:func:`apfnav.sim.identify.identify`: turning circle, zig-zag and pitch steps with its own
autopilot, in still water: a current is a fact of the world, not of the vehicle), reads
its sensor's profile and returns :func:`apfnav.control.design.design` of the two. The
result is cached per (vehicle table, sensor table, dimension): a suite of many worlds
with one vehicle identifies it once per process. Units: m, s, rad.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from apfnav.control.design import Design, design
from apfnav.control.profiles import SensorProfile
from apfnav.errors import ConfigError

__all__ = ["design_warnings", "scenario_design", "scenario_profiles", "setup_key"]

_CACHE: dict[tuple[str, str, int], Design] = {}


def setup_key(scenario: Any) -> tuple[str, str, int]:
    """A key equal for scenarios with the same vehicle and sensor tables and dimension:
    one design fits them all."""

    def dump(spec: Any) -> str:
        fn = getattr(spec, "model_dump_json", None)
        return fn() if callable(fn) else repr(spec)

    return dump(scenario.vehicle), dump(scenario.sensor), int(scenario.dimension)


def scenario_profiles(scenario: Any) -> tuple[Any, Any]:
    """(:class:`~apfnav.control.profiles.VehicleProfile`,
    :class:`~apfnav.control.profiles.SensorProfile`) of ``scenario``'s vehicle (identified
    in still water, at the start pose) and sensor (its working beams: ``dead_beams`` left
    out).

    Raises:
        ConfigError: the vehicle's trials cannot be flown or fitted.
    """
    from apfnav.sim.identify import scenario_vehicle_profile, sensor_profile
    from apfnav.sim.sensor_build import make_sensor

    profile = scenario_vehicle_profile(scenario)
    sensor = sensor_profile(make_sensor(scenario))
    dead = set(getattr(scenario.sensor, "dead_beams", ()) or ())
    if dead and sensor.kind == "beams":  # design for the beams that work
        alive = [b for i, b in enumerate(sensor.beams_deg) if i not in dead]
        if not alive:
            raise ConfigError("sensor.dead_beams: every beam is dead; the design needs one "
                              "that returns")
        sensor = SensorProfile(range=sensor.range, beams_deg=alive,
                               false_rate=sensor.false_rate, noise_std=sensor.noise_std)
    return profile, sensor


def scenario_design(scenario: Any) -> Design:
    """The :class:`~apfnav.control.design.Design` for ``scenario``'s vehicle and sensor
    (cached; see the module docstring)."""
    key = setup_key(scenario)
    found = _CACHE.get(key)
    if found is None:
        found = design(*scenario_profiles(scenario))
        _CACHE[key] = found
    return found


def design_warnings(scenarios: Iterable[Any]) -> list[tuple[str, str]]:
    """``(where, warning)`` of the feasibility of each distinct vehicle and sensor among
    ``scenarios`` (:attr:`~apfnav.control.design.Design.warnings`: geometry, fixed before
    any run), in order of first appearance; ``where`` names the first scenario with that
    vehicle and sensor (and how many more share it). A design that cannot be made is a
    warning too (the runs that need it will fail with the same message)."""
    firsts: dict[tuple[str, str, int], list[Any]] = {}
    for sc in scenarios:
        firsts.setdefault(setup_key(sc), []).append(sc)
    out: list[tuple[str, str]] = []
    for same in firsts.values():
        where = same[0].name + (f" (and {len(same) - 1} more with its vehicle and sensor)"
                                if len(same) > 1 else "")
        try:
            warnings = scenario_design(same[0]).warnings
        except ConfigError as exc:
            warnings = (f"no design: {exc}",)
        out += [(where, w) for w in warnings]
    return out
