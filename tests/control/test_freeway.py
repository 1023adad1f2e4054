"""The free-way kernel: the compiled reduction of ``corridor_gap`` gives the numpy code's
bits (it is used only where it does)."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav.control import freeway, jit
from apfnav.control.freeway import corridor_gap


def _numpy_gap(offsets, direction, radius, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(freeway, "_kernel", lambda: None)
        return corridor_gap(offsets, direction, radius)


def _cases():
    rng = np.random.default_rng(20261217)
    ang = 2.0 * np.pi * np.arange(72) / 72
    fan = np.column_stack([np.cos(ang), np.sin(ang)])
    for m in (1, 2, 7, 64, 300):
        off = rng.normal(size=(m, 2)) * rng.uniform(0.1, 5.0)
        yield off, fan, 0.27
        yield off, fan[:5], 0.27
        yield off, fan[3], float(rng.uniform(0.05, 1.0))  # one direction: a float
        u = rng.normal(size=(9, 3))
        yield rng.normal(size=(m, 3)) * 2.0, u / np.linalg.norm(u, axis=1)[:, None], 0.6
    inside = np.array([[0.05, 0.0], [0.1, 0.1], [3.0, 0.0]])  # the disc already overlaps
    yield inside, fan, 0.27
    yield np.array([[-1.0, 0.0], [0.0, 5.0]]), np.array([1.0, 0.0]), 0.3  # nothing ahead
    yield np.array([[np.inf, 0.0], [1.0, 0.0]]), fan, 0.3  # NaN and inf propagate alike


@pytest.mark.skipif(not jit.enabled(), reason="the compiled kernels are off")
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # the inf case, numpy
def test_compiled_gap_is_numpys_bit_for_bit(monkeypatch):
    assert freeway.warm_up()
    n = 0
    for off, u, r in _cases():
        got = corridor_gap(off, u, r)
        ref = _numpy_gap(off, u, r, monkeypatch)
        assert type(got) is type(ref)
        assert np.asarray(got).tobytes() == np.asarray(ref).tobytes(), (off, u, r, got, ref)
        n += 1
    assert n > 20


def test_gap_values():
    # a disc of radius 0.5 along +x meets the point (2, 0.3) at 2 - sqrt(0.25 - 0.09) = 1.6
    off = np.array([[2.0, 0.3], [-1.0, 0.0], [0.0, 3.0]])
    got = corridor_gap(off, np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), 0.5)
    assert got[0] == pytest.approx(1.6)
    assert got[1] == pytest.approx(3.0 - 0.5)
    assert got[2] == pytest.approx(1.0 - 0.5)
    assert corridor_gap(np.zeros((0, 2)), np.array([1.0, 0.0]), 0.5) == np.inf
    assert corridor_gap(np.array([[0.1, 0.0]]), np.array([1.0, 0.0]), 0.5) < 0.0


def test_kernel_off_when_the_kernels_are(monkeypatch):
    monkeypatch.setattr(jit, "enabled", lambda: False)
    assert freeway.warm_up() is False
    assert corridor_gap(np.array([[2.0, 0.0]]), np.array([1.0, 0.0]), 0.5) == 1.5
