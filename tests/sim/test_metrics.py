"""Tests of apfnav.sim.metrics on hand-made trajectories."""

import numpy as np
import pytest

from apfnav.sim.metrics import METRIC_KEYS, compute_metrics, energy_index, path_length
from apfnav.sim.trajectory import TrajectoryRecorder
from apfnav.sim.world import Circle, World


class _S:  # a minimal state for the recorder
    def __init__(self, t, x, act):
        self.t, self.position, self.attitude = t, np.asarray(x, float), np.zeros(3)
        self.speed, self.actuators = 1.0, np.asarray(act, float)


def _traj(points, acts, weights=(1.0, 0.5), escapes=0):
    rec = TrajectoryRecorder(("a", "b"), np.array(weights))
    for k, (p, a) in enumerate(zip(points, acts, strict=True)):
        rec.record(_S(0.5 * k, p, a), "track", 1.0, 0, 0, escapes)
    return rec.freeze(2)


def test_energy_index_is_weighted_total_travel():
    acts = np.array([[0.0, 0.0], [0.1, 1.0], [-0.1, 1.0], [0.0, 3.0]])
    # a: 0.1 + 0.2 + 0.1 = 0.4 rad; b: 1 + 0 + 2 = 3 -> 0.4 + 0.5 * 3
    assert energy_index(acts, np.array([1.0, 0.5])) == pytest.approx(1.9)
    assert path_length(np.array([[0, 0], [3, 4], [3, 0]])) == pytest.approx(9.0)


def test_metrics_of_an_arrival():
    pts = [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]]
    tr = _traj(pts, np.zeros((5, 2)), escapes=2)
    world = World([Circle([2.0, 3.0], 1.0)], 2)
    m = compute_metrics(tr, world, np.array([3.5, 0.0]), goal_radius=0.6, vehicle_radius=0.5)
    assert set(m) == set(METRIC_KEYS)
    assert m["success"] and not m["collided"]
    assert m["time_s"] == pytest.approx(1.5)  # first row within 0.6 m of the goal: x = 3
    assert m["path_length_m"] == pytest.approx(3.0)  # counted up to arrival
    assert m["min_clearance_m"] == pytest.approx(3.0 - 1.0 - 0.5)
    assert m["escapes"] == 2


def test_collision_before_goal_is_not_success():
    pts = [[0, 0], [1, 0], [2, 0], [3, 0]]
    world = World([Circle([1.0, 0.8], 0.6)], 2)
    m = compute_metrics(_traj(pts, np.zeros((4, 2))), world, np.array([3.0, 0.0]),
                        goal_radius=0.1, vehicle_radius=0.4, count_escapes=False)
    assert m["collided"] and not m["success"] and m["time_s"] is None
    assert m["min_clearance_m"] < 0
    assert m["escapes"] is None
