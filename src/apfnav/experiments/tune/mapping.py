"""From a trial's point of the search space to each world's controller overrides.

:func:`trial_overrides` is the one place that maps a trial's values (design constants and
ControllerConfig fields, :mod:`apfnav.experiments.tune.space`) to the flat
:class:`~apfnav.control.config.ControllerConfig` overrides of one scenario, given as
``apfnav.simulate(..., overrides=...)`` takes them (on top of the scenario's own
configuration):

1. the suite's overrides of its ``potential`` entry (usually none);
2. if the trial sets design constants: ``design(profile, sensor_profile, constants).values``
   for the scenario's vehicle (identified in the simulator, cached per vehicle and
   sensor) and sensor;
3. the trial's ControllerConfig fields (a length given in sensor ranges times the
   scenario's sensor range, m).

:func:`paper_overrides` gives the paper's literal logic (preset ``paper``: the
ControllerConfig defaults, plus the vehicle's and sensor's facts) whatever the scenario's
own ``[controller]`` table says.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from apfnav.control.config import merge_tables
from apfnav.control.design import FREE_CONSTANTS, design
from apfnav.experiments.tune.space import Space
from apfnav.sim.designed import scenario_design, setup_key

__all__ = ["base_overrides", "paper_overrides", "profiles", "relevant_constants",
           "setup_key", "trial_overrides"]

CONTROLLER = "potential"
"""The controller tuned (the paper's logic, :class:`~apfnav.AvoidanceController`)."""

def profiles(scenario: Any) -> tuple[Any, Any]:
    """``(VehicleProfile, SensorProfile)`` the scenario's default is designed for
    (:func:`apfnav.sim.designed.scenario_design`, cached per vehicle and sensor)."""
    found = scenario_design(scenario)
    return found.vehicle, found.sensor


def base_overrides(suite: Any) -> dict[str, Any]:
    """The overrides (constructor keywords) of the suite's first ``potential`` entry, or
    none."""
    from apfnav.experiments.suites.schema import override_kwargs

    for entry in suite.spec.controllers:
        if entry.name == CONTROLLER:
            return dict(override_kwargs(CONTROLLER, entry.table))
    return {}


def trial_overrides(scenario: Any, values: Mapping[str, Any], space: Space,
                    base: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The flat ControllerConfig overrides of one trial's ``values`` on ``scenario``
    (module docstring); raises :class:`~apfnav.errors.ConfigError` for constants
    :func:`~apfnav.control.design.design` rejects."""
    out: dict[str, Any] = dict(base or {})
    constants = space.constants(values)
    if constants:
        vehicle, sensor = profiles(scenario)
        out = merge_tables(out, dict(design(vehicle, sensor, constants).values))
    fields = space.fields(values)
    if fields:
        s = float(scenario.sensor.range)
        out = merge_tables(out, {k: v * s if unit == "S" else v
                                 for k, (v, unit) in fields.items()})
    return out


def paper_overrides(scenario: Any) -> dict[str, Any]:
    """Overrides that give the paper's literal logic on ``scenario`` whatever its own
    ``[controller]`` table says: the ``paper`` preset as the base (the ControllerConfig
    defaults with the vehicle's and sensor's facts, :func:`apfnav.sim.controllers.
    base_table`)."""
    return {"preset": "paper"}


def relevant_constants(scenarios: list[Any], factor: float = 1.3) -> list[str]:
    """The design constants that bear on ``scenarios``: those whose change (times
    ``factor``) alters a designed value of at least one of their vehicle and sensor
    setups."""
    setups: dict[str, Any] = {}
    for sc in scenarios:
        setups.setdefault(setup_key(sc), sc)
    keep: list[str] = []
    for name, value in FREE_CONSTANTS.items():
        for sc in setups.values():
            vehicle, sensor = profiles(sc)
            before = dict(design(vehicle, sensor).values)
            after = dict(design(vehicle, sensor, {name: value * factor}).values)
            if before != after:
                keep.append(name)
                break
    return keep
