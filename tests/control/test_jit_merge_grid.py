"""The compiled merge's grid search (jit._merge_py) merges exactly as the scan over every
stored entry: the same merged detections, the same entries, the same bits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.control import jit

numba = pytest.importorskip("numba")


def _merge_scan(rec, n, det, merge2, t, max_count, merged):
    """The kernel before the grid: each detection against every entry, lowest index on
    ties (the merge update after the search is the kernel's own)."""
    k, D = det.shape
    nearest = np.empty(k, np.int64)
    hits = 0
    for a in range(k):
        best = np.inf
        bj = 0
        for j in range(n):
            s = 0.0
            for d in range(D):
                q = det[a, d] - rec[j, d]
                s += q * q
            if s < best:
                best = s
                bj = j
        nearest[a] = bj
        merged[a] = best < merge2
        if merged[a]:
            hits += 1
    if hits == 0:
        return 0
    count = np.zeros(n, np.int64)
    unique = True
    for a in range(k):
        if merged[a]:
            count[nearest[a]] += 1
            if count[nearest[a]] > 1:
                unique = False
    if unique:
        for a in range(k):
            if merged[a]:
                j = nearest[a]
                c1 = rec[j, D] + 1.0
                for d in range(D):
                    rec[j, d] += (det[a, d] - rec[j, d]) / c1
                rec[j, D] = min(c1, max_count)
                rec[j, D + 1] = t
        return hits
    sums = np.zeros((n, D))
    for a in range(k):
        if merged[a]:
            for d in range(D):
                sums[nearest[a], d] += det[a, d]
    for j in range(n):
        if count[j]:
            c = rec[j, D]
            h = float(count[j])
            for d in range(D):
                rec[j, d] = (c * rec[j, d] + sums[j, d]) / (c + h)
            rec[j, D] = min(c + h, max_count)
            rec[j, D + 1] = t
    return hits


_scan = numba.njit(cache=False)(_merge_scan)


@pytest.fixture(autouse=True)
def _on():
    jit.set_enabled(True)
    yield
    jit.set_enabled(None)


def _records(points: np.ndarray, rng: np.random.Generator, capacity: int) -> np.ndarray:
    n, D = points.shape
    rec = np.zeros((capacity, D + 5))
    rec[:n, :D] = points
    rec[:n, D] = rng.integers(1, 5, n).astype(float)
    rec[:n, D + 3] = 1.0
    return rec


def _check(points: np.ndarray, det: np.ndarray, md: float, seed: int = 0) -> int:
    rng = np.random.default_rng(seed)
    rec = _records(points, rng, points.shape[0] + 3)
    a, b = rec.copy(), rec.copy()
    det = np.ascontiguousarray(det, dtype=float)
    ma, mb = np.empty(det.shape[0], np.bool_), np.empty(det.shape[0], np.bool_)
    merge2 = md * md
    ha = jit.merge(a, points.shape[0], det, merge2, 3.5, 16.0, ma)
    hb = _scan(b, points.shape[0], det, merge2, 3.5, 16.0, mb)
    assert ha == hb
    np.testing.assert_array_equal(ma, mb)
    np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))
    return ha


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", range(8))
def test_random_clouds(dim, seed):
    rng = np.random.default_rng(seed)
    total = 0
    for _ in range(20):
        n = int(rng.integers(1, 220))
        k = int(rng.integers(1, 600))
        md = float(rng.choice([0.05, 0.3, 1.0, 2.5]))
        span = float(rng.choice([1.0, 10.0, 60.0]))
        pts = rng.uniform(-span, span, (n, dim))
        det = np.concatenate([
            rng.uniform(-span, span, (k // 2, dim)),
            pts[rng.integers(0, n, k - k // 2)] + rng.normal(0, md, (k - k // 2, dim)),
        ])
        total += _check(pts, det, md, seed)
    assert total > 0  # merges happen


@pytest.mark.parametrize("dim", [2, 3])
def test_cell_boundaries_duplicates_and_ties(dim):
    rng = np.random.default_rng(5)
    md = 0.5
    cell = math.sqrt(md * md) * (1.0 + 1e-4)
    # entries on cell boundaries (multiples of the cell side and of the merge distance)
    grid_pts = np.stack(np.meshgrid(*[np.arange(-4, 5)] * dim), axis=-1).reshape(-1, dim)
    for scale in (cell, md, md / 2):
        for shuffle in (False, True):  # shuffled: the grid visits ties out of index order
            _boundaries(grid_pts * scale, md, rng, shuffle)


def _boundaries(pts: np.ndarray, md: float, rng: np.random.Generator, shuffle: bool) -> None:
    dim = pts.shape[1]
    if shuffle:
        pts = pts[rng.permutation(pts.shape[0])]
    pts = np.concatenate([pts, pts[:10]])  # duplicate entries: the lower index wins
    pairs = rng.integers(0, pts.shape[0], (400, 2))
    det = np.concatenate([
        pts + 0.0,  # on the entries (distance 0, duplicated entries: exact ties)
        pts + md,  # exactly the merge distance along x, y (not below: no merge)
        (pts[:-1] + pts[1:]) / 2,  # midpoints: exact ties between neighbours
        (pts[pairs[:, 0]] + pts[pairs[:, 1]]) / 2,
        pts + np.nextafter(md, 0) * np.eye(dim)[0],
        pts * (1 + 1e-16),
        rng.uniform(-3, 3, (300, dim)),
    ])
    det = np.concatenate([det, det[:40]])  # duplicate detections
    assert _check(pts, det, md) > 0


def test_entries_just_below_cell_boundaries_of_any_cell_size_near_the_merge_distance():
    """Entries just below the boundaries of cells of side s, for s swept around the merge
    distance, and detections just under the merge distance from them along the axes: a
    grid whose cells were smaller than the merge distance would miss merges here."""
    md = 0.5
    ks = np.arange(-4, 5, dtype=float)
    for s in md * (1.0 + np.linspace(-3e-4, 3e-4, 61)):
        pts = np.stack(np.meshgrid(ks * s, ks * s), axis=-1).reshape(-1, 2)
        pts = pts - 1e-9 * np.maximum(np.abs(pts), 1.0)  # just below the boundaries
        step = np.nextafter(md, 0.0) * (1.0 - 1e-12)
        det = np.concatenate([pts + step * np.array(e) for e in ((1, 0), (0, 1), (-1, 0), (0, -1))])
        assert _check(pts, det, md) > 0


def test_far_and_huge_coordinates_fall_back_to_the_scan():
    """Enough entries and detections for the grid, but coordinates whose cell indices
    would not be exact: the scan, the same merges."""
    rng = np.random.default_rng(9)
    pts = rng.uniform(-5, 5, (200, 3))
    pts[7] = [1e9, 0.0, 0.0]  # an entry beyond the exact cell indices
    near = np.concatenate([pts + 0.01, pts - 0.02])
    det = np.concatenate([near, [[1e9 + 0.1, 0.0, 0.0], [-1e12, 3.0, 1.0]]])
    assert _check(pts, det, 0.5) > 0
    pts[7] = [1.0, 2.0, 3.0]
    assert _check(pts, det, 0.5) > 0  # detections far outside the grid: not merged
    tiny = rng.uniform(-1, 1, (60, 2))
    assert _check(tiny, np.concatenate([tiny, tiny]) + 1e-13, 1e-12) > 0  # tiny cells


def test_few_entries_take_the_scan_and_agree():
    rng = np.random.default_rng(2)
    for dim in (2, 3):
        m = jit._MERGE_GRID_MIN * 3 ** (dim - 1)
        kd = jit._MERGE_GRID_DETECTIONS * 3 ** (dim - 1)
        for n in (1, 2, m - 1, m, m + 1):
            pts = rng.uniform(-2, 2, (n, dim))
            for k in (kd - n - 1, kd - n, kd - n + 1):
                det = np.concatenate([rng.uniform(-2, 2, (max(k, 0), dim)), pts + 0.05])
                assert _check(pts, det, 0.7) > 0
