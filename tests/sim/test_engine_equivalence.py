"""The whole compiled engine (ray casts, vehicle steps, controller kernels) against the
numpy path, closed loop: every built-in scenario and generated worlds of every generator,
with the paper's three beams and with the forward-looking sonar in 3D.

Each part is bit-identical to its reference on its own (tests/sim/test_jit_raycast.py,
tests/sim/test_jit_vehicle.py, tests/control/test_jit*.py) except where numpy's BLAS
products round in another order than a kernel can reproduce (the reachable descent's
scoring beyond 195 stored coordinates), so a closed loop may drift in the last digits.
What is promised, and checked here, is the outcome (arrived, collided, timed out, escapes)
and the time to the goal within 2 % (a drift of the last digits moves the arrival by a
control step or two, 0.1-0.2 s, at most a few per cent over a run; a real divergence of
the loop would change the path, not the last digits)."""

from __future__ import annotations

import math

import pytest

import apfnav
from apfnav.control import jit
from apfnav.scenarios import builtin_scenarios, load_scenario
from apfnav.scenarios.generators import GENERATORS, generate
from apfnav.sim import jit_raycast

pytest.importorskip("numba")

TIME_TOLERANCE = 0.02
"""Relative tolerance on the time to the goal between the two paths (module docstring)."""


def _run(scenario, compiled: bool) -> dict:
    jit.set_enabled(compiled)
    jit_raycast.set_enabled(compiled)
    try:
        return apfnav.simulate(scenario, "potential").metrics
    finally:
        jit.set_enabled(None)
        jit_raycast.set_enabled(None)


def _same_outcome(scenario) -> None:
    fast, ref = _run(scenario, True), _run(scenario, False)
    for key in ("success", "collided", "escapes"):
        assert fast[key] == ref[key], (scenario.name, key, fast[key], ref[key])
    if fast["success"]:  # the time to the goal (None for a run that did not arrive)
        assert math.isclose(fast["time_s"], ref["time_s"], rel_tol=TIME_TOLERANCE), (
            scenario.name, fast["time_s"], ref["time_s"])


@pytest.mark.parametrize("name", sorted(builtin_scenarios()))
def test_builtin_scenarios_have_the_same_outcome(name):
    _same_outcome(load_scenario(name))


@pytest.mark.parametrize("generator", sorted(GENERATORS))
def test_a_world_of_every_generator_has_the_same_outcome(generator):
    _same_outcome(generate(generator, seed=7))


@pytest.mark.parametrize("generator", ["sphere_forest", "pillar_field", "wall_3d"])
def test_the_forward_looking_sonar_has_the_same_outcome(generator):
    _same_outcome(generate(generator, seed=7, sensor="fls"))
