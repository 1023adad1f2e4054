"""The alternative path models of the reachable descent (:mod:`apfnav.control.descent.paths`):
the plan-and-climb model against the arc model and against its own definition."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.control.config import ControllerConfig
from apfnav.control.descent.paths import plan_climb_paths
from apfnav.control.descent.reachable import candidate_directions, path_model, predicted_paths
from apfnav.errors import ConfigError

R, H, L = 20.8, 68.0, 2.5


def unit(el_deg: float, az_deg: float) -> np.ndarray:
    e, a = math.radians(el_deg), math.radians(az_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def test_level_paths_are_the_arc_models():
    """From level flight, a level candidate is flown as the arc model predicts it."""
    h = np.array([1.0, 0.0, 0.0])
    U = candidate_directions(3, 36)
    level = np.abs(U[:, 2]) < 1e-12
    a = predicted_paths(h, U[level], R, H, L, 68)
    b = plan_climb_paths(h, U[level], R, H, L, 68, climb=math.radians(19.0))
    assert b.shape == a.shape
    np.testing.assert_allclose(b, a, atol=2e-3)  # the midpoint rule's error, m
    # and with the vehicle in a turn (the lag run on it)
    bend = (np.array([0.0, 1.0, 0.0]), 1.0 / R)
    np.testing.assert_allclose(plan_climb_paths(h, U[level], R, H, L, 68, bend, climb=0.3),
                               predicted_paths(h, U[level], R, H, L, 68, bend), atol=2e-3)


def test_elevation_is_clipped_to_the_climb():
    """A 20 deg candidate flown by a vehicle that holds 12 deg climbs at 12 deg."""
    h = np.array([1.0, 0.0, 0.0])
    climb = math.radians(12.0)
    p = plan_climb_paths(h, unit(20.0, 0.0)[None, :], R, H, L, 68, climb=climb)[0]
    slope = (p[-1, 2] - p[-10, 2]) / np.linalg.norm(p[-1, :2] - p[-10, :2])
    assert slope == pytest.approx(math.tan(climb), rel=1e-6)
    arc = predicted_paths(h, unit(20.0, 0.0)[None, :], R, H, L, 68)[0]
    assert arc[-1, 2] > p[-1, 2] + 5.0  # the arc model climbs at 20 deg
    # and a dive the same way
    q = plan_climb_paths(h, unit(-20.0, 0.0)[None, :], R, H, L, 68, climb=climb)[0]
    np.testing.assert_allclose(q[:, 2], -p[:, 2], atol=1e-9)


def test_turn_in_plan_and_climb_separately():
    """20 deg up and 60 deg left: the climb is reached after the lag plus 20 deg at
    1 / radius per metre, whatever the turn in plan; the azimuth turns at 1 / radius."""
    h = np.array([1.0, 0.0, 0.0])
    S = 68
    p = plan_climb_paths(h, unit(20.0, 60.0)[None, :], R, H, L, S, climb=0.5)[0]
    s = np.arange(1, S + 1) * H / S
    step = np.diff(np.vstack([np.zeros(3), p]), axis=0)
    gam = np.degrees(np.arcsin(step[:, 2] / np.linalg.norm(step, axis=1)))
    psi = np.degrees(np.arctan2(step[:, 1], step[:, 0]))
    done = s > L + R * math.radians(20.0) + 1.5
    np.testing.assert_allclose(gam[done], 20.0, atol=0.05)
    turning = (s > L + 2.0) & (s < L + R * math.radians(60.0) - 2.0)
    mid = s[turning] - 0.5 * H / S  # the step's middle
    np.testing.assert_allclose(psi[turning], np.degrees((mid - L) / R), atol=0.3)
    straight = s > L + R * math.radians(60.0) + 1.5
    np.testing.assert_allclose(psi[straight], 60.0, atol=0.05)
    # constant speed: each chord a sample spacing long, less the bend's sagitta
    chord = np.linalg.norm(step, axis=1)
    assert np.all(chord <= H / S + 1e-12) and np.all(chord > (H / S) * (1.0 - 1e-3))


def test_behind_turns_left_and_vertical_keeps_the_azimuth():
    h = np.array([1.0, 0.0, 0.0])
    behind = plan_climb_paths(h, np.array([[-1.0, 0.0, 0.0]]), R, H, L, 68, climb=0.3)[0]
    assert behind[20, 1] > 5.0  # to the left (+y)
    up = plan_climb_paths(h, np.array([[0.0, 0.0, 1.0]]), R, H, L, 68, climb=0.3)[0]
    np.testing.assert_allclose(up[:, 1], 0.0, atol=1e-12)
    end = up[-1] - up[-11]
    assert end[2] / end[0] == pytest.approx(math.tan(0.3), rel=1e-6)  # at the climb limit
    assert np.all(np.diff(up[:, 0]) > 0)


def test_two_dimensions_and_bad_arguments():
    h = np.array([1.0, 0.0])
    U = candidate_directions(2, 12)
    with pytest.raises(ValueError, match="3D"):
        plan_climb_paths(h, U, R, H, L, 68, climb=0.3)
    plan = path_model(ControllerConfig(descent="reachable", reach_path_model="plan",
                                       reach_climb_deg=12.0).resolved())
    np.testing.assert_array_equal(plan(h, U, R, H, L, 68), predicted_paths(h, U, R, H, L, 68))
    for climb in (0.0, -0.1, math.pi / 2):
        with pytest.raises(ValueError, match="climb"):
            plan_climb_paths(np.array([1.0, 0, 0]), unit(0, 0)[None], R, H, L, climb=climb)
    with pytest.raises(ValueError, match="radius"):
        plan_climb_paths(np.array([1.0, 0, 0]), unit(0, 0)[None], 0.0, H, L, climb=0.3)


def test_the_configuration_selects_the_model():
    arc = ControllerConfig(descent="reachable", reach_climb_deg=12.0).resolved()
    assert path_model(arc) is predicted_paths  # the default model: the climb is not read
    cfg = ControllerConfig(descent="reachable", reach_path_model="plan",
                           reach_climb_deg=12.0).resolved()
    model = path_model(cfg)
    h, u = np.array([1.0, 0.0, 0.0]), unit(20.0, 0.0)[None, :]
    np.testing.assert_array_equal(model(h, u, R, H, L, 68),
                                  plan_climb_paths(h, u, R, H, L, 68, climb=math.radians(12.0)))
    free = path_model(ControllerConfig(descent="reachable", reach_path_model="plan").resolved())
    top = free(h, unit(20.0, 0.0)[None, :], R, H, L, 68)[0]
    end = top[-1] - top[-11]
    assert end[2] / end[0] == pytest.approx(math.tan(math.radians(20.0)), rel=1e-6)  # no limit
    with pytest.raises(ConfigError, match="reach_path_model"):
        ControllerConfig(descent="reachable", reach_path_model="spline")
    with pytest.raises(ConfigError, match="reach_path_model: read only with descent"):
        ControllerConfig(reach_path_model="plan")
    for bad in (-1.0, 90.0, float("nan")):
        with pytest.raises(ConfigError, match="reach_climb_deg"):
            ControllerConfig(descent="reachable", reach_climb_deg=bad)
    with pytest.raises(ConfigError, match="reach_climb_deg: read only with descent"):
        ControllerConfig(reach_climb_deg=10.0)
