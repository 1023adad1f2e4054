"""Tests of the one-call step (apfnav.control.jit.track_kernel): the same bits as the
stage-by-stage compiled step, one numba dispatch per step (tracking or escaping), the same
input errors."""

import copy
import pickle
from types import SimpleNamespace

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.control import jit
from apfnav.errors import InputError

numba = pytest.importorskip("numba")


@pytest.fixture(autouse=True)
def _restore():
    jit.set_enabled(True)
    yield
    jit.set_enabled(None)


CONFIGS = {
    "default": {},
    "braking": {"braking_factor": 0.6, "w_o": 0.3, "deadlock_window": 4.0},
    "confirm": {"confirm_hits": 3},
    "full": {"capacity": 12, "memory_relevance": "goal"},
    "full-distance": {"capacity": 12, "memory_relevance": "distance"},
    "fixed-goal-weight": {"adapt_goal_weight": False, "approach_gain": 0.0},
    "escapes": {"deadlock_window": 2.0, "alternation_steps": 3},
}


def _pair(cfg: ControllerConfig, goal: np.ndarray):
    """A controller on the one-call step and one on the stage-by-stage compiled step."""
    fast = AvoidanceController(cfg, goal)
    slow = AvoidanceController(cfg, goal)
    assert fast._fast is not None
    slow._fast = None
    return fast, slow


def _drive(ctrl, dim, seed, with_state, steps=300, t0=0.0):
    rng = np.random.default_rng(seed)
    obstacles = rng.uniform([6] + [-5] * (dim - 1), [55] + [5] * (dim - 1), (50, dim))
    obstacles[0, 1:] = 0.0  # one on the start-goal line
    x = np.zeros(dim)
    out = []
    for k in range(steps):
        move = np.r_[0.15, rng.normal(0, 0.05, dim - 1)]
        if 100 < k < 170:
            move = move * 0.0  # held still: the deadlock detector fires
        x = x + move
        seen = obstacles[np.linalg.norm(obstacles - x, axis=1) < 15.0]
        det = seen + rng.normal(0, 0.1, seen.shape)
        if k % 17 == 3 and len(det):
            det[0, -1] = np.nan  # a no-return
        if k % 13 == 5:
            det = det[:0]
        if k % 29 == 7:
            det = np.asfortranarray(det)  # not C-contiguous
        if k % 31 == 9:
            det = det.tolist()
        state = None
        if with_state:
            vel = move / 0.2
            state = SimpleNamespace(velocity=vel.astype(np.float32) if k % 2 else vel)
        if k == 200:
            ctrl.reset()
        c = ctrl.step(x, det, t0 + (0.2 * k if k < 200 else 0.2 * (k - 200)), state)
        out.append((c, ctrl.memory.record_matrix[: len(ctrl.memory)].copy()))
    return out


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", sorted(CONFIGS))
@pytest.mark.parametrize("with_state", [False, True])
def test_one_call_step_gives_the_stage_by_stage_bits(dim, name, with_state):
    cfg = ControllerConfig(sensor_range=15.0, **CONFIGS[name])
    goal = np.zeros(dim)
    goal[0] = 60.0
    fast, slow = _pair(cfg, goal)
    a, b = _drive(fast, dim, 3 + dim, with_state), _drive(slow, dim, 3 + dim, with_state)
    for (ca, ra), (cb, rb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(ca.direction, cb.direction)
        assert (ca.mode, ca.w_d, ca.memory_size, ca.escapes, ca.speed) == (
            cb.mode, cb.w_d, cb.memory_size, cb.escapes, cb.speed)
        np.testing.assert_array_equal(ra, rb)
    assert any(c.memory_size for c, _ in a)
    if name == "escapes":
        assert any(c.mode == "escape" for c, _ in a)
    if name.startswith("full"):
        assert max(c.memory_size for c, _ in a) == 12


@pytest.mark.parametrize("goal", [[100.0, 0.0], [100.0, 0.0, 0.0], [0.0, 0.0, 100.0]],
                         ids=["2d", "3d", "3d-vertical"])
def test_head_on_braking_takes_the_tie_break_side_alike(goal):
    # an obstacle exactly ahead: the push is against the heading with no sideways part
    goal = np.array(goal)
    ahead = goal / np.linalg.norm(goal) * 5.0
    cfg = ControllerConfig(sensor_range=15.0, braking_factor=0.5)
    fast, slow = _pair(cfg, goal)
    x = np.zeros(goal.shape[0])
    for k in range(3):
        ca = fast.step(x, ahead[None, :], 0.1 * k)
        cb = slow.step(x, ahead[None, :], 0.1 * k)
        np.testing.assert_array_equal(ca.direction, cb.direction)
    assert abs(ca.direction @ (goal / np.linalg.norm(goal))) < 0.999  # it turned sideways


def test_a_tracking_step_is_one_compiled_call(monkeypatch):
    cfg = ControllerConfig(sensor_range=15.0, capacity=6)
    ctrl = AvoidanceController(cfg, np.array([60.0, 0.0]))
    calls = []
    kernel = ctrl._fast[3]

    def counted(*args):
        calls.append(1)
        return kernel(*args)

    ctrl._fast = ctrl._fast[:3] + (counted,) + ctrl._fast[4:]

    def refuse(*args, **kwargs):
        raise AssertionError("a second dispatch in the step")

    for name in ("merge", "field_pass", "insert_full", "closest_approach"):
        monkeypatch.setattr(jit, name, refuse)
    rng = np.random.default_rng(2)
    for k in range(40):  # inserts, merges, a full memory, forgetting as it passes
        x = np.array([0.5 * k, 0.0])
        ctrl.step(x, x + rng.uniform([-3, -4], [8, 4], (4, 2)), 0.1 * k)
    assert len(calls) == 40
    assert len(ctrl.memory) == 6
    # and in Figure 3's escape too: a still vehicle is found in a deadlock
    ctrl = AvoidanceController(ControllerConfig(sensor_range=15.0, **CONFIGS["escapes"]),
                               np.array([60.0, 0.0]))
    kernel = ctrl._fast[3]
    ctrl._fast = ctrl._fast[:3] + (counted,) + ctrl._fast[4:]
    calls.clear()
    modes = [ctrl.step(np.zeros(2), np.array([[4.0, 0.0], [4.0, 0.5]]), 0.1 * k).mode
             for k in range(120)]
    assert len(calls) == 120
    assert "escape" in modes and modes.count("escape") > 10


def test_steps_compile_nothing_beyond_the_warm_up():
    # lists, Fortran-ordered and float32 inputs are converted before the kernel: its one
    # compiled signature (from jit.warm_up, both dimensions) serves every step
    for dim in (2, 3):
        goal = np.zeros(dim)
        goal[0] = 60.0
        for name in ("default", "braking", "full"):
            ctrl = AvoidanceController(ControllerConfig(sensor_range=15.0, **CONFIGS[name]),
                                       goal)
            _drive(ctrl, dim, 11, True, steps=120)
    assert len(jit.track_kernel().signatures) == 1


def test_input_errors_are_the_same_on_the_one_call_step():
    goal = np.array([60.0, 0.0])
    cases = [
        (np.array([np.nan, 0.0]), np.zeros((1, 2)), 0.0),
        (np.zeros(3), np.zeros((1, 2)), 0.0),
        (np.zeros(2), np.zeros((1, 3)), 0.0),
        (np.zeros(2), np.zeros(2), 0.0),
        (np.zeros(2), np.zeros((1, 2)), float("inf")),
        (np.zeros(2), np.zeros((1, 2)), "1"),
    ]
    for position, det, t in cases:
        messages = []
        for on in (False, True):
            jit.set_enabled(on)
            ctrl = AvoidanceController(ControllerConfig(), goal)
            assert (ctrl._fast is not None) is on
            with pytest.raises(InputError) as err:
                ctrl.step(position, det, t)
            messages.append(str(err.value))
        assert messages[0] == messages[1]
    ctrl.step(np.zeros(2), None, 1.0)
    with pytest.raises(InputError, match="previous step"):
        ctrl.step(np.zeros(2), None, 0.5)


def test_dot_mode_describes_numpys_dot():
    mode = jit.dot_mode()
    assert mode is not None  # x86-64 OpenBLAS: fused; a plain loop: False
    rng = np.random.default_rng(9)
    for dim in (2, 3):
        for _ in range(200):
            a, b = rng.normal(size=dim) * 3.0, rng.normal(size=dim) * 3.0
            assert jit._dot_chain(a.tolist(), b.tolist(), mode) == float(np.dot(a, b))


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copied_controller_steps_on_alike(how):
    # the one-call step's buffers are views of one array: a copy prepares its own
    cfg = ControllerConfig(sensor_range=15.0, **CONFIGS["escapes"])
    ctrl = AvoidanceController(cfg, np.array([60.0, 0.0]))
    a = _drive(ctrl, 2, 5, True, steps=80)
    twin = pickle.loads(pickle.dumps(ctrl)) if how == "pickle" else copy.deepcopy(ctrl)
    assert twin._fast is not None and twin._fast[0] is twin.memory
    rest = [_drive(c, 2, 6, True, steps=150, t0=100.0) for c in (ctrl, twin)]
    for (ca, ra), (cb, rb) in zip(*rest, strict=True):
        np.testing.assert_array_equal(ca.direction, cb.direction)
        assert (ca.mode, ca.w_d, ca.memory_size, ca.escapes) == (
            cb.mode, cb.w_d, cb.memory_size, cb.escapes)
        np.testing.assert_array_equal(ra, rb)
    assert any(c.mode == "escape" for c, _ in rest[0]) and a
