"""Tests of apfnav.control.jit: the compiled kernels agree with the numpy code."""

import math
import os
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.control import jit
from apfnav.control.memory import ObstacleMemory
from apfnav.control.obstacles import CompiledObstacles

numba = pytest.importorskip("numba")


@pytest.fixture(autouse=True)
def _restore():
    yield
    jit.set_enabled(None)


def _memory_run(on, dim, seed):
    jit.set_enabled(on)
    rng = np.random.default_rng(seed)
    m = ObstacleMemory(dim, 40, merge_distance=0.8, forget_distance=6.0)
    goal = np.full(dim, 50.0)
    for step in range(150):
        x = np.full(dim, 0.2 * step)
        near = rng.uniform(-8, 8, (rng.integers(0, 6), dim)) + x
        again = m.points[rng.integers(0, len(m), 3)] if len(m) else near[:0]
        det = np.concatenate([near, again + rng.normal(0, 0.2, again.shape)])
        if step % 7 == 0 and len(det):
            det = np.concatenate([det, det[:1] + 0.1])  # two detections on one entry
        m.add(det, float(step), x, goal)
        if step % 30 == 10:
            m.pin_near(x, 4.0)
        m.forget(x, goal, keep_pinned=step % 60 < 40)
    return m


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_merge_kernel_matches_numpy(dim, seed):
    a, b = _memory_run(False, dim, seed), _memory_run(True, dim, seed)
    assert len(a) == len(b) > 0
    np.testing.assert_allclose(b.points, a.points, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(b.last_seen, a.last_seen)
    np.testing.assert_array_equal(b.record_matrix[: len(b), dim], a.record_matrix[: len(a), dim])
    np.testing.assert_array_equal(b.pinned, a.pinned)


def _commands(on, dim, cfg, seed):
    jit.set_enabled(on)
    rng = np.random.default_rng(seed)
    goal = np.zeros(dim)
    goal[0] = 200.0
    ctrl = AvoidanceController(cfg, goal)
    assert isinstance(ctrl.obstacles, CompiledObstacles) is on
    obstacles = rng.uniform([10] + [-6] * (dim - 1), [190] + [6] * (dim - 1), (60, dim))
    out = []
    x = np.zeros(dim)
    for k in range(600):
        x = x + np.r_[0.3, rng.normal(0, 0.05, dim - 1)]  # a wobbly open-loop track
        seen = obstacles[np.linalg.norm(obstacles - x, axis=1) < cfg.sensor_range]
        det = seen + rng.normal(0, 0.1, seen.shape)
        out.append(ctrl.step(x, det, 0.2 * k))
    return out


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("cfg", [
    ControllerConfig(sensor_range=15.0),
    ControllerConfig(sensor_range=15.0, braking_factor=0.6, w_o=0.3, deadlock_window=4.0),
    ControllerConfig(sensor_range=15.0, confirm_hits=3),
], ids=["default", "auv-like", "confirm"])
def test_controller_commands_match_numpy(dim, cfg):
    a, b = _commands(False, dim, cfg, 4), _commands(True, dim, cfg, 4)
    assert [c.mode for c in a] == [c.mode for c in b]
    assert [c.memory_size for c in a] == [c.memory_size for c in b]
    assert any(c.memory_size for c in a)
    np.testing.assert_allclose([c.direction for c in b], [c.direction for c in a],
                               rtol=0, atol=1e-9)


def test_clutter_extensions_stay_on_numpy():
    jit.set_enabled(True)
    cfg = ControllerConfig(sensor_range=5.0, speed_clearance=1.0)
    ctrl = AvoidanceController(cfg, np.array([10.0, 0.0]))
    assert not isinstance(ctrl.obstacles, CompiledObstacles)
    ctrl = AvoidanceController(ControllerConfig(), np.array([10.0, 0.0]))
    assert isinstance(ctrl.obstacles, CompiledObstacles)


def test_environment_switch_turns_the_kernels_off():
    code = "from apfnav.control import jit; print(jit.enabled())"
    env = {**os.environ, "APFNAV_JIT": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == "False"
    env["APFNAV_JIT"] = "1"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == "True"


def test_memory_and_controller_fix_their_backend_when_constructed():
    jit.set_enabled(False)
    ctrl = AvoidanceController(ControllerConfig(speed_clearance=1.0), np.array([10.0, 0.0]))
    assert not ctrl.memory._jit
    jit.set_enabled(True)
    assert not ctrl.memory._jit  # unchanged by the switch
    look = AvoidanceController(ControllerConfig(speed_clearance=1.0), np.array([10.0, 0.0]))
    # memory kernels, numpy field pass
    assert look.memory._jit and not isinstance(look.obstacles, CompiledObstacles)
    assert ObstacleMemory(2, 4, 0.5, 10.0, use_jit=False)._jit is False


def test_a_swapped_larger_memory_is_handled():
    goal = np.array([100.0, 0.0])
    pts = np.column_stack([np.linspace(5, 15, 40), np.linspace(-8, 8, 40)])
    cmds = []
    for on in (False, True):
        jit.set_enabled(on)
        ctrl = AvoidanceController(ControllerConfig(sensor_range=20.0, capacity=4), goal)
        ctrl.memory = ObstacleMemory(2, 64, 0.5, 30.0)
        cmds.append(ctrl.step(np.zeros(2), pts, 0.0))
    assert cmds[1].memory_size == cmds[0].memory_size > 4  # more than the old buffer
    np.testing.assert_allclose(cmds[1].direction, cmds[0].direction, atol=1e-12)


def test_float32_inputs_give_the_float64_result():
    from types import SimpleNamespace

    goal = np.array([100.0, 0.0, 0.0])
    det = np.array([[8.0, 1.0, 0.0]])
    out = []
    for dtype in (np.float64, np.float32):
        ctrl = AvoidanceController(ControllerConfig(sensor_range=20.0), goal)
        state = SimpleNamespace(velocity=np.array([1.0, 0.2, 0.0], dtype=dtype))
        out.append(ctrl.step(np.zeros(3, dtype=dtype), det.astype(dtype), 0.0, state).direction)
    np.testing.assert_allclose(out[1], out[0], rtol=1e-6)


def test_uncompiled_fma_propagates_inf_and_nan_and_overflows_to_inf():
    assert jit.fma(2.0, 3.0, 1.0) == 7.0
    assert math.isnan(jit.fma(math.nan, 1.0, 0.0))
    assert jit.fma(math.inf, 2.0, 1.0) == math.inf
    assert jit.fma(1e200, 1e200, 0.0) == math.inf
    assert jit.fma(0.1, 0.1, -0.01) == float(Fraction(0.1) ** 2 - Fraction(0.01))  # rounded once


def test_closest_approach_kernel_runs_uncompiled_alike():
    # the plain-Python kernel (its fused multiply-add exact in rationals) gives the bits of
    # the compiled one
    rng = np.random.default_rng(5)
    for dim in (2, 3):
        K, S, M = 3, 4, 5
        flat = rng.normal(size=(K * S, dim)) * 20.0
        qt = np.ascontiguousarray(rng.normal(size=(M, dim)).T * 20.0)
        p2 = np.einsum("nd,nd->n", flat, flat)
        r2 = np.einsum("dm,dm->m", qt, qt)
        out = []
        for kernel in (jit.closest_approach, jit._closest_approach_py):
            closest2, hit = np.empty((K, M)), np.empty((K, S), dtype=np.bool_)
            kernel(flat, S, qt, p2, r2, 400.0, closest2, hit)
            out.append((closest2, hit))
        np.testing.assert_array_equal(out[0][0], out[1][0])
        np.testing.assert_array_equal(out[0][1], out[1][1])
        assert out[0][1].any() and not out[0][1].all()
