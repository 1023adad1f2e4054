"""Tests of apfnav.control.vehicle_io against the simulator's own conversions: the sensors'
ray directions, the autopilot's set-points, the AUV's NED mapping; the crab angle in a
current; no-returns; bad input; and the worked example of docs/integration.md."""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import apfnav.control.vehicle_io as core
from apfnav import AvoidanceController, ControllerConfig, vehicle_io
from apfnav.errors import InputError
from apfnav.sim.autopilot import HeadingDepthAutopilot
from apfnav.sim.sensors import PAPER_BEAMS, Beam, BeamSensor, LidarSensor, body_to_world
from apfnav.sim.state import VehicleState
from apfnav.sim.world import Box, Circle, Sphere, World
from apfnav.vehicle_io import (
    attitude_from_ned,
    beams_to_points,
    direction_to_setpoints,
    ned_enu,
)

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "integration.md"


def state(position, roll=0.0, pitch=0.0, yaw=0.0) -> VehicleState:
    p = np.asarray(position, dtype=float)
    return VehicleState(0.0, p, np.zeros_like(p), np.array([roll, pitch, yaw]), 1.0,
                        np.zeros(0))


def angles_of(body: np.ndarray) -> np.ndarray:
    """Body-frame unit directions (R, 3) as (azimuth, elevation) rows."""
    return np.column_stack([np.arctan2(body[:, 1], body[:, 0]),
                            np.arcsin(np.clip(body[:, 2], -1.0, 1.0))])


def test_the_top_level_module_re_exports_the_core():
    assert vehicle_io.beams_to_points is core.beams_to_points
    assert vehicle_io.direction_to_setpoints is core.direction_to_setpoints
    assert set(vehicle_io.__all__) == set(core.__all__)


# --------------------------------------------------------------------------- beams


@pytest.mark.parametrize("roll", [0.0, 0.3])
def test_beams_to_points_reproduces_the_beam_sensor(roll):
    world = World([Sphere([18.0, 9.0, -6.0], 7.0)], 3)
    s = state([1.0, 2.0, -3.0], roll=roll, pitch=0.25, yaw=0.4)
    az, el = np.meshgrid(np.radians(np.arange(-40, 41, 8)), np.radians(np.arange(-40, 41, 10)))
    beams = tuple(Beam(float(a), float(e)) for a, e in zip(az.ravel(), el.ravel(), strict=True))
    sensor = BeamSensor(beams + PAPER_BEAMS, range=30.0, noise_std=0.2)
    det = sensor.sense(world, s, np.random.default_rng(3))
    assert len(det) > 10  # the obstacle is seen by many beams (with measured ranges)
    ranges = np.full(len(sensor.beams), np.nan)
    ranges[det.beams] = det.ranges
    angles = np.array([[b.azimuth, b.elevation] for b in sensor.beams])
    pts = beams_to_points(ranges, angles, s.position, s.attitude[::-1])
    assert pts.shape == (len(sensor.beams), 3)
    np.testing.assert_allclose(pts[det.beams], det.points, rtol=0, atol=1e-9)
    assert np.isnan(np.delete(pts, det.beams, axis=0)).all()
    np.testing.assert_allclose(beams_to_points(ranges, angles, s.position, s.attitude[::-1],
                                               drop=True), det.points, rtol=0, atol=1e-9)


def test_beams_to_points_reproduces_the_rays_of_a_cone_beam():
    world = World([Box([10.0, -20.0, -20.0], [11.0, 20.0, 20.0])], 3)
    s = state([0.0, 0.0, 0.0], roll=-0.2, pitch=-0.3, yaw=-0.5)
    sensor = BeamSensor((Beam(0.2, -0.1, cone_width=0.4, rays=19),), range=30.0)
    det = sensor.sense(world, s)
    dirs, _ = sensor.ray_directions(s)
    true = world.raycast(s.position, dirs, sensor.max_range)[0]  # inf: no return
    body = sensor.beams[0].directions()
    pts = beams_to_points(true, angles_of(body), s.position, s.attitude[::-1], drop=True)
    assert len(det) == 19
    np.testing.assert_allclose(pts, det.points, rtol=0, atol=1e-9)


@pytest.mark.parametrize("as_rows", [False, True])
def test_beams_to_points_reproduces_the_lidar(as_rows):
    world = World([Circle([6.0, 4.0], 1.5), Circle([-3.0, 5.0], 2.0)], 2)
    s = state([0.5, -0.5], yaw=1.1)
    sensor = LidarSensor(rays=271, range=12.0)
    det = sensor.sense(world, s)
    assert len(det) > 20
    ranges = np.full(sensor.rays, np.nan)
    ranges[det.beams] = det.ranges
    angles = sensor.offsets
    if as_rows:
        angles = np.column_stack([angles, np.zeros_like(angles)])
    pts = beams_to_points(ranges, angles, s.position, s.yaw, drop=True)
    assert pts.shape == det.points.shape
    np.testing.assert_allclose(pts, det.points, rtol=0, atol=1e-9)


def test_the_rotation_is_the_simulators_body_to_world():
    rng = np.random.default_rng(0)
    body = rng.normal(size=(50, 3))
    body /= np.linalg.norm(body, axis=1)[:, None]
    for roll, pitch, yaw in rng.uniform(-1.4, 1.4, size=(20, 3)):
        pts = beams_to_points(np.ones(50), angles_of(body), np.zeros(3), (yaw, pitch, roll))
        np.testing.assert_allclose(pts, body @ body_to_world([roll, pitch, yaw]).T, atol=1e-12)
    # (yaw, pitch) and a scalar yaw: roll (and pitch) 0
    a = angles_of(body)
    np.testing.assert_allclose(beams_to_points(np.ones(50), a, np.zeros(3), (0.7, 0.2)),
                               body @ body_to_world([0.0, 0.2, 0.7]).T, atol=1e-12)
    np.testing.assert_allclose(beams_to_points(np.ones(50), a, np.zeros(3), 0.7),
                               body @ body_to_world([0.0, 0.0, 0.7]).T, atol=1e-12)


def test_no_returns_nan_inf_and_max_range():
    ranges = np.array([5.0, np.nan, np.inf, 30.0, 31.0, 0.0, 29.999])
    angles = np.zeros((7, 2))
    pts = beams_to_points(ranges, angles, [1.0, 2.0, 3.0], 0.0, max_range=30.0)
    assert pts.shape == (7, 3)
    assert np.isnan(pts[[1, 2, 3, 4]]).all()
    np.testing.assert_allclose(pts[[0, 5, 6]], [[6, 2, 3], [1, 2, 3], [30.999, 2, 3]])
    # without max_range only NaN and inf are no-returns
    assert np.isfinite(beams_to_points(ranges, angles, [1, 2, 3], 0.0)).all(axis=1).sum() == 5
    dropped = beams_to_points(ranges, angles, [1, 2, 3], 0.0, max_range=30.0, drop=True)
    np.testing.assert_allclose(dropped, pts[[0, 5, 6]])
    assert beams_to_points(np.full(3, np.nan), np.zeros((3, 2)), [0, 0, 0], 0.0,
                           drop=True).shape == (0, 3)
    assert beams_to_points([], np.zeros((0, 2)), [0, 0], 0.0).shape == (0, 2)


def test_the_controller_accepts_the_nan_rows():
    ctrl = AvoidanceController(ControllerConfig(sensor_range=30.0), [100.0, 0.0, 0.0])
    pts = beams_to_points([10.0, np.nan, 30.0], np.radians([[0, 0], [30, -30], [-30, -30]]),
                          [0.0, 0.0, 0.0], 0.0, max_range=30.0)
    cmd = ctrl.step([0.0, 0.0, 0.0], pts, 0.0)
    assert cmd.memory_size == 1 and np.isfinite(cmd.direction).all()


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"ranges": np.ones((3, 1))}, ["ranges", "(N,)"]),
        ({"ranges": [1.0, -1.0, 2.0]}, ["ranges", ">= 0"]),
        ({"beam_angles": np.zeros((3, 3))}, ["beam_angles", "(3, 2)"]),
        ({"beam_angles": np.zeros(3)}, ["beam_angles", "(3, 2)"]),
        ({"beam_angles": np.full((3, 2), np.nan)}, ["beam_angles", "finite"]),
        ({"position": [0.0, 0.0, 0.0, 0.0]}, ["position", "(2,) or (3,)"]),
        ({"position": [0.0, np.nan, 0.0]}, ["position", "finite"]),
        ({"attitude": [0.0, 0.0, 0.0, 0.0]}, ["attitude", "(yaw, pitch[, roll])"]),
        ({"attitude": [np.inf]}, ["attitude", "finite"]),
        ({"attitude": "north"}, ["attitude"]),
        ({"max_range": 0.0}, ["max_range", "> 0"]),
        ({"max_range": np.nan}, ["max_range", "finite"]),
    ],
)
def test_beams_to_points_bad_input_names_the_argument(kwargs, words):
    args = {"ranges": [1.0, 2.0, 3.0], "beam_angles": np.zeros((3, 2)),
            "position": [0.0, 0.0, 0.0], "attitude": (0.0, 0.0)} | kwargs
    with pytest.raises(InputError) as info:
        beams_to_points(**args)
    for w in words:
        assert w in str(info.value)


def test_2d_accepts_azimuths_only_in_2d():
    assert beams_to_points([1.0], [0.5], [0.0, 0.0], 0.0).shape == (1, 2)
    with pytest.raises(InputError, match=r"beam_angles: expected shape \(1, 2\)"):
        beams_to_points([1.0], [0.5], [0.0, 0.0, 0.0], 0.0)


# --------------------------------------------------------------------------- frames


def ned_dcm(heading: float, pitch: float, roll: float) -> np.ndarray:
    """The textbook NED body-to-navigation matrix (ZYX; body x fwd, y starboard, z down)."""
    cf, sf = math.cos(roll), math.sin(roll)
    ct, st = math.cos(pitch), math.sin(pitch)
    cp, sp = math.cos(heading), math.sin(heading)
    return np.array([
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ])


def test_ned_enu_is_its_own_inverse_and_swaps_the_axes():
    v = np.random.default_rng(1).normal(size=(7, 3))
    np.testing.assert_array_equal(ned_enu(ned_enu(v)), v)
    np.testing.assert_array_equal(ned_enu([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])  # N E D
    with pytest.raises(InputError, match=r"vector: expected shape \(3,\) or \(N, 3\)"):
        ned_enu([1.0, 2.0])


def test_a_ned_attitude_gives_the_textbook_rotation():
    rng = np.random.default_rng(2)
    flu_to_frd = np.diag([1.0, -1.0, -1.0])
    body = rng.normal(size=(30, 3))
    body /= np.linalg.norm(body, axis=1)[:, None]  # body FLU
    for heading, pitch, roll in rng.uniform([0, -1.4, -1.4], [2 * math.pi, 1.4, 1.4],
                                            size=(20, 3)):
        pts = beams_to_points(np.ones(30), angles_of(body), np.zeros(3),
                              attitude_from_ned(heading, pitch, roll))
        expected_ned = (body @ flu_to_frd) @ ned_dcm(heading, pitch, roll).T
        np.testing.assert_allclose(pts, ned_enu(expected_ned), atol=1e-12)
    # a forward beam of a vehicle heading north-east, 10 deg nose up
    p = beams_to_points([2.0], [[0.0, 0.0]], np.zeros(3), attitude_from_ned(math.pi / 4, 0.1745))
    np.testing.assert_allclose(p[0, :2], [math.sqrt(2) * math.cos(0.1745)] * 2)
    assert p[0, 2] == pytest.approx(2 * math.sin(0.1745))


@pytest.mark.parametrize(
    ("d", "enu", "ned"),
    [
        ([1, 0, 0], 0.0, math.pi / 2),  # east
        ([0, 1, 0], math.pi / 2, 0.0),  # north
        ([-1, 0, 0], math.pi, 3 * math.pi / 2),  # west
        ([0, -1, 0], -math.pi / 2, math.pi),  # south
        ([1, 1, 0], math.pi / 4, math.pi / 4),  # north-east
    ],
)
def test_enu_and_ned_headings(d, enu, ned):
    assert direction_to_setpoints(d).heading == pytest.approx(enu)
    assert direction_to_setpoints(d, "ned").heading == pytest.approx(ned)
    assert direction_to_setpoints(d, "ned").course == pytest.approx(ned)


def test_ned_enu_round_trip_of_the_setpoints():
    rng = np.random.default_rng(4)
    for d in rng.normal(size=(50, 3)):
        e, n = direction_to_setpoints(d, "enu", speed=2.0), direction_to_setpoints(d, "ned",
                                                                                    speed=2.0)
        assert -math.pi < e.heading <= math.pi and 0.0 <= n.heading < 2 * math.pi
        assert math.isclose(math.remainder(n.heading - (math.pi / 2 - e.heading), 2 * math.pi),
                            0.0, abs_tol=1e-12)
        assert n.pitch == e.pitch and n.depth_rate == e.depth_rate
        # the NED heading is the compass bearing of the NED direction vector
        dn = ned_enu(d)
        assert n.heading == pytest.approx(math.atan2(dn[1], dn[0]) % (2 * math.pi))
        assert e.depth_rate == pytest.approx(-2.0 * math.sin(e.pitch))
        assert e.climb_rate == -e.depth_rate


def test_pitch_and_depth_rate_signs():
    down = direction_to_setpoints([1.0, 0.0, -0.2], "ned", speed=1.5)
    up = direction_to_setpoints([1.0, 0.0, 0.2], "ned", speed=1.5)
    assert down.pitch < 0 < down.depth_rate  # nose down, descending: depth increases
    assert up.pitch > 0 > up.depth_rate
    assert direction_to_setpoints([1.0, 0.0, -1.0]).pitch == pytest.approx(-math.radians(30))
    assert direction_to_setpoints([1.0, 0.0, -1.0], max_pitch=1.0).pitch == pytest.approx(
        -math.pi / 4)
    assert direction_to_setpoints([1.0, 0.0]).depth_rate is None
    s = direction_to_setpoints([1.0, 1.0], speed=1.0)
    assert s.pitch == 0.0 and s.depth_rate == 0.0 and s.heading == pytest.approx(math.pi / 4)


def test_without_velocity_it_matches_the_simulators_autopilot():
    ap = HeadingDepthAutopilot()
    rng = np.random.default_rng(5)
    for d in rng.normal(size=(200, 3)):
        d /= np.linalg.norm(d)
        sp = direction_to_setpoints(d)
        assert sp.heading == pytest.approx(ap.heading_setpoint(d, 0.3), abs=1e-12)
        assert sp.pitch == pytest.approx(ap.path_setpoint(d), abs=1e-12)
        assert sp.crab == 0.0
    # vertical: the autopilot holds the present yaw; so do the set-points given a heading
    assert direction_to_setpoints([0, 0, -1], heading=0.3).heading == pytest.approx(
        ap.heading_setpoint([0, 0, -1], 0.3))
    assert direction_to_setpoints([0, 0, -1], "ned", heading=5.0).heading == pytest.approx(5.0)
    assert math.isnan(direction_to_setpoints([0, 0, 1]).heading)


# --------------------------------------------------------------------------- crab angle


def _fly(frame: str, current, u: float, chi: float, correct: bool, t_end: float = 120.0):
    """A kinematic vehicle (water speed u along its heading, heading lag 2 s) in a steady
    current, steered by the set-points towards course chi (ENU rad). Returns the final
    course over ground (ENU) and the final heading set-point."""
    yaw, dt, c = 0.0, 0.1, np.asarray(current, dtype=float)
    d = [math.cos(chi), math.sin(chi), 0.0]
    for _ in range(int(t_end / dt)):
        v = u * np.array([math.cos(yaw), math.sin(yaw), 0.0]) + c
        heading = (math.pi / 2 - yaw) % (2 * math.pi) if frame == "ned" else yaw
        sp = (direction_to_setpoints(d, frame, velocity=v, heading=heading) if correct
              else direction_to_setpoints(d, frame))
        target = math.pi / 2 - sp.heading if frame == "ned" else sp.heading
        yaw += math.remainder(target - yaw, 2 * math.pi) * dt / 2.0
    v = u * np.array([math.cos(yaw), math.sin(yaw), 0.0]) + c
    return math.atan2(v[1], v[0]), sp


@pytest.mark.parametrize("frame", ["enu", "ned"])
def test_the_crab_angle_makes_the_course_follow_the_direction(frame):
    current, u, chi = (0.0, 0.5, 0.0), 1.5, 0.0  # a 0.5 m/s cross current (to the north)
    course, sp = _fly(frame, current, u, chi, correct=True)
    assert course == pytest.approx(chi, abs=1e-9)
    yaw = -math.asin(0.5 / 1.5)  # u sin(yaw) + 0.5 = 0
    assert (math.pi / 2 - sp.heading if frame == "ned" else sp.heading) == pytest.approx(
        yaw, abs=1e-9)
    assert sp.crab == pytest.approx(-yaw if frame == "enu" else yaw, abs=1e-9)
    assert sp.course == pytest.approx(0.0 if frame == "enu" else math.pi / 2)
    # without the correction the bow follows the direction and the course drifts
    course, _ = _fly(frame, current, u, chi, correct=False)
    assert course == pytest.approx(math.atan2(0.5, 1.5), abs=1e-9)


def test_the_crab_angle_in_a_diagonal_current_and_any_course():
    for chi in np.radians([0, 60, 135, -100, 180]):
        course, _ = _fly("ned", (0.3, -0.4, 0.0), 1.2, float(chi), correct=True)
        assert math.remainder(course - chi, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_the_crab_correction_is_clipped_and_needs_ground_speed():
    # over ground the vehicle goes north while its bow points east: a 90 deg crab
    sp = direction_to_setpoints([1, 0, 0], velocity=[0.0, 1.0, 0.0], heading=0.0)
    assert sp.crab == pytest.approx(math.radians(45)) and sp.heading == pytest.approx(
        -math.radians(45))
    sp = direction_to_setpoints([1, 0, 0], velocity=[0, 1, 0], heading=0.0, max_crab=0.1)
    assert sp.crab == pytest.approx(0.1)
    sp = direction_to_setpoints([1, 0, 0], velocity=[0.0, 0.01, 0.0], heading=0.0)
    assert sp.crab == 0.0 and sp.heading == 0.0  # too slow to measure a course
    sp = direction_to_setpoints([1, 0, 0], velocity=[0.0, 0.01], heading=0.0,
                                min_ground_speed=0.0)
    assert sp.crab == pytest.approx(math.radians(45))


@pytest.mark.parametrize(
    ("args", "kwargs", "words"),
    [
        (([0.0, 0.0, 0.0],), {}, ["direction", "non-zero"]),
        (([1.0, 0.0, 0.0, 0.0],), {}, ["direction", "(2,) or (3,)"]),
        (([1.0, np.nan, 0.0],), {}, ["direction", "finite"]),
        (([1.0, 0.0, 0.0], "nwu"), {}, ["frame", "'enu', 'ned'"]),
        (([1.0, 0.0, 0.0],), {"velocity": [1.0, 0.0, 0.0]}, ["heading", "required"]),
        (([1.0, 0.0, 0.0],), {"velocity": [1.0], "heading": 0.0}, ["velocity", "(2,)"]),
        (([1.0, 0.0, 0.0],), {"heading": "east"}, ["heading", "number"]),
        (([1.0, 0.0, 0.0],), {"speed": -1.0}, ["speed", ">= 0"]),
        (([1.0, 0.0, 0.0],), {"max_pitch": 2.0}, ["max_pitch", "(0, pi/2)"]),
        (([1.0, 0.0, 0.0],), {"max_crab": -0.1}, ["max_crab", ">= 0"]),
    ],
)
def test_direction_to_setpoints_bad_input_names_the_argument(args, kwargs, words):
    with pytest.raises(InputError) as info:
        direction_to_setpoints(*args, **kwargs)
    for w in words:
        assert w in str(info.value)


def test_setpoints_are_frozen():
    sp = direction_to_setpoints([1.0, 0.0, 0.0])
    with pytest.raises(AttributeError):
        sp.heading = 1.0  # type: ignore[misc]


# --------------------------------------------------------------------------- the example


def doc_example() -> str:
    text = DOC.read_text(encoding="utf-8")
    section = text.split("\n## The adapters\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_the_module_docstring_shows_the_same_example():
    doc = core.__doc__.split("::\n\n", 1)[1].split("\n\nConventions", 1)[0]
    code = "\n".join(line[4:] for line in doc.splitlines()) + "\n"
    assert code == doc_example()


class StubVehicle:
    """A kinematic NED vehicle around its own autopilot: heading and pitch follow their
    set-points at a limited rate, water speed along the bow, a steady current; a
    three-beam sonar (forward, 30 deg left-down, right-down) against one sphere."""

    BEAMS_FRD = [(0.0, 0.0), (-30.0, -30.0), (30.0, -30.0)]  # FRD azimuth to starboard

    def __init__(self, sphere_ned, radius, destination_ned, current_ned):
        self.p, self.h, self.th, self.t = np.zeros(3), 0.0, 0.0, 0.0
        self.sp = SimpleNamespace(heading=0.0, pitch=0.0, speed=1.5)
        self.sphere, self.radius = np.asarray(sphere_ned, float), radius
        self.goal, self.c = np.asarray(destination_ned, float), np.asarray(current_ned, float)
        self.echoes, self.clearance, self.calls = 0, np.inf, 0

    def _v(self) -> np.ndarray:
        u = self.sp.speed
        ct = math.cos(self.th)
        return u * np.array([ct * math.cos(self.h), ct * math.sin(self.h), -math.sin(self.th)]
                            ) + self.c

    def running(self) -> bool:
        return self.t < 300.0 and np.linalg.norm(self.p - self.goal) > 3.0

    def navigation(self):
        return SimpleNamespace(position=self.p.copy(), velocity=self._v(), heading=self.h,
                               pitch=self.th, roll=0.0, t=self.t)

    def sonar_ranges(self) -> np.ndarray:
        R = ned_dcm(self.h, self.th, 0.0)
        out = []
        for az, el in np.radians(self.BEAMS_FRD):
            d = R @ [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)]
            m = self.p - self.sphere
            b, c = m @ d, m @ m - self.radius**2
            disc = b * b - c
            t = -b - math.sqrt(disc) if disc >= 0 else -1.0
            out.append(t if 0.0 <= t < 30.0 else 30.0)  # 30.0: the sonar's no-echo value
        self.echoes += sum(r < 30.0 for r in out)
        return np.array(out)

    def autopilot(self, heading, pitch, depth_rate, speed):
        assert 0.0 <= heading < 2 * math.pi and abs(pitch) <= math.radians(30) + 1e-12
        assert depth_rate == pytest.approx(-speed * math.sin(pitch))
        self.sp = SimpleNamespace(heading=heading, pitch=pitch, speed=speed)
        self.calls += 1

    def wait(self, dt):
        rate = math.radians(10.0) * dt
        self.h = (self.h + np.clip(math.remainder(self.sp.heading - self.h, 2 * math.pi),
                                   -rate, rate)) % (2 * math.pi)
        self.th += float(np.clip(self.sp.pitch - self.th, -rate, rate))
        self.p = self.p + self._v() * dt
        self.t += dt
        self.clearance = min(self.clearance,
                             np.linalg.norm(self.p - self.sphere) - self.radius)


def test_the_documented_example_runs_against_a_stub_vehicle():
    goal_ned = ned_enu([0.0, 150.0, -40.0])  # the example's destination, (150 N, 0 E, 40 m)
    vehicle = StubVehicle(sphere_ned=[70.0, 1.0, 19.0], radius=6.0, destination_ned=goal_ned,
                          current_ned=[0.0, 0.3, 0.0])
    exec(compile(doc_example(), str(DOC), "exec"), {"vehicle": vehicle})
    assert vehicle.calls > 100
    assert np.linalg.norm(vehicle.p - goal_ned) <= 3.0  # arrived
    assert vehicle.echoes > 0  # the sonar saw the sphere ...
    assert vehicle.clearance > 0.0  # ... and the vehicle went around it
