"""Tests of apfnav.control.field: eq. 1-4, vectorisation, softening."""

import numpy as np
import pytest

from apfnav.control.field import (
    DEFAULT_MIN_DISTANCE,
    gradient,
    potential,
    repulsion,
    repulsion_inverse,
)
from apfnav.errors import InputError


def _numeric_gradient(x, obs, dest, w_o, w_d, h=1e-6):
    g = np.zeros_like(x)
    for i in range(x.shape[-1]):
        e = np.zeros(x.shape[-1])
        e[i] = h
        up = potential(x + e, obs, dest, w_o, w_d)
        down = potential(x - e, obs, dest, w_o, w_d)
        g[..., i] = (up - down) / (2 * h)
    return g


@pytest.mark.parametrize("dim", [2, 3])
def test_potential_is_eq_1_to_3_exactly(dim):
    rng = np.random.default_rng(1)
    obs = rng.uniform(-5, 5, (4, dim))
    dest = rng.uniform(-5, 5, dim)
    x = rng.uniform(-5, 5, dim) + 20
    w_o = rng.uniform(0.5, 2, 4)
    expected = sum(w / np.linalg.norm(x - o) for w, o in zip(w_o, obs, strict=True))
    expected -= 1.7 / np.linalg.norm(x - dest)
    assert potential(x, obs, dest, w_o, 1.7) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_matches_finite_differences_for_many_points(dim):
    rng = np.random.default_rng(2)
    obs = rng.uniform(-10, 10, (7, dim))
    dest = rng.uniform(-10, 10, dim)
    x = rng.uniform(-12, 12, (50, dim))
    # keep away from singularities
    far = (np.linalg.norm(x[:, None] - obs[None], axis=2).min(1) > 0.5) & (
        np.linalg.norm(x - dest, axis=1) > 0.5
    )
    x = x[far]
    w_o = rng.uniform(0.1, 3, 7)
    g = gradient(x, obs, dest, w_o, 2.5)
    assert g.shape == x.shape
    num = _numeric_gradient(x, obs, dest, w_o, 2.5)
    np.testing.assert_allclose(g, num, rtol=1e-6, atol=1e-9 * np.abs(num).max())


def test_batched_query_matches_single_queries():
    rng = np.random.default_rng(3)
    obs = rng.uniform(-5, 5, (5, 3))
    dest = np.array([9.0, 1.0, -2.0])
    xs = rng.uniform(-5, 5, (3, 4, 3))
    g = gradient(xs, obs, dest, 1.0, 1.0)
    p = potential(xs, obs, dest, 1.0, 1.0)
    assert g.shape == (3, 4, 3) and p.shape == (3, 4)
    for idx in np.ndindex(3, 4):
        np.testing.assert_allclose(g[idx], gradient(xs[idx], obs, dest, 1.0, 1.0), rtol=1e-12)
        assert p[idx] == pytest.approx(potential(xs[idx], obs, dest, 1.0, 1.0), rel=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_no_obstacles_gradient_points_away_from_goal(dim):
    dest = np.zeros(dim)
    x = np.ones(dim)
    g = gradient(x, np.empty((0, dim)), dest, 1.0, 1.0)
    # -grad points at the destination
    np.testing.assert_allclose(-g / np.linalg.norm(g), -x / np.linalg.norm(x))


def test_query_exactly_on_obstacle_and_destination_is_finite():
    obs = np.array([[1.0, 2.0, 3.0]])
    dest = np.array([5.0, 5.0, 5.0])
    for x in (obs[0], dest):
        assert np.isfinite(potential(x, obs, dest, 1.0, 1.0))
        assert np.isfinite(gradient(x, obs, dest, 1.0, 1.0)).all()
    # on the obstacle the obstacle term's gradient vanishes: only the goal term remains
    g_on = gradient(obs[0], obs, dest, 1.0, 1.0)
    np.testing.assert_allclose(g_on, gradient(obs[0], np.empty((0, 3)), dest, 0.0, 1.0))


def test_softening_is_continuous_at_min_distance():
    obs = np.zeros((1, 2))
    dest = np.array([100.0, 0.0])
    r = DEFAULT_MIN_DISTANCE
    inside = potential(np.array([r * (1 - 1e-9), 0.0]), obs, dest, 1.0, 0.0)
    outside = potential(np.array([r * (1 + 1e-9), 0.0]), obs, dest, 1.0, 0.0)
    assert inside == pytest.approx(outside, rel=1e-6)
    assert potential(np.zeros(2), obs, dest, 1.0, 0.0) == pytest.approx(1.5 / r)


def test_shape_errors_name_the_argument():
    with pytest.raises(InputError, match="obstacles"):
        gradient(np.zeros(3), np.zeros((2, 2)), np.ones(3), 1.0, 1.0)
    with pytest.raises(InputError, match="destination"):
        gradient(np.zeros(3), np.zeros((2, 3)), np.ones(2), 1.0, 1.0)
    with pytest.raises(InputError, match="w_o"):
        gradient(np.zeros(3), np.zeros((2, 3)), np.ones(3), np.ones(3), 1.0)
    with pytest.raises(ValueError, match="min_distance"):
        potential(np.zeros(3), np.zeros((2, 3)), np.ones(3), 1.0, 1.0, min_distance=0.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_hot_path_repulsion_is_minus_the_obstacle_gradient(dim):
    rng = np.random.default_rng(5)
    obs = rng.uniform(-10, 10, (40, dim))
    w = rng.uniform(0.1, 3.0, 40)
    x = rng.uniform(-10, 10, dim)
    off = obs - x
    dist = np.linalg.norm(off, axis=1)
    push = repulsion(off, dist, w, DEFAULT_MIN_DISTANCE)
    # the destination term alone, subtracted: what is left is the obstacles' -grad P
    dest = x + 1e3
    expected = -(gradient(x, obs, dest, w, 1.0) - gradient(x, obs[:0], dest, w[:0], 1.0))
    np.testing.assert_allclose(push, expected, rtol=1e-10)
    inv = 1 / np.maximum(dist, DEFAULT_MIN_DISTANCE)
    np.testing.assert_array_equal(repulsion_inverse(off, inv, w), push)


def test_hot_path_repulsion_of_mirror_pairs_is_exactly_symmetric():
    off = np.array([[5.0, 1.3], [5.0, -1.3], [7.0, 0.7], [7.0, -0.7]])
    push = repulsion(off, np.linalg.norm(off, axis=1), np.array([1.0, 1.0, 2.0, 2.0]), 0.01)
    assert push[1] == 0.0


def _gradient_cases():
    rng = np.random.default_rng(21)
    for dim in (2, 3):
        for m in (1, 2, 3, 6, 11, 64, 301):
            x = rng.normal(size=dim)
            obs = rng.normal(size=(m, dim)) * 10.0 ** rng.uniform(-3, 2)
            obs[0] = x  # exactly on a coordinate
            if m > 2:
                obs[1] = x + 1e-5  # inside the softening radius
            dest = rng.normal(size=dim) * 40.0
            w = rng.uniform(0.1, 3.0, m)
            yield x, obs, dest, w
            yield x, obs, dest, 0.8
            yield x, obs, x.copy(), w  # on the destination
            bad = obs.copy()
            bad[-1, 0] = np.inf if m % 2 else np.nan
            yield x, bad, dest, w


def test_one_point_gradient_gives_the_numpy_bits():
    # with the kernels on, one float64 point is one compiled call; every other input takes
    # the numpy code: the same bits either way
    from apfnav.control import field, jit

    pytest.importorskip("numba")
    jit.set_enabled(True)
    try:
        n = 0
        for x, obs, dest, w in _gradient_cases():
            ref = field._gradient_numpy(x, obs, dest, w, 1.7, DEFAULT_MIN_DISTANCE)
            np.testing.assert_array_equal(gradient(x, obs, dest, w, 1.7), ref)
            ro = obs.copy()
            ro.flags.writeable = False  # a read-only view (memory.points): numpy's code
            np.testing.assert_array_equal(gradient(x, ro, dest, w, 1.7), ref)
            n += 1
        assert field._fast_state.get("kernel")  # the compiled kernel took part
        assert n > 50
    finally:
        jit.set_enabled(None)


def test_one_point_gradient_errors_are_the_numpy_ones():
    from apfnav.control import jit

    pytest.importorskip("numba")
    calls = [
        ((np.zeros(3), np.zeros((2, 2)), np.ones(3), 1.0, 1.0), {}),
        ((np.zeros(3), np.zeros((2, 3)), np.ones(2), 1.0, 1.0), {}),
        ((np.zeros(3), np.zeros((2, 3)), np.ones(3), np.ones(3), 1.0), {}),
        ((np.zeros(2), np.zeros((2, 2)), np.ones(2), 1.0, 1.0), {"min_distance": 0.0}),
        ((np.zeros(2), np.zeros((2, 2)), np.ones(2), 1.0, 1.0), {"min_distance": -1.0}),
    ]
    for args, kwargs in calls:
        messages = []
        for on in (False, True):
            jit.set_enabled(on)
            try:
                with pytest.raises(InputError) as err:
                    gradient(*args, **kwargs)
            finally:
                jit.set_enabled(None)
            messages.append(str(err.value))
        assert messages[0] == messages[1]
