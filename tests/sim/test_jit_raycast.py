"""The compiled ray casts (apfnav.sim.jit_raycast) against the numpy reference kernels."""

from __future__ import annotations

import math
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

import apfnav
from apfnav.scenarios import builtin_scenarios, load_scenario
from apfnav.scenarios.generators import GENERATORS, generate
from apfnav.sim import jit_raycast
from apfnav.sim.sensor_build import make_sensor
from apfnav.sim.sensors import BeamSensor, LidarSensor
from apfnav.sim.state import VehicleState
from apfnav.sim.world import (
    Box,
    Circle,
    Cylinder,
    Heightfield,
    OBox,
    Point,
    Polygon,
    Prism,
    Sphere,
    World,
    _as_rays,
)

pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(not jit_raycast.enabled(), reason="APFNAV_JIT=0")


def _exact_blas() -> bool:
    """numpy's BLAS is OpenBLAS on x86-64, whose rounding the kernels reproduce; with
    another BLAS a dot product may round differently in the last bit."""
    try:
        blas = str(np.show_config(mode="dicts")["Build Dependencies"]["blas"]["name"])
    except Exception:  # an old numpy: no dict form
        return False
    return "openblas" in blas.lower() and platform.machine().lower() in ("x86_64", "amd64")


EXACT = _exact_blas()
REL_TOL = 1e-12  # other BLAS: a few units in the last place of the plane / quadric terms


def _same(a: np.ndarray, b: np.ndarray) -> None:
    """Bit-identical ranges (with OpenBLAS x86-64), else equal to REL_TOL."""
    assert a.shape == b.shape
    if EXACT:
        assert np.array_equal(a, b, equal_nan=True), np.flatnonzero(a != b)[:10]
    else:
        fin = np.isfinite(a)
        assert np.array_equal(fin, np.isfinite(b))
        np.testing.assert_allclose(b[fin], a[fin], rtol=REL_TOL, atol=1e-12)


def _rays(rng: np.random.Generator, D: int, R: int, shared: bool, spread: float,
          zscale: float = 1.0, targets: list | None = None):
    """R random rays; with ``targets`` (obstacles) every other ray aims near the centre
    of one of their bounding boxes."""
    d = rng.normal(size=(R, D))
    o = rng.normal(size=(1 if shared else R, D)) * spread
    if D == 3:
        o[:, 2] *= zscale
    if targets:
        centres = np.array([(lo + hi) / 2.0 for lo, hi in (t.bounds() for t in targets)])
        aim = centres[rng.integers(0, len(targets), R)] + rng.normal(size=(R, D)) * 0.2
        d[::2] = (aim - o)[::2] if not shared else (aim - o[0])[::2]
    return _as_rays(o, d, 30.0, D)


def _seabed() -> Heightfield:
    x = np.arange(41)[:, None]
    y = np.arange(31)[None, :]
    return Heightfield([-20.0, -15.0], 1.0, -4.0 + 2.0 * np.sin(0.3 * x) * np.cos(0.2 * y))


PRIMITIVES = {
    "sphere": [Sphere([3, 0, 0], 1.0), Sphere([-2, 2, 1], 0.5)],
    "box": [Box([1, -1, -1], [2, 1, 1]), Box([-4, -4, -2], [-3, 4, 2])],
    "obox": [OBox([0, 3, 0], [2, 1, 1], 0.3), OBox([2, -3, 1], [1, 1, 3], -1.2)],
    "cylinder": [Cylinder([0, -3], 1, -1, 1), Cylinder([4, 4], 2, -3, 3)],
    "prism": [Prism([[1, 0], [3, 0], [3, 2], [2, 1], [1, 2]], -1, 1),  # non-convex
              Prism([[-3, -3], [0, -3], [-1, -1]], -2, 2)],
    "heightfield": [_seabed()],
    "point3": [Point([1, 1, 1], 0.3), Point([-1, 2, 0], 0.2)],
    "point2": [Point([1, 1], 0.3), Point([-1, 2], 0.2)],
    "circle": [Circle([3, 0], 1), Circle([-2, -2], 2)],
    "polygon": [Polygon([[3, 3], [6, 3], [6, 6], [4, 4], [3, 6]]),  # non-convex
                Polygon([[-1, -4], [1, -4], [0, -2]])],
}


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
@pytest.mark.parametrize("shared", [True, False])
def test_each_primitive_and_world_of_them(kind: str, shared: bool) -> None:
    obs = PRIMITIVES[kind]
    D = obs[0].dimension
    rng = np.random.default_rng(940 + len(kind) + shared)
    for R in (1, 2, 3, 7, 77, 500):
        o, d, r = _rays(rng, D, R, shared, 3.0, 0.5 if kind == "heightfield" else 1.0,
                        obs)
        for ob in obs:
            ref = ob._ray_kernel.raycast(ob._ray_params, o, d, r)[:, 0]
            _same(ref, ob._raycast_jit(o, d, r))
        w = World(obs, dimension=D)
        ref, ref_hit = w._raycast_numpy(o, d, r)
        got, got_hit = w._raycast_jit(o, d, r)
        _same(ref, got)
        assert np.array_equal(ref_hit, got_hit)
    assert np.isfinite(ref).any() and np.isinf(ref).any()  # the rays hit and miss


def test_mixed_worlds_many_obstacles() -> None:
    """Every kind in one world, and many planes (numpy's BLAS rounds a plane's products
    by its column in the stacked kernel: the tails of 4 columns and one-row products)."""
    rng = np.random.default_rng(950)
    obs3 = [ob for k, v in PRIMITIVES.items() if k not in ("point2", "circle", "polygon")
            for ob in v]
    for extra in (0, 1, 2, 3, 40, 129):
        more = [Box(c - 0.3, c + 0.3) for c in rng.uniform(-8, 8, size=(extra, 3))]
        w = World(obs3 + more, dimension=3)
        for R, shared in ((1, True), (3, True), (3, False), (77, True), (200, False)):
            o, d, r = _rays(rng, 3, R, shared, 4.0, 0.5)
            a, ha = w._raycast_numpy(o, d, r)
            b, hb = w._raycast_jit(o, d, r)
            _same(a, b)
            assert np.array_equal(ha, hb)
    w2 = World([ob for k in ("point2", "circle", "polygon") for ob in PRIMITIVES[k]],
               dimension=2)
    for R, shared in ((1, True), (5, True), (720, True), (64, False)):
        o, d, r = _rays(rng, 2, R, shared, 4.0)
        a, ha = w2._raycast_numpy(o, d, r)
        b, hb = w2._raycast_jit(o, d, r)
        _same(a, b)
        assert np.array_equal(ha, hb)


def test_origin_inside_and_on_surfaces() -> None:
    rng = np.random.default_rng(951)
    w = World([Sphere([0, 0, 0], 1.0), Box([2, -1, -1], [3, 1, 1]), _seabed()], dimension=3)
    d = rng.normal(size=(50, 3))
    for origin in ([0, 0, 0], [1, 0, 0], [2, 0, 0], [2.5, 0, 0], [0, 0, -10], [5, 5, -20]):
        o, dd, r = _as_rays(origin, d, 30.0, 3)
        a, ha = w._raycast_numpy(o, dd, r)
        b, hb = w._raycast_jit(o, dd, r)
        _same(a, b)
        assert np.array_equal(ha, hb)
    assert w.raycast([0, 0, 0], [1, 0, 0], 30.0)[0][0] == 0.0


def _worlds():
    for name in sorted(builtin_scenarios()):
        scn = load_scenario(name)
        yield name, scn
    for gen in GENERATORS:
        for seed in (941, 942):
            yield f"{gen}/{seed}", generate(gen, seed=seed)


@pytest.mark.parametrize(("name", "scn"), list(_worlds()), ids=lambda v: v if isinstance(
    v, str) else "")
def test_scenario_and_generated_worlds(name: str, scn) -> None:
    """Random rays from the start, the goal and points in between (seeded)."""
    w = scn.build_world()
    D = w.dimension
    rng = np.random.default_rng(abs(hash(name)) % 1000 + 960)
    start = np.asarray(scn.start_position, dtype=float)
    goal = np.asarray(scn.goal_position, dtype=float)
    for f in np.linspace(0.0, 1.0, 6):
        p = start + f * (goal - start)
        for R in (3, 77):
            d = rng.normal(size=(R, D))
            if D == 3:
                d[:, 2] -= 0.5  # look down at the seabed too
            o, dd, r = _as_rays(p, d, 30.0, D)
            a, ha = w._raycast_numpy(o, dd, r)
            b, hb = w._raycast_jit(o, dd, r)
            _same(a, b)
            assert np.array_equal(ha, hb)


def _state(pos, yaw: float, dim: int) -> VehicleState:
    return VehicleState(0.0, np.asarray(pos, dtype=float), np.zeros(dim),
                        np.array([0.0, 0.0, yaw]), 1.0, np.zeros(0))


@pytest.mark.parametrize("fov_deg", [270.0, 360.0, 90.0])
def test_lidar_disc_path(fov_deg: float, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(970)
    obs = [Circle(c, r) for c, r in zip(rng.uniform(-10, 10, (40, 2)),
                                        rng.uniform(0.2, 1.0, 40), strict=True)]
    obs += [Point([0.5, -7.0], 0.1), Polygon([[3, 3], [6, 3], [6, 6], [4, 4], [3, 6]])]
    w = World(obs, dimension=2)
    lidar = LidarSensor(fov=math.radians(fov_deg), rays=360)
    for k in range(30):
        st = _state(rng.uniform(-10, 10, 2), float(rng.uniform(-4, 4)), 2)
        pos = np.asarray(st.position)
        dirs, _ = lidar.ray_directions(st)
        got = lidar._raycast(w, pos, dirs, st)
        monkeypatch.setattr(jit_raycast, "enabled", lambda: False)
        ref = lidar._raycast(w, pos, dirs, st)
        monkeypatch.undo()
        _same(ref, got)
        if k == 0:
            assert np.isfinite(ref).any()
    inside = _state(obs[0].center, 0.3, 2)  # in a disc: the general cast, 0 everywhere
    dirs, _ = lidar.ray_directions(inside)
    assert np.all(lidar._raycast(w, np.asarray(inside.position), dirs, inside) == 0.0)


def test_sensors_of_generated_worlds(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every sensor model of the generators (beams, forward-looking fan, omni, lidar):
    the detections of sense() with and without the kernels."""
    rng = np.random.default_rng(971)
    cases = [("sphere_forest", {"sensor": "fls"}), ("seabed_ridges", {"sensor": "fls"}),
             ("pillar_field", {}), ("random_circles", {"sensor": "lidar"}),
             ("random_polygons", {"sensor": "lidar"}), ("random_circles", {})]
    for gen, params in cases:
        scn = generate(gen, seed=943, **params)
        w = scn.build_world()
        sensor = make_sensor(scn)
        D = w.dimension
        start = np.asarray(scn.start_position, dtype=float)
        goal = np.asarray(scn.goal_position, dtype=float)
        for f in np.linspace(0.0, 1.0, 8):
            att = rng.uniform(-0.3, 0.3, 3)
            st = VehicleState(0.0, start + f * (goal - start), np.zeros(D), att, 1.0,
                              np.zeros(0))
            got = sensor.sense(w, st, np.random.default_rng(1))
            monkeypatch.setattr(jit_raycast, "enabled", lambda: False)
            ref = sensor.sense(w, st, np.random.default_rng(1))
            monkeypatch.undo()
            assert got == ref


def test_noisy_beam_sensor_same_draws(monkeypatch: pytest.MonkeyPatch) -> None:
    w = World([Sphere([5, 0, 0], 1), _seabed()], dimension=3)
    s = BeamSensor(noise_std=0.1, dropout=0.1, false_rate=0.05)
    st = _state([0, 0, 0], 0.0, 3)
    got = [s.sense(w, st, np.random.default_rng(i)) for i in range(20)]
    monkeypatch.setattr(jit_raycast, "enabled", lambda: False)
    ref = [s.sense(w, st, np.random.default_rng(i)) for i in range(20)]
    assert got == ref


CLOSED_LOOP = [(name, ctrl) for name in sorted(builtin_scenarios())
               for ctrl in ("potential", "plain", "sequential")
               if ctrl != "sequential" or load_scenario(name).dimension == 3]


@pytest.mark.parametrize(("name", "controller"), CLOSED_LOOP)
def test_closed_loop_builtin_scenarios(name: str, controller: str,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """simulate() with and without the compiled casts (everything else unchanged): the
    same ranges, so the same run, bit for bit."""
    if not EXACT:
        pytest.skip("needs the BLAS whose rounding the kernels reproduce")
    scn = load_scenario(name)
    got = apfnav.simulate(scn, controller, record_hits=False)
    monkeypatch.setattr(jit_raycast, "enabled", lambda: False)
    ref = apfnav.simulate(scn, controller, record_hits=False)
    assert got.outcome == ref.outcome
    assert np.array_equal(got.trajectory.position, ref.trajectory.position)
    for key, value in ref.metrics.items():
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(got.metrics[key])
        else:
            assert got.metrics[key] == value, key


def test_switch_off_uses_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the switch off the world never packs itself (the numpy path runs)."""
    from apfnav.control import jit

    w = World([Sphere([5, 0, 0], 1)], dimension=3)
    jit.set_enabled(False)
    try:
        dist, hit = w.raycast([0, 0, 0], [1, 0, 0], 30.0)
        assert "_jit_pack" not in w.__dict__
    finally:
        jit.set_enabled(None)
    assert dist[0] == 4.0 and hit[0] == 0
    dist2, _ = w.raycast([0, 0, 0], [1, 0, 0], 30.0)
    assert "_jit_pack" in w.__dict__ and dist2[0] == 4.0


def test_culling_at_the_range_limit_and_grazing() -> None:
    """The bounding-ball culling never changes a range: rays whose hit lies exactly at
    max_range (and one ulp either side), and rays grazing the obstacles."""
    rng = np.random.default_rng(972)
    for kind in ("sphere", "box", "obox", "cylinder", "prism", "circle", "polygon"):
        obs = PRIMITIVES[kind]
        D = obs[0].dimension
        w = World(obs, dimension=D)
        o, d, _ = _rays(rng, D, 200, True, 3.0, 1.0, obs)
        ref, _ = w._raycast_numpy(o, d, 30.0)
        finite = ref[np.isfinite(ref) & (ref > 0)]
        assert finite.size
        for t in finite[:5]:
            for r in (t, np.nextafter(t, 0.0), np.nextafter(t, np.inf)):
                a, ha = w._raycast_numpy(o, d, float(r))
                b, hb = w._raycast_jit(o, d, float(r))
                _same(a, b)
                assert np.array_equal(ha, hb)
        # grazing: rays towards the edge of each bounding box, tiny offsets
        for ob in obs:
            lo, hi = ob.bounds()
            for corner in (lo, hi):
                aim = corner + rng.normal(size=(50, D)) * 1e-9
                oo, dd, r = _as_rays(o, aim - o, 30.0, D)
                _same(w._raycast_numpy(oo, dd, r)[0], w._raycast_jit(oo, dd, r)[0])


def test_two_heightfields_and_far_obstacles() -> None:
    hf2 = Heightfield([0.0, -5.0], 0.5, -6.0 + 0.3 * np.cos(np.arange(60)[:, None] * 0.4)
                      * np.ones((1, 30)))
    far = [Sphere([500.0, 0.0, 0.0], 3.0), Box([-400, -1, -1], [-390, 1, 1])]
    w = World([_seabed(), *far, hf2, Sphere([2, 1, -3], 0.7)], dimension=3)
    rng = np.random.default_rng(973)
    for shared in (True, False):
        o, d, r = _rays(rng, 3, 300, shared, 3.0, 0.3)
        d2 = d.copy()
        d2[:, 2] = -np.abs(d2[:, 2])
        for dd in (d, d2):
            a, ha = w._raycast_numpy(o, dd, r)
            b, hb = w._raycast_jit(o, dd, r)
            _same(a, b)
            assert np.array_equal(ha, hb)
    assert set(ha[ha >= 0].tolist()) >= {0, 3}  # both seabeds seen


def test_public_entries_validate_as_numpy() -> None:
    """World.raycast / Obstacle.raycast with the kernels: the same results on raw
    (unnormalised) input, and the same errors."""
    from apfnav.errors import InputError

    w = World([Sphere([5, 0, 0], 1), _seabed()], dimension=3)
    d = np.array([[2.0, 0.0, 0.0], [0.0, 0.0, -3.0], [1, 1, 0.5]])
    jit_raycast.set_enabled(False)
    try:
        ref = w.raycast([0, 0, 0], d, 30)
        ref1 = w[0].raycast(np.zeros((3, 3)), d, 30)
    finally:
        jit_raycast.set_enabled(None)
    got = w.raycast([0, 0, 0], d, 30)
    _same(ref[0], got[0])
    assert np.array_equal(ref[1], got[1])
    _same(ref1, w[0].raycast(np.zeros((3, 3)), d, 30))
    for bad in ([0.0, 0.0, 0.0], [np.nan, 0.0, 1.0], [1.0, 0.0]):
        with pytest.raises(InputError, match="directions"):
            w.raycast([0, 0, 0], bad, 30.0)
        with pytest.raises(InputError, match="directions"):
            w[0].raycast([0, 0, 0], bad, 30.0)
    for r in (-1.0, np.inf, "x"):
        with pytest.raises(InputError, match="max_range"):
            w.raycast([0, 0, 0], [1, 0, 0], r)
    with pytest.raises(InputError, match="origins"):
        w.raycast(np.zeros((2, 3)), np.ones((3, 3)), 30.0)
    ro = np.zeros(3)
    ro.flags.writeable = False  # a read-only origin (a state's position) is accepted
    assert w.raycast(ro, [1, 0, 0], 30.0)[0][0] == 4.0


def test_set_enabled_switches_the_casts_only() -> None:
    from apfnav.control import jit

    jit_raycast.set_enabled(False)
    try:
        assert not jit_raycast.enabled() and jit.enabled()
    finally:
        jit_raycast.set_enabled(None)
    assert jit_raycast.enabled() == jit.enabled()


def test_apfnav_jit_0_never_imports_numba() -> None:
    code = (
        "import sys\n"
        "from apfnav.sim.world import World, Sphere\n"
        "from apfnav.sim.sensors import BeamSensor, LidarSensor\n"
        "w = World([Sphere([5, 0, 0], 1)], 3)\n"
        "assert w.raycast([0, 0, 0], [1, 0, 0], 30.0)[0][0] == 4.0\n"
        "BeamSensor(); LidarSensor()\n"
        "assert 'numba' not in sys.modules\n"
        "assert '_jit_pack' not in w.__dict__\n"
    )
    env = dict(os.environ, APFNAV_JIT="0")
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=120)


class _HalfKernel:
    """A user's ray kernel: half the sphere's true range (the kernels do not know it)."""

    @staticmethod
    def stack(obs):
        from apfnav.sim.world import _ConvexRayKernel

        return _ConvexRayKernel.stack(obs)

    @staticmethod
    def raycast(params, o, d, max_range):
        from apfnav.sim.world import _ConvexRayKernel

        return _ConvexRayKernel.raycast(params, o, d, max_range) / 2.0


class _HalfSphere(Sphere):
    _ray_kernel = _HalfKernel


def test_unknown_obstacle_kinds_use_numpy() -> None:
    w = World([_HalfSphere([5, 0, 0], 1.0), Sphere([0, 8, 0], 1.0)], dimension=3)
    dist, hit = w.raycast([0, 0, 0], [[1, 0, 0], [0, 1, 0]], 30.0)
    assert dist.tolist() == [2.0, 7.0] and hit.tolist() == [0, 1]
    assert w.__dict__["_jit_pack"] is False
    assert w[0].raycast([0, 0, 0], [1, 0, 0], 30.0)[0] == 2.0
