"""The built-in controllers in the registry (apfnav.sim.controllers), the conformance check
over every registered controller, and simulate() with a user's controller."""

from __future__ import annotations

import numpy as np
import pytest

import apfnav
from apfnav.control import jit
from apfnav.control.registry import ControllerEntry
from apfnav.errors import ConfigError, InputError
from apfnav.scenarios import load_scenario
from apfnav.sim import controllers
from apfnav.sim.designed import scenario_design
from apfnav.sim.simulate import CONTROLLERS, make_controller

SCENARIO = {2: "deadlock-2d", 3: "vertical-3d"}


def _cases():
    for name in controllers.names():
        entry = controllers.get(name)
        backends = ("numba", "numpy") if entry.compiled else (None,)
        for dim in entry.dimensions:
            for be in backends:
                yield pytest.param(name, dim, be, id="-".join(
                    [name, f"{dim}d", *([be] if be else [])]))


@pytest.mark.parametrize("name, dimension, backend", list(_cases()))
def test_every_registered_controller_keeps_the_contract(name, dimension, backend):
    """Finite unit directions, reset() starts again, the same inputs the same commands,
    in every dimension the entry supports (and with and without the compiled kernels
    when it has them)."""
    if backend == "numba":
        pytest.importorskip("numba")
    if backend is not None:
        jit.set_enabled(backend == "numba")
    try:
        controllers.check_controller(name, load_scenario(SCENARIO[dimension]))
    finally:
        jit.set_enabled(None)


def test_builtins_are_registered_with_what_other_modules_need():
    assert controllers.names()[:3] == ("potential", "plain", "sequential")
    pot, plain, seq = (controllers.get(n) for n in ("potential", "plain", "sequential"))
    assert pot.escapes and not plain.escapes and not seq.escapes
    assert seq.dimensions == (3,) and pot.dimensions == (2, 3)
    assert controllers.reference_order() == ("sequential", "plain")
    assert pot.compiled and plain.compiled and not seq.compiled
    assert dict(CONTROLLERS)["sequential"].startswith("sequential operation")
    assert pot.config_class is apfnav.ControllerConfig


def test_the_factories_configure_as_make_controller_always_did():
    sc = load_scenario("vertical-3d")
    ctrl = make_controller("potential", sc, {"w_o": 0.5})
    assert isinstance(ctrl, apfnav.AvoidanceController)
    assert ctrl.config.w_o == 0.5 and ctrl.config.sensor_range == sc.sensor.range
    designed = scenario_design(sc).values  # the design for the AUV and its beams
    assert ctrl.config.reaction_distance == pytest.approx(designed["reaction_distance"])
    with pytest.raises(ConfigError, match="needs a 3D scenario"):
        make_controller("sequential", load_scenario("deadlock-2d"))
    resolved = controllers.get("potential").resolved_config(sc, {"w_o": 0.5})
    assert resolved["w_o"] == 0.5
    assert resolved["reaction_distance"] == pytest.approx(designed["reaction_distance"])
    assert resolved["merge_distance"] is not None  # derived lengths filled in


class Toward:
    """A user's controller: straight for the goal, a bare object as the command."""

    name = "toward"

    def __init__(self, goal, scale=1.0):
        self.goal = np.asarray(goal, dtype=float)
        self.scale = scale
        self.resets = 0

    def reset(self):
        self.resets += 1

    def step(self, position, detections, t, state=None):
        d = self.scale * (self.goal - position)
        return type("Cmd", (), {"direction": d / np.linalg.norm(d) * self.scale})()


def toward(scenario, scale=1.0):
    return Toward(scenario.goal_position, scale)


def test_simulate_takes_a_spec_an_entry_or_an_object():
    sc = load_scenario("deadlock-2d")
    by_spec = apfnav.simulate(sc, f"{__name__}:toward")
    assert by_spec.controller == f"{__name__}:toward" and by_spec.outcome in (
        "arrived", "collided", "timeout")
    by_entry = apfnav.simulate(sc, ControllerEntry("toward", toward))
    obj = Toward(sc.goal_position)
    by_object = apfnav.simulate(sc, obj)
    assert obj.resets == 1 and by_object.controller == "toward"
    for r in (by_entry, by_object):
        np.testing.assert_array_equal(r.trajectory.position, by_spec.trajectory.position)
        assert r.metrics == by_spec.metrics
    assert by_spec.metrics["escapes"] is None  # it does not count escapes
    with pytest.raises(ConfigError, match="overrides"):
        apfnav.simulate(sc, obj, overrides={"w_o": 1.0})


def test_simulate_rejects_a_command_that_is_not_a_unit_direction():
    sc = load_scenario("deadlock-2d")
    with pytest.raises(InputError, match="finite unit direction"):
        apfnav.simulate(sc, f"{__name__}:toward", overrides={"scale": 2.0})
    with pytest.raises(ConfigError, match="no attribute 'nope'"):
        apfnav.simulate(sc, f"{__name__}:nope")


def test_the_plain_potential_takes_only_the_eq_1_to_4_subset():
    """A plain entry's own overrides name only what eq. 1-4 read; the scenario's shared
    [controller] table is read for that subset (its other keys are the method's)."""
    import apfnav
    from apfnav.control.plain import PLAIN_KEYS
    from apfnav.errors import ConfigError
    from apfnav.sim.controllers import get

    scenario = apfnav.load_scenario("vertical-3d")  # preset "auv": braking_factor etc.
    entry = get("plain")
    assert entry.build(scenario, {"w_o": 0.5}).config.w_o == 0.5
    for key in ("capacity", "descent", "escape_bias"):
        with pytest.raises(ConfigError, match=f"{key}: unknown parameter of the plain"):
            entry.build(scenario, {key: 3})
    assert set(entry.configuration(scenario, {})) == set(PLAIN_KEYS)
