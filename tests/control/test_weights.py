"""Tests of apfnav.control.weights."""

import numpy as np
import pytest

from apfnav.control.weights import WeightKernel, goal_weight, obstacle_weights

KW = dict(base=4.0, behind_factor=0.25, influence=30.0, path_halfwidth=15.0,
          approach_gain=1.0, approach_distance=15.0, min_distance=0.01)


def _w(offsets, heading=(1.0, 0.0, 0.0), goal=(1.0, 0.0, 0.0), **kw):
    off = np.asarray(offsets, float)
    return obstacle_weights(off, np.linalg.norm(off, axis=1), np.asarray(heading),
                            np.asarray(goal), **{**KW, **kw})


def test_weight_rises_when_closing_on_an_obstacle_ahead():
    d = np.array([25.0, 15.0, 10.0, 5.0, 2.0])
    w = _w(np.stack([d, 0 * d, 0 * d], 1))
    assert np.all(np.diff(w) > 0)
    assert w[-1] > 2 * w[0]


def test_behind_far_and_off_path_are_lowered():
    ahead, behind, far, side = _w([[10, 0, 0], [-10, 0, 0], [29, 0, 0], [8, 6, 0]])
    assert behind < 0.3 * ahead
    assert far < 0.1 * ahead
    assert side < ahead
    assert _w([[31.0, 0, 0]])[0] == 0.0


def test_no_approach_gain_means_flat_weight_ahead():
    w = _w([[20.0, 0, 0], [5.0, 0, 0]], approach_gain=0.0)
    assert w[0] == pytest.approx(w[1])
    assert w[0] == pytest.approx(4.0)


def test_goal_weight_makes_pull_independent_of_goal_distance():
    # attractive gradient magnitude w_d(r)/r^2 is w_d for every r beyond near_goal_distance
    for r in (10.0, 100.0, 1000.0):
        assert goal_weight(r, 1.0, 2.5) / r**2 == pytest.approx(1.0)
    assert goal_weight(1.0, 1.0, 2.5) == pytest.approx(6.25)


def _reference_weights(off, heading, goal, *, base, behind_factor, influence, path_halfwidth,
                       approach_gain, approach_distance, min_distance):
    """The module docstring's formula, written out plainly (one coordinate at a time)."""
    out = []
    for o in off:
        r = max(float(np.linalg.norm(o)), min_distance)
        cos = float(o @ heading) / r
        prio = behind_factor + (1 - behind_factor) * (1 + cos) / 2
        reach = min(max((influence - r) / (0.25 * influence), 0.0), 1.0)
        a = float(o @ goal)
        lat = np.sqrt(max(r * r - a * a, 0.0)) if a > 0 else r
        path = 1 / (1 + (lat / path_halfwidth) ** 2)
        rise = min(max(approach_distance / r - 1, 0.0), 10.0)
        appr = 1 + approach_gain * max(cos, 0.0) ** 2 * rise
        out.append(base * prio * reach * path * appr)
    return np.array(out)


@pytest.mark.parametrize("dim", [2, 3])
def test_fast_kernel_matches_the_documented_formula(dim):
    rng = np.random.default_rng(3)
    off = rng.uniform(-35, 35, (200, dim))
    off[0] = 0.0  # on the vehicle: clamped distance
    heading = rng.normal(size=dim)
    heading /= np.linalg.norm(heading)
    goal = rng.normal(size=dim)
    goal /= np.linalg.norm(goal)
    w = obstacle_weights(off, np.linalg.norm(off, axis=1), heading, goal, **KW)
    np.testing.assert_allclose(w, _reference_weights(off, heading, goal, **KW),
                               rtol=1e-12, atol=1e-15)
    w2, inv_r = WeightKernel(**KW)((off * off).sum(1), off @ heading, off @ goal)
    np.testing.assert_allclose(w2, w, rtol=1e-13)
    np.testing.assert_allclose(inv_r, 1 / np.maximum(np.linalg.norm(off, axis=1), 0.01),
                               rtol=1e-14)
