"""World.signed_distance skips the seabeds where a cheap bound proves another obstacle is
nearer: the same bits as evaluating every family, for every primitive."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav.sim.world import Heightfield, World

from test_world import PRIMITIVES_2D, PRIMITIVES_3D, bumpy_seabed  # isort: skip


def reference(world: World, points: np.ndarray) -> np.ndarray:
    """The plain loop: every family at every point, minimum in family order."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    out = np.full(p.shape[0], np.inf)
    for kernel, _, params in world._sdf_groups:
        out = np.minimum(out, np.min(kernel.sdf(params, p), axis=1))
    return out


def steep_seabed(seed: int) -> Heightfield:
    rng = np.random.default_rng(seed)
    return Heightfield(origin=[-6.0, -5.0], spacing=0.5,
                       heights=-3.0 + rng.uniform(-2.0, 2.0, size=(25, 21)))


def _points(rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
    p = rng.uniform(-8.0, 8.0, size=(n, dim))
    if dim == 3:
        p[: n // 4, 2] = rng.uniform(-6.0, 0.0, n // 4)  # around the seabed's band
    return p


def _bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=float).view(np.int64)


@pytest.mark.parametrize("name", sorted(PRIMITIVES_3D))
@pytest.mark.parametrize("seabed", ["bumpy", "steep0", "steep1", "two"])
def test_bits_equal_the_plain_loop_3d(name, seabed):
    hf = {"bumpy": [bumpy_seabed()], "steep0": [steep_seabed(0)], "steep1": [steep_seabed(1)],
          "two": [bumpy_seabed(), steep_seabed(2)]}[seabed]
    world = World((PRIMITIVES_3D[name], *hf), 3)
    assert world._sdf_bounded
    rng = np.random.default_rng(abs(hash((name, seabed))) % 2**32)
    p = _points(rng, 4000, 3)
    got = world.signed_distance(p)
    np.testing.assert_array_equal(_bits(got), _bits(reference(world, p)))
    # one point at a time (the simulator's collision check), a sample
    for q in p[:200]:
        np.testing.assert_array_equal(_bits(world.signed_distance(q)), _bits(reference(world, q)))


def test_bits_equal_with_every_primitive_and_the_seabed_skipped_somewhere():
    world = World((*PRIMITIVES_3D.values(), bumpy_seabed()), 3)
    rng = np.random.default_rng(7)
    p = _points(rng, 20000, 3)
    np.testing.assert_array_equal(_bits(world.signed_distance(p)), _bits(reference(world, p)))
    kernel, _, params = next(g for g in world._sdf_groups if hasattr(g[0], "lower_bound"))
    rest = reference(World(tuple(PRIMITIVES_3D.values()), 3), p)
    skipped = kernel.lower_bound(params, p) > rest
    assert 0.1 < skipped.mean() < 0.99  # the bound does skip, and not everywhere


@pytest.mark.parametrize("make", [bumpy_seabed, lambda: steep_seabed(3), lambda: steep_seabed(4)])
def test_lower_bound_never_exceeds_the_seabed_distance(make):
    hf = make()
    rng = np.random.default_rng(11)
    p = np.concatenate([
        rng.uniform([-12, -10, -8], [14, 12, 20], size=(20000, 3)),
        # just above the top of the seabed, where the bound is tightest
        np.column_stack([rng.uniform(-12, 14, (5000, 2)),
                         hf._hmax + rng.uniform(0.0, 1e-6, 5000)]),
    ])
    lb = hf._sdf_lower_bound(p[:, 2])
    sd = hf.signed_distance(p)
    assert np.all(lb <= sd)
    above = p[:, 2] > hf._hmax + 1e-3
    assert np.all(np.isfinite(lb[above])) and np.all(lb[above] > 0.0)
    assert np.all(lb[p[:, 2] <= hf._hmax] == -np.inf)


def test_signed_zeros_and_ties_keep_the_family_order():
    """A point on a sphere's surface (distance +-0) with the seabed far below: the bits of
    the zero are those of the plain loop."""
    from apfnav.sim.world import Sphere

    world = World((Sphere([0.0, 0.0, 0.0], 1.0), bumpy_seabed()), 3)
    p = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    np.testing.assert_array_equal(_bits(world.signed_distance(p)), _bits(reference(world, p)))


@pytest.mark.parametrize("name", sorted(PRIMITIVES_2D))
def test_2d_worlds_unchanged(name):
    world = World((PRIMITIVES_2D[name], PRIMITIVES_2D["circle"]), 2)
    assert not world._sdf_bounded
    p = _points(np.random.default_rng(3), 2000, 2)
    np.testing.assert_array_equal(_bits(world.signed_distance(p)), _bits(reference(world, p)))


def test_a_seabed_alone_is_not_bounded():
    world = World((bumpy_seabed(),), 3)
    assert not world._sdf_bounded
