"""Tests of apfnav.control.memory: merge, thin, capacity, forget, pin."""

import numpy as np
import pytest

from apfnav.control import jit
from apfnav.control.memory import ObstacleMemory
from apfnav.errors import ConfigError

# every test runs with the numpy code and with the compiled kernels (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("kernel_backend")

X0 = np.zeros(2)
GOAL = np.array([100.0, 0.0])


def test_merges_close_detection_into_existing_entry():
    m = ObstacleMemory(2, 10, merge_distance=0.5, forget_distance=5.0)
    m.add(np.array([[10.0, 0.0]]), 0.0, X0, GOAL)
    m.add(np.array([[10.2, 0.0]]), 1.0, X0, GOAL)
    assert len(m) == 1
    np.testing.assert_allclose(m.points[0], [10.1, 0.0])  # running mean
    assert m.last_seen[0] == 1.0
    m.add(np.array([[11.0, 0.0]]), 2.0, X0, GOAL)
    assert len(m) == 2


def test_thins_a_batch_to_one_per_merge_cell():
    m = ObstacleMemory(3, 100, merge_distance=1.0, forget_distance=5.0)
    det = np.array([[10.1, 0.1, 0.1], [10.2, 0.2, 0.2], [10.3, 0.3, 0.3], [20.0, 0.0, 0.0]])
    m.add(det, 0.0, np.zeros(3), np.array([100.0, 0, 0]))
    assert len(m) == 2
    np.testing.assert_allclose(m.points[0], det[0])  # first in input order wins


def test_capacity_drops_behind_then_farthest_and_keeps_pinned():
    m = ObstacleMemory(2, 3, merge_distance=0.1, forget_distance=1e9)
    m.add(np.array([[-5.0, 0.0], [30.0, 0.0], [10.0, 0.0]]), 0.0, X0, GOAL)
    m.pin_near(np.array([30.0, 0.0]), 0.5)
    m.add(np.array([[5.0, 0.0], [20.0, 0.0]]), 1.0, X0, GOAL)
    kept = {tuple(p) for p in m.points}
    # the behind one (-5) and the farthest unpinned ahead (20) go; pinned 30 stays
    assert kept == {(30.0, 0.0), (10.0, 0.0), (5.0, 0.0)}
    assert len(m) == 3
    assert m.pinned.sum() == 1


def test_forgets_behind_and_far_but_not_pinned_unless_asked():
    m = ObstacleMemory(2, 10, merge_distance=0.1, forget_distance=5.0)
    m.add(np.array([[-10.0, 0.0], [-2.0, 0.0], [10.0, 0.0], [-10.0, 3.0]]), 0.0, X0, GOAL)
    m.pin_near(np.array([-10.0, 3.0]), 0.1)
    m.forget(X0, GOAL)
    assert {tuple(p) for p in m.points} == {(-2.0, 0.0), (10.0, 0.0), (-10.0, 3.0)}
    m.forget(X0, GOAL, keep_pinned=False)
    assert {tuple(p) for p in m.points} == {(-2.0, 0.0), (10.0, 0.0)}


def test_pin_point_stores_virtual_obstacle_with_gain_even_when_full():
    m = ObstacleMemory(2, 2, merge_distance=0.1, forget_distance=5.0)
    m.add(np.array([[1.0, 0.0], [50.0, 0.0]]), 0.0, X0, GOAL)
    m.pin_point(np.array([0.5, 0.5]), 1.0, gain=3.0)
    assert len(m) == 2
    assert (0.5, 0.5) in {tuple(p) for p in m.points}
    assert (50.0, 0.0) not in {tuple(p) for p in m.points}
    assert m.gains[m.pinned].tolist() == [3.0]


def test_unpin_seen_keeps_the_virtual_obstacle_pinned_and_frees_the_capacity():
    m = ObstacleMemory(2, 3, merge_distance=0.1, forget_distance=1e9)
    m.add(np.array([[10.0, 0.0], [12.0, 0.0]]), 0.0, X0, GOAL)
    m.pin_near(np.array([11.0, 0.0]), 5.0)
    m.pin_point(np.array([0.0, 0.0]), 1.0, gain=2.0)
    m.add(np.array([[30.0, 0.0]]), 2.0, X0, GOAL)
    assert (30.0, 0.0) not in {tuple(p) for p in m.points}  # all pinned: dropped
    assert m.unpin_seen() == 1
    assert m.pinned.tolist() == [False, False, True] and m.virtual[m.pinned].all()
    m.add(np.array([[5.0, 0.0]]), 3.0, X0, GOAL)  # now it competes: the farthest goes
    assert {tuple(p) for p in m.points} == {(10.0, 0.0), (5.0, 0.0), (0.0, 0.0)}


def test_views_are_read_only_and_reset_clears():
    m = ObstacleMemory(2, 4, 0.1, 5.0)
    m.add(np.array([[1.0, 1.0]]), 0.0, X0, GOAL)
    with pytest.raises(ValueError):
        m.points[0, 0] = 3.0
    m.reset()
    assert len(m) == 0 and m.points.shape == (0, 2)


def test_deterministic():
    rng = np.random.default_rng(0)
    batches = [rng.uniform(-20, 20, (30, 3)) for _ in range(10)]
    results = []
    for _ in range(2):
        m = ObstacleMemory(3, 64, 1.0, 5.0)
        for k, b in enumerate(batches):
            m.add(b, float(k), np.zeros(3), np.array([50.0, 0, 0]))
            m.forget(np.array([k, 0.0, 0.0]), np.array([50.0, 0, 0]))
        results.append(m.points.copy())
    np.testing.assert_array_equal(results[0], results[1])
    assert 0 < len(results[0]) <= 64


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"capacity": 0}, "capacity"),
        ({"capacity": 2.5}, "capacity"),
        ({"merge_distance": -1.0}, "merge_distance"),
        ({"merge_distance": float("nan")}, "merge_distance"),
        ({"forget_distance": 0.0}, "forget_distance"),
        ({"dimension": 4}, "dimension"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, name):
    args = {"dimension": 2, "capacity": 4, "merge_distance": 0.5, "forget_distance": 5.0}
    args.update(kwargs)
    with pytest.raises(ConfigError, match=name):
        ObstacleMemory(**args)


def test_forget_with_precomputed_geometry_matches_and_returns_the_kept_mask():
    pts = np.array([[-10.0, 0.0], [-2.0, 0.0], [10.0, 0.0], [-10.0, 3.0], [-6.0, -1.0]])
    a = ObstacleMemory(2, 10, merge_distance=0.1, forget_distance=5.0)
    b = ObstacleMemory(2, 10, merge_distance=0.1, forget_distance=5.0)
    x = np.array([0.5, 0.2])
    for m in (a, b):
        m.add(pts, 0.0, x, GOAL)
        m.pin_near(np.array([-10.0, 3.0]), 0.1)
    kept_a = a.forget(x, GOAL)
    off = b.offsets_from(x)
    g = (GOAL - x) / np.linalg.norm(GOAL - x)
    kept_b = b.forget(x, GOAL, dist2=(off * off).sum(1), along=off @ g)
    np.testing.assert_array_equal(kept_a, [False, True, True, True, False])
    np.testing.assert_array_equal(kept_b, kept_a)
    np.testing.assert_array_equal(a.points, b.points)


def test_detections_merging_into_one_entry_average_together():
    m = ObstacleMemory(2, 10, merge_distance=1.0, forget_distance=50.0)
    m.add(np.array([[5.0, 0.0]]), 0.0, X0, GOAL)
    m.add(np.array([[5.4, 0.0], [5.0, 0.4]]), 1.0, X0, GOAL)  # both merge into entry 0
    np.testing.assert_allclose(m.points, [[(5.0 + 5.4 + 5.0) / 3, 0.4 / 3]])
    np.testing.assert_array_equal(m.last_seen, [1.0])


@pytest.mark.parametrize("k", [20, 300])
def test_thinning_keeps_the_first_point_of_each_cube(k):
    rng = np.random.default_rng(k)
    pts = rng.uniform(-3, 3, (k, 2))
    m = ObstacleMemory(2, 1000, merge_distance=1.0, forget_distance=50.0)
    seen, expected = set(), []
    for i, cell in enumerate(np.floor(pts).tolist()):
        if tuple(cell) not in seen:
            seen.add(tuple(cell))
            expected.append(i)
    np.testing.assert_array_equal(m._first_per_cell(pts), expected)


@pytest.mark.skipif(not jit.enabled(), reason="the compiled kernels are off")
@pytest.mark.parametrize("dim", [2, 3])
def test_compiled_thinning_is_the_numpy_thinning(dim):
    """Above 32 points the kernels' thinning gives numpy's indices exactly, clustered or
    spread, negative coordinates and points on cube faces included."""
    rng = np.random.default_rng(dim)
    on = ObstacleMemory(dim, 1000, merge_distance=0.11, forget_distance=50.0, use_jit=True)
    off = ObstacleMemory(dim, 1000, merge_distance=0.11, forget_distance=50.0, use_jit=False)
    for k in (33, 100, 720):
        for scale in (0.05, 3.0, 40.0):
            pts = rng.normal(size=(k, dim)) * scale
            pts[::7] = np.round(pts[::7] / 0.11) * 0.11  # on the faces of the cubes
            pts[1::5] = pts[::5][: pts[1::5].shape[0]]  # repeated points
            got, ref = on._first_per_cell(pts), off._first_per_cell(pts)
            assert got.dtype == ref.dtype and np.array_equal(got, ref), (k, scale)
            assert 0 < got.shape[0] <= k


def test_full_memory_drops_the_farther_of_two_entries_behind():
    m = ObstacleMemory(2, 3, merge_distance=0.1, forget_distance=1e9)
    m.add(np.array([[-20.0, 0.0], [-5.0, 0.0], [10.0, 0.0]]), 0.0, X0, GOAL)  # older far one first
    m.add(np.array([[12.0, 1.0]]), 1.0, X0, GOAL)
    assert {tuple(p) for p in m.points} == {(-5.0, 0.0), (10.0, 0.0), (12.0, 1.0)}
