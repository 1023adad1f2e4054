"""The compiled vehicle steps (apfnav.sim.jit_vehicle) against the Python reference:
bit for bit on every vehicle model and both REMUS 100 parameter sets, open loop with
random seeded commands and states, and closed loop through :func:`apfnav.simulate`."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

import apfnav
from apfnav.control import jit
from apfnav.scenarios import builtin_scenarios, load_scenario, parse_scenario
from apfnav.sim import jit_vehicle, vehicles
from apfnav.sim.autopilot import HeadingDepthAutopilot
from apfnav.sim.vehicles import AUV, REMUS100, REMUS100_MSS, PointVehicle, Unicycle

pytest.importorskip("numba")

FIELDS = ("t", "position", "velocity", "attitude", "speed", "actuators")


def _pair(make):
    """(compiled, reference) vehicles built by ``make()``."""
    jit.set_enabled(True)
    try:
        fast = make()
    finally:
        jit.set_enabled(False)
    try:
        ref = make()
    finally:
        jit.set_enabled(None)
    assert fast._jit is not None and ref._jit is None
    return fast, ref


def _same(a, b, where):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert np.array_equal(x, y), (where, f, x, y)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape


def _direction(rng, dim):
    d = rng.normal(size=dim)
    return d / np.linalg.norm(d)


AUV_CASES = [
    pytest.param(P, cur, cc, id=f"{tag}-{ctag}{'-crab' if cc else ''}")
    for P, tag in ((REMUS100_MSS, "mss"), (REMUS100, "prestero"))
    for cur, ctag in (((0.0, 0.0, 0.0), "still"), ((0.3, -0.2, 0.05), "current"))
    for cc in ((False, True) if cur[0] else (False,))
]


@pytest.mark.parametrize("params, current, compensate", AUV_CASES)
def test_auv_compiled_step_is_the_reference_bit_for_bit(params, current, compensate):
    rng = np.random.default_rng(940)
    fast, ref = _pair(lambda: AUV(params, current=current, course_compensation=compensate))
    for trial in range(3):  # random start states
        pos = rng.uniform(-50, 50, size=3)
        yaw, pitch = rng.uniform(-math.pi, math.pi), rng.uniform(-0.4, 0.4)
        _same(fast.reset(pos, yaw, pitch), ref.reset(pos, yaw, pitch), "reset")
        d = _direction(rng, 3)
        for k in range(400):
            if k % 25 == 0:
                d = _direction(rng, 3) if k % 100 else np.array([0.0, 0.0, 1.0])  # vertical
            if k % 97 == 96:  # open loop in between: the buffer must follow
                cmd = rng.uniform(-0.3, 0.3, size=2).tolist() + [rng.uniform(0, 12)]
                a, b = fast.step_actuators(*cmd, 0.1), ref.step_actuators(*cmd, 0.1)
            else:
                dt = (0.05, 0.13, 0.02)[k % 3]  # 1, 3 and 1 substeps
                speed = None if k % 2 else float(rng.uniform(0.5, 3.0))
                a, b = fast.step(d, dt, speed=speed), ref.step(d, dt, speed=speed)
            _same(a, b, (trial, k))
        fast._sync()
        for name in ("_psi_hold", "_psi_ref", "_gamma_ref", "_i_psi", "_i_path", "_i_theta",
                     "_i_speed"):
            assert getattr(fast.autopilot, name) == getattr(ref.autopilot, name), name
        assert fast._s == ref._s


def test_auv_with_slower_autopilot_and_other_limits():
    rng = np.random.default_rng(941)
    fast, ref = _pair(lambda: AUV(REMUS100_MSS, autopilot_speed=0.6, fin_max=0.2,
                                  fin_rate=0.3, thrust_tau=0.0, speed=1.3))
    d = _direction(rng, 3)
    for k in range(300):
        if k % 30 == 0:
            d = _direction(rng, 3)
        _same(fast.step(d, 0.1), ref.step(d, 0.1), k)


def test_auv_with_a_subclassed_autopilot_keeps_the_python_path():
    class Mine(HeadingDepthAutopilot):
        def update(self, *args):
            return 0.0, 0.0, 5.0

    jit.set_enabled(True)
    try:
        v = AUV(REMUS100_MSS, autopilot=Mine())
    finally:
        jit.set_enabled(None)
    assert v._jit is None
    v.step(np.array([1.0, 0.0, 0.0]), 0.05)
    assert v.state.actuators[2] != 0.0


@pytest.mark.parametrize("make", [
    pytest.param(lambda: Unicycle(), id="unicycle"),
    pytest.param(lambda: Unicycle(speed=1.0, turn_rate=0.7, accel=0.5, max_substep=0.02),
                 id="unicycle-slow"),
    pytest.param(lambda: PointVehicle(2), id="point-2d"),
    pytest.param(lambda: PointVehicle(3, speed=1.3), id="point-3d"),
])
def test_ground_and_point_compiled_step_is_the_reference_bit_for_bit(make):
    rng = np.random.default_rng(942)
    fast, ref = _pair(make)
    D = fast.dimension
    for trial in range(3):
        pos = rng.uniform(-20, 20, size=D)
        yaw = float(rng.uniform(-math.pi, math.pi))
        _same(fast.reset(pos, yaw), ref.reset(pos, yaw), "reset")
        d = _direction(rng, D)
        for k in range(500):
            if k % 17 == 0:
                d = _direction(rng, D)
                if D == 3 and k % 51 == 0:
                    d = np.array([0.0, 0.0, -1.0])  # vertical: the heading is held
            dt = (0.05, 0.13, 0.01)[k % 3]
            speed = None if k % 2 else float(rng.uniform(0.0, 2.5))
            _same(fast.step(d, dt, speed=speed), ref.step(d, dt, speed=speed), (trial, k))


MODELS = [pytest.param(lambda: AUV(REMUS100_MSS), id="auv-mss"),
          pytest.param(lambda: AUV(REMUS100, current=(0.2, 0.1, 0.0)), id="auv-prestero"),
          pytest.param(lambda: Unicycle(), id="unicycle"),
          pytest.param(lambda: PointVehicle(2), id="point-2d"),
          pytest.param(lambda: PointVehicle(3), id="point-3d")]


@pytest.mark.parametrize("make", MODELS)
def test_advance_is_steps_one_by_one(make):
    """``advance(d, dt, speed, m)``: the states of m ``step`` calls, compiled or not."""
    rng = np.random.default_rng(943)
    fast, ref = _pair(make)
    D = fast.dimension
    for k in range(60):
        d = _direction(rng, D)
        m = int(rng.integers(1, 5))
        speed = None if k % 2 else float(rng.uniform(0.5, 2.0))
        states = fast.advance(d, 0.05, speed, m)
        assert len(states) == m and states[-1] is fast.state
        for j, s in enumerate(states):
            _same(s, ref.step(d, 0.05, speed=speed), (k, j))
    plain = ref.advance(d, 0.05, None, 2)  # the reference path too
    assert len(plain) == 2 and plain[-1] is ref.state
    for bad in (0, -1, 1.5, True):
        with pytest.raises(apfnav.errors.InputError, match="steps"):
            fast.advance(d, 0.05, None, bad)


def test_states_are_fresh_arrays_each_step():
    fast, _ = _pair(lambda: AUV(REMUS100_MSS))
    a = fast.step(np.array([1.0, 0.0, 0.0]), 0.05)
    pos = a.position.copy()
    b = fast.step(np.array([1.0, 0.0, 0.0]), 0.05)
    assert np.array_equal(a.position, pos)  # the earlier state is not overwritten
    assert not np.shares_memory(a.position, b.position)


# -- closed loop ----------------------------------------------------------------------
UNICYCLE_2D = """
name = "unicycle-gap"
dimension = 2
dt = 0.05
duration = 60
[start]
position = [0.0, 0.0]
[goal]
position = [20.0, 1.0]
radius = 1.0
[vehicle]
model = "unicycle"
speed = 1.5
radius = 0.3
[sensor]
model = "omni"
range = 6.0
rays = 36
[[obstacles]]
type = "circle"
center = [9.0, 0.5]
radius = 1.5
"""


def _simulate(scn, controller, vehicle_jit: bool, monkeypatch):
    """A run with the vehicle kernels on or off and everything else as the environment
    has it (the vehicle modules ask their own ``_cjit`` reference)."""
    from apfnav.sim.vehicles import auv, point, unicycle

    class Switch:
        @staticmethod
        def enabled() -> bool:
            return vehicle_jit

    with monkeypatch.context() as m:
        for mod in (auv, point, unicycle):
            m.setattr(mod, "_cjit", Switch)
        return apfnav.simulate(scn, controller, record_hits=False)


CLOSED = [pytest.param(name, c, id=f"{name}-{c}") for name in builtin_scenarios()
          for c in (("potential", "plain", "sequential") if "3d" in name
                    else ("potential", "plain"))] + [
    pytest.param("unicycle", "potential", id="unicycle-potential")]


@pytest.mark.parametrize("name, controller", CLOSED)
def test_closed_loop_runs_are_the_same_with_the_vehicle_kernels(name, controller,
                                                                 monkeypatch):
    scn = parse_scenario(UNICYCLE_2D) if name == "unicycle" else load_scenario(name)
    fast = _simulate(scn, controller, True, monkeypatch)
    ref = _simulate(scn, controller, False, monkeypatch)
    assert fast.outcome == ref.outcome
    assert fast.metrics == ref.metrics  # exactly: the same floats
    for f in ("t", "position", "attitude", "speed", "actuators"):
        np.testing.assert_array_equal(getattr(fast.trajectory, f), getattr(ref.trajectory, f))


def test_warm_up_and_generated_modules_in_the_cache_dir(tmp_path, monkeypatch):
    jit.set_enabled(True)
    try:
        assert vehicles.warm_up() is True
    finally:
        jit.set_enabled(None)
    files = list(jit_vehicle.cache_dir().glob("apfnav_jit_auv_*.py"))
    assert len(files) >= 2  # one per REMUS 100 parameter set
    monkeypatch.setenv("APFNAV_CACHE_DIR", str(tmp_path / "c"))
    assert jit_vehicle.cache_dir() == tmp_path / "c" and (tmp_path / "c").is_dir()


def test_numba_not_imported_when_switched_off():
    code = ("import sys; import apfnav; from apfnav.sim.vehicles import AUV, Unicycle, "
            "PointVehicle; import numpy as np\n"
            "v = AUV(); v.step(np.array([1.0, 0, 0]), 0.05); Unicycle().step(np.ones(2), 0.1)\n"
            "PointVehicle(3).step(np.ones(3), 0.1)\n"
            "assert v._jit is None and 'numba' not in sys.modules, sorted(sys.modules)")
    env = {**os.environ, "APFNAV_JIT": "0"}
    subprocess.run([sys.executable, "-c", code], env=env, check=True)


@pytest.mark.parametrize("name", ["vertical-3d", "deadlock-2d"])
def test_simulate_with_and_without_advance_is_the_same_run(name, monkeypatch):
    """The run loop's block stepping (``advance`` between control steps) changes nothing:
    the same as a vehicle stepped one ``step`` at a time."""
    from apfnav.sim.vehicles import _common

    scn = load_scenario(name)
    fast = apfnav.simulate(scn, "potential", record_hits=False)
    with monkeypatch.context() as m:  # every built-in vehicle has advance from the mixin
        m.delattr(_common.CompiledAdvance, "advance")
        slow = apfnav.simulate(scn, "potential", record_hits=False)
    assert fast.outcome == slow.outcome and fast.metrics == slow.metrics
    for f in ("t", "position", "attitude", "speed", "actuators", "mode", "memory_size"):
        np.testing.assert_array_equal(getattr(fast.trajectory, f), getattr(slow.trajectory, f))


def test_a_kernel_that_cannot_be_built_falls_back_to_python(monkeypatch):
    def broken(*args):
        raise OSError("read-only file system")

    monkeypatch.setattr(jit_vehicle, "auv_kernel", broken)
    monkeypatch.delitem(jit_vehicle._state, ("failed", "broken"), raising=False)
    jit.set_enabled(True)
    try:
        with pytest.warns(RuntimeWarning, match="unavailable"):
            v = AUV(REMUS100_MSS)
    finally:
        jit.set_enabled(None)
    assert v._jit is None
    assert v.step(np.array([1.0, 0.0, 0.0]), 0.05).t == 0.05
