"""Tests of apfnav.control.deadlock."""

import numpy as np

from apfnav.control.deadlock import DeadlockMonitor, escape_side, perpendicular_basis


def test_no_progress_over_window_is_a_deadlock():
    m = DeadlockMonitor(window=5.0, progress_ratio=0.1, min_progress=0.5, alternation_steps=0)
    # circling: moves but gets no closer
    hits = [m.update(0.1 * k, np.array([np.cos(0.1 * k), np.sin(0.1 * k)]), 10.0, 0.0)
            for k in range(100)]
    assert not any(hits[:49]) and all(hits[51:])


def test_steady_progress_is_not_a_deadlock():
    m = DeadlockMonitor(window=5.0, progress_ratio=0.1, min_progress=0.5, alternation_steps=4)
    hits = [m.update(0.1 * k, np.array([0.1 * k, 0.0]), 50.0 - 0.1 * k, 1.0) for k in range(200)]
    assert not any(hits)


def test_alternating_goalward_sign_is_a_deadlock():
    m = DeadlockMonitor(window=100.0, progress_ratio=0.1, min_progress=0.5, alternation_steps=4)
    hits = [m.update(0.1 * k, np.array([0.05 * (k % 2), 0.0]), 10.0, (-1.0) ** k)
            for k in range(6)]
    assert hits == [False, False, False, False, True, True]


def test_stopped_vehicle_is_a_deadlock_and_reset_clears():
    m = DeadlockMonitor(window=2.0, progress_ratio=0.1, min_progress=0.5, alternation_steps=0)
    hits = [m.update(0.1 * k, np.zeros(3), 10.0, 0.0) for k in range(30)]
    assert hits[-1]
    m.reset()
    assert not m.update(3.0, np.zeros(3), 10.0, 0.0)


def test_escape_side_follows_the_push_else_left():
    g = np.array([1.0, 0.0])
    np.testing.assert_array_equal(escape_side(np.array([-1.0, 0.0]), g), [0.0, 1.0])  # tie: left
    np.testing.assert_array_equal(escape_side(np.array([-1.0, -0.2]), g), [0.0, -1.0])
    g3 = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(escape_side(np.array([-1.0, 0, 0]), g3), [0, 1, 0])
    np.testing.assert_allclose(escape_side(np.array([-1.0, 0, 0.3]), g3), [0, 0, 1])


def test_perpendicular_basis_is_orthonormal_even_for_vertical_goal():
    for g in (np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), np.array([0.3, -0.4, 0.866])):
        g = g / np.linalg.norm(g)
        for v in perpendicular_basis(g):
            assert abs(v @ g) < 1e-12 and abs(np.linalg.norm(v) - 1) < 1e-12
