"""The simulated run's per-run fast paths (sensor scanner, the controller's trusted step,
the vehicle's advancer) give the bits of the checked calls, and trajectory decimation
(``record_every``) keeps the metrics of the full run."""

from functools import partial

import numpy as np
import pytest

from apfnav.control.controller import AvoidanceController
from apfnav.errors import ConfigError, InputError
from apfnav.scenarios import load_scenario, parse_scenario
from apfnav.sim import sensors
from apfnav.sim.build import make_vehicle
from apfnav.sim.simulate import make_controller, simulate
from apfnav.sim.state import VehicleState
from apfnav.sim.vehicles import _common
from apfnav.sim.vehicles.auv import _rhs_source, make_rhs, rhs_source
from apfnav.sim.vehicles.remus100_mss import REMUS100_MSS
from apfnav.sim.world import Box, Circle, Sphere, World

NOISY_2D = """
name = "noisy"
dimension = 2
dt = 0.1
duration = 60
[start]
position = [0.0, 0.0]
[goal]
position = [20.0, 0.0]
radius = 1.0
[vehicle]
model = "point"
speed = 1.0
radius = 0.3
[sensor]
model = "omni"
range = 8.0
rays = 36
noise_std = 0.2
dropout = 0.2
false_rate = 0.05
[[obstacles]]
type = "circle"
center = [10.0, 0.5]
radius = 1.5
"""

COLLIDE_2D = NOISY_2D.replace('name = "noisy"', 'name = "hit"').replace(
    "noise_std = 0.2\ndropout = 0.2\nfalse_rate = 0.05\n", "")

COLUMNS = ("t", "position", "attitude", "speed", "actuators", "mode", "w_d", "memory_size",
           "detections", "escapes", "hits", "hit_rows")


def _state(position, attitude=(0.0, 0.0, 0.0)) -> VehicleState:
    p = np.array(position, dtype=float)
    return VehicleState(0.0, p, np.zeros_like(p), np.array(attitude, dtype=float), 1.0,
                        np.zeros(3))


def _reference_paths(m: pytest.MonkeyPatch) -> None:
    """The checked calls the fast paths stand for."""
    m.setattr(sensors._Sensor, "scanner", lambda self, world: partial(self.sense, world))
    m.setattr(AvoidanceController, "_sim_step",
              lambda self, p, d, t, s: self.step(p, d, t, s))
    m.setattr(_common.CompiledAdvance, "advancer", lambda self, dt: None)


def _same_run(a, b) -> None:
    assert a.outcome == b.outcome and a.metrics == b.metrics
    for f in COLUMNS:
        np.testing.assert_array_equal(getattr(a.trajectory, f), getattr(b.trajectory, f),
                                      err_msg=f)


@pytest.mark.parametrize("case", ["vertical-3d", "deadlock-2d", "noisy", "hit"])
def test_fast_paths_give_the_checked_paths_run(case, monkeypatch):
    if case == "noisy":
        scn, ctrl, seed = parse_scenario(NOISY_2D), "potential", 3
    elif case == "hit":
        scn, ctrl, seed = parse_scenario(COLLIDE_2D), "plain", 0
    else:
        scn, ctrl, seed = load_scenario(case), "potential", 0
    overrides = {"w_o": 1e-9} if case == "hit" else None
    fast = simulate(scn, ctrl, seed, overrides=overrides)
    with monkeypatch.context() as m:
        _reference_paths(m)
        slow = simulate(scn, ctrl, seed, overrides=overrides)
    _same_run(fast, slow)
    if case == "hit":
        assert fast.outcome == "collided"


def test_scanner_is_sense_for_omni_and_beams_with_errors():
    world3 = World((Sphere([6.0, 0.5, 0.0], 2.0), Box([3.0, -4.0, -3.0], [4.0, -2.0, 3.0])), 3)
    world2 = World((Circle([5.0, 0.3], 1.5),), 2)
    cases = [
        (sensors.OmniSensor(range=10.0, rays=40, noise_std=0.1, dropout=0.1,
                            false_rate=0.05, dead_beams=(3,)), world2, _state([0.0, 0.0])),
        (sensors.OmniSensor(range=10.0, rays=50), world3, _state([0.0, 0.0, 0.0])),
        (sensors.BeamSensor(range=12.0, noise_std=0.2),
         world3, _state([0.0, 0.0, 0.0], (0.05, -0.1, 0.2))),
        (sensors.BeamSensor((sensors.Beam(0.0, 0.0, 0.3, 19),), range=12.0), world3,
         _state([0.5, -0.2, 0.1], (0.0, 0.05, -0.1))),
    ]
    for sensor, world, state in cases:
        scan = sensor.scanner(world)
        a_rng, b_rng = np.random.default_rng(5), np.random.default_rng(5)
        for _ in range(3):
            a = scan(state, a_rng)
            b = sensor.sense(world, state, b_rng)
            assert a == b
            assert not a.points.flags.writeable
        assert len(b) > 0  # the scans saw something


def test_scanner_checks_what_sense_checks():
    world = World((Circle([5.0, 0.0], 1.0),), 2)
    noisy = sensors.OmniSensor(range=10.0, rays=8, noise_std=0.1).scanner(world)
    with pytest.raises(InputError, match="rng"):
        noisy(_state([0.0, 0.0]), None)
    with pytest.raises(InputError, match="state.position"):
        sensors.OmniSensor(range=10.0, rays=8).scanner(world)(_state([0.0, 0.0, 0.0]))
    with pytest.raises(InputError, match="2D"):
        sensors.BeamSensor().scanner(world)(_state([0.0, 0.0]))
    world3 = World((Sphere([6.0, 0.0, 0.0], 2.0),), 3)
    beams = sensors.BeamSensor()
    tuple_attitude = VehicleState(0.0, np.zeros(3), np.zeros(3), (0.0, 0.0, 0.1), 1.0,
                                  np.zeros(3))  # a user's state: sense's conversions
    assert beams.scanner(world3)(tuple_attitude) == beams.sense(world3, tuple_attitude)
    assert len(beams.sense(world3, tuple_attitude)) == 1
    lidar = sensors.LidarSensor(rays=16, range=10.0)  # its own cast: sense itself
    assert lidar.scanner(world)(_state([0.0, 0.0])) == lidar.sense(world, _state([0.0, 0.0]))


def test_sim_step_is_step_and_still_checks_finiteness_and_time():
    scn = load_scenario("vertical-3d")
    vehicle = make_vehicle(scn)
    a = make_controller("potential", scn, None, vehicle)
    b = make_controller("potential", scn, None, vehicle)
    rng = np.random.default_rng(0)
    x = np.array(scn.start.position, dtype=float)
    for k in range(40):
        x = x + np.array([1.0, 0.05, -0.02])
        det = x + rng.normal(0.0, 3.0, (int(rng.integers(0, 5)), 3)) + [8.0, 0.0, 0.0]
        det.setflags(write=False)
        ca = a._sim_step(x, det, 0.1 * k, None)
        cb = b.step(x, det, 0.1 * k, None)
        np.testing.assert_array_equal(ca.direction, cb.direction)
        assert (ca.mode, ca.w_d, ca.memory_size, ca.escapes) == (cb.mode, cb.w_d,
                                                                  cb.memory_size, cb.escapes)
    np.testing.assert_array_equal(a.memory.points, b.memory.points)
    with pytest.raises(InputError, match="position"):
        a._sim_step(np.array([np.nan, 0.0, 0.0]), det, 10.0, None)
    with pytest.raises(InputError, match="t:"):
        a._sim_step(x, det, 0.0, None)
    with pytest.raises(InputError, match="position"):  # not the simulator's: step's checks
        a._sim_step(np.zeros(2), det, 10.0, None)
    c = a._sim_step(x.astype(np.float32), det.tolist(), 10.0, None)  # converted by step
    assert c.direction.dtype == np.float64 and c.direction.shape == (3,)


@pytest.mark.parametrize("name", ["vertical-3d", "deadlock-2d"])
def test_advancer_is_advance(name):
    scn = load_scenario(name)
    a, b = make_vehicle(scn), make_vehicle(scn)
    run = a.advancer(scn.dt)
    if a._jit is None:  # no compiled kernel (APFNAV_JIT=0): no advancer
        assert run is None
        return
    D = a.dimension
    d = np.zeros(D)
    for k in range(30):
        d[0], d[1] = np.cos(0.05 * k), np.sin(0.05 * k)
        steps = 1 + k % 3
        sa = run(d, 1.3, steps)
        sb = b.advance(d, scn.dt, 1.3, steps)
        assert len(sa) == len(sb) == steps
        for x, y in zip(sa, sb, strict=True):
            assert x.t == y.t and x.speed == y.speed
            for f in ("position", "velocity", "attitude", "actuators"):
                np.testing.assert_array_equal(getattr(x, f), getattr(y, f))
    with pytest.raises(InputError, match="direction"):
        run(np.zeros(D), 1.0, 1)
    with pytest.raises(InputError, match="speed"):
        run(d, -1.0, 1)


def test_rhs_source_is_cached_and_exact():
    assert rhs_source(REMUS100_MSS) is rhs_source(REMUS100_MSS)
    assert rhs_source(REMUS100_MSS) == _rhs_source(REMUS100_MSS, (0.0, 0.0, 0.0), False)
    assert make_rhs(REMUS100_MSS) is make_rhs(REMUS100_MSS)
    moving = rhs_source(REMUS100_MSS, (0.1, 0.0, 0.0))
    assert moving != rhs_source(REMUS100_MSS) and "0.1" in moving


# --------------------------------------------------------------------------- decimation


@pytest.mark.parametrize("k", [0, -1, 1.5, True, "2", 10**10])
def test_record_every_is_checked(k):
    with pytest.raises(ConfigError, match="record_every"):
        simulate(parse_scenario(NOISY_2D), "potential", record_every=k)


@pytest.mark.parametrize("case, k", [("vertical-3d", 7), ("deadlock-2d", 5),
                                     ("noisy", 3), ("hit", 4)])
def test_decimation_keeps_the_metrics_and_the_events(case, k):
    if case in ("noisy", "hit"):
        scn = parse_scenario(NOISY_2D if case == "noisy" else COLLIDE_2D)
    else:
        scn = load_scenario(case)
    ctrl = "plain" if case == "hit" else "potential"
    overrides = {"w_o": 1e-9} if case == "hit" else None
    full = simulate(scn, ctrl, 3, overrides=overrides, record=True)
    dec = simulate(scn, ctrl, 3, overrides=overrides, record=True, record_every=k)
    assert dec.outcome == full.outcome and dec.metrics == full.metrics
    F, T = full.trajectory, dec.trajectory
    every = max(1, round(1.0 / (scn.controller_rate * scn.dt)))
    rows = np.flatnonzero(np.isin(F.t, T.t))  # the kept rows, among every row
    assert rows.shape[0] == len(T) < len(F)
    for f in COLUMNS[:10]:  # the kept rows are the full run's rows
        np.testing.assert_array_equal(getattr(T, f), getattr(F, f)[rows], err_msg=f)
    change = np.flatnonzero((F.mode[1:] != F.mode[:-1]) | (F.escapes[1:] != F.escapes[:-1]))
    expected = set(range(0, len(F), k * every)) | set((change + 1).tolist()) | {len(F) - 1}
    assert set(rows.tolist()) == expected
    # hits and control steps point at the last kept row at or before their scan
    assert T.hits.shape == F.hits.shape
    want = np.searchsorted(rows, F.hit_rows, side="right") - 1
    np.testing.assert_array_equal(T.hit_rows, want)
    np.testing.assert_array_equal(dec.record.row,
                                  np.searchsorted(rows, full.record.row, side="right") - 1)
    if case == "hit":
        assert dec.outcome == "collided" and dec.metrics["hit_seen"] is not None


def test_new_state_is_the_dataclass_state():
    from dataclasses import FrozenInstanceError

    from apfnav.sim.state import new_state

    args = (1.5, np.array([1.0, 2.0, 3.0]), np.zeros(3), np.array([0.0, 0.1, 0.2]), 1.2,
            np.ones(3))
    a, b = new_state(*args), VehicleState(*args)
    assert type(a) is VehicleState and a == b
    assert a.yaw == 0.2 and a.dimension == 3
    with pytest.raises(FrozenInstanceError):
        a.t = 2.0


@pytest.mark.parametrize("case", ["vertical-3d", "deadlock-2d", "noisy"])
def test_arrival_is_the_first_row_inside_the_goal_ball(case):
    """The loop skips the exact goal test on rows clearly outside the ball: the run still
    stops at the first row with ``rel @ rel <= radius**2`` as numpy computes it."""
    scn = parse_scenario(NOISY_2D) if case == "noisy" else load_scenario(case)
    r = simulate(scn, "potential", 3)
    assert r.outcome == "arrived"
    goal, r2 = scn.goal_position, scn.goal.radius ** 2
    inside = [float((p - goal) @ (p - goal)) <= r2 for p in r.trajectory.position]
    assert inside[-1] and not any(inside[:-1])


def test_the_goal_shortcut_bound_holds_at_the_boundary():
    """Where the loop's shortcut says outside (|dx| or |dy| > radius (1 + 1e-6)), numpy's
    ``rel @ rel`` is above ``radius**2``, for points on and just beyond the boundary."""
    rng = np.random.default_rng(7)
    for radius in (1e-90, 1e-3, 0.7, 1.0, 3.0, 1e5):
        far = radius * (1.0 + 1e-6)
        for D in (2, 3):
            for _ in range(2000):
                rel = rng.normal(size=D)
                rel *= radius / np.sqrt(rel @ rel) * (1.0 + rng.uniform(0.0, 3e-6))
                rel[int(rng.integers(0, 2))] = far * (1.0 + rng.uniform(0.0, 1e-12))
                if abs(rel[0]) > far or abs(rel[1]) > far:
                    assert float(rel @ rel) > radius ** 2
