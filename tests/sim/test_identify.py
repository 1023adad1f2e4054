"""Manoeuvring trials and the profile fit: each vehicle preset gives plausible values, the
simulator path and the log path agree, and every bad log gets its own error."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ConfigError, InputError
from apfnav.sim.identify import (
    LOG_COLUMNS,
    VEHICLE_PRESETS,
    fit_trials,
    fly_trials,
    identify,
    identify_log,
    make_preset,
    read_log,
    sensor_profile,
    vehicle_facts,
    write_log,
)


@pytest.fixture(scope="module")
def trials():
    """``name -> (profile, log)`` for every preset (about 1 s for all five)."""
    return {name: identify(name) for name in VEHICLE_PRESETS}


def _facts(profile: VehicleProfile) -> dict:
    return {"hull_radius": profile.hull_radius, "speed_range": profile.speed_range}


def _fit(log, profile, **kw):
    return fit_trials(log, **{**_facts(profile), **kw})


def test_log_columns(trials):
    _, log = trials["auv"]
    assert tuple(log)[: len(LOG_COLUMNS)] == LOG_COLUMNS and "rudder" in log
    _, log2 = trials["unicycle"]
    assert tuple(log2) == LOG_COLUMNS  # no rudder; z, pitch, pitch_cmd zero in 2D
    assert not np.any(log2["z"]) and not np.any(log2["pitch_cmd"])
    n = log["t"].shape[0]
    assert all(v.shape == (n,) for v in log.values())
    assert np.all(np.diff(log["t"]) > 0)
    assert np.all(np.abs(log["yaw"]) <= math.pi)  # wrapped, as a logger gives it


# --------------------------------------------------------------------------- presets


def test_auv_mss(trials):
    p, log = trials["auv"]
    auv = make_preset("auv")
    # the turning radius the vehicle model reports as its reaction distance (20.8 m)
    assert p.turn_radius == pytest.approx(auv.reaction_distance, rel=0.01)
    fit = _fit(log, p)
    assert fit.turn.circle_radius == pytest.approx(p.turn_radius, rel=0.005)
    assert not p.can_turn_on_spot and not p.can_stop
    assert p.speed == pytest.approx(auv.speed, rel=0.02)
    assert p.speed_range == (auv.min_speed, auv.max_speed)
    assert 0.5 < p.heading_lag < 4.0
    assert 0.5 < p.nomoto_time_constant < p.heading_lag
    assert p.nomoto_gain == pytest.approx(fit.turn.steady_rate / math.radians(15.0), rel=0.02)
    assert 0.0 < p.overshoot < math.radians(5.0)
    # stern planes saturate before the autopilot's 30 deg pitch limit
    assert math.radians(10.0) < p.max_pitch <= math.radians(30.0)
    assert 0.2 < p.max_climb_rate < p.speed * math.sin(p.max_pitch) * 1.1
    assert all(s.limited for s in fit.pitch_steps)
    assert p.dimension == 3 and p.hull_radius == auv.radius


def test_auv_prestero(trials):
    from apfnav.sim.vehicles import REMUS100

    p, _ = trials["auv-prestero"]
    assert p.turn_radius == pytest.approx(REMUS100.turn_radius, rel=0.02)
    assert 0.2 < p.heading_lag < 3.0
    assert p.max_pitch <= math.radians(30.0)


def test_point_robot_turns_on_the_spot(trials):
    for name in ("point", "point-3d"):
        p, log = trials[name]
        assert p.can_turn_on_spot and p.turn_radius == 0.0 and p.can_stop
        assert p.heading_lag == 0.0 and p.nomoto_time_constant == 0.0 and p.overshoot == 0.0
        assert p.nomoto_gain is None
        fit = _fit(log, p)
        assert fit.nomoto.check_error is None and "one sample" in fit.nomoto.note
    p3, log3 = trials["point-3d"]
    # the point robot follows any pitch set-point: the limits found are the 45 deg step
    assert p3.max_pitch == pytest.approx(math.radians(45.0))
    assert p3.max_climb_rate == pytest.approx(math.sin(math.radians(45.0)))
    assert any("lower bounds" in n for n in _fit(log3, p3).notes)
    assert trials["point"][0].dimension == 2 and trials["point"][0].max_pitch is None


def test_unicycle_turns_on_the_spot(trials):
    p, log = trials["unicycle"]
    uni = make_preset("unicycle")
    assert p.can_turn_on_spot and p.turn_radius == 0.0 and p.can_stop
    assert p.speed == pytest.approx(uni.speed)
    # omega ramps to 2 rad/s at 4 rad/s^2: the heading trails an instant turn by 0.25 s
    assert p.heading_lag == pytest.approx(0.25, abs=0.05)
    fit = _fit(log, p)
    assert fit.turn.steady_rate == pytest.approx(uni.turn_rate, rel=0.01)
    assert fit.nomoto.check_error is not None and fit.nomoto.check_error < 0.3


def test_nomoto_checked_on_the_zigzag(trials):
    """T is fitted on the turning circle and checked on the zig-zag; both are reported."""
    for name in ("auv", "auv-prestero", "unicycle"):
        p, log = trials[name]
        nm = _fit(log, p).nomoto
        assert nm.time_constant == p.nomoto_time_constant
        assert nm.check_time_constant is not None and nm.check_time_constant >= 0.0
        assert 0.0 <= nm.check_error < 0.5
        assert nm.check_windows
    nm = _fit(trials["auv"][1], trials["auv"][0]).nomoto
    assert nm.source == "rudder" and nm.rudder_check_error is not None
    assert nm.check_error < 0.15  # the MSS model's heading is first order with its autopilot


def test_starboard_turning_circle():
    p, _ = identify("auv", turn_direction=-1)
    assert p.turn_radius == pytest.approx(20.8, rel=0.01)


# --------------------------------------------------------------------------- two paths


@pytest.mark.parametrize("name", list(VEHICLE_PRESETS))
def test_identify_log_of_the_csv_equals_identify(trials, name, tmp_path):
    """Full precision: the CSV round-trips floats exactly, so the profile is identical."""
    p, log = trials[name]
    path = write_log(log, tmp_path / "trials.csv")
    assert identify_log(path, **_facts(p)) == p


def _close(a: VehicleProfile, b: VehicleProfile, rel: float, angle: float) -> None:
    for f in dataclasses.fields(VehicleProfile):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name in ("overshoot", "max_pitch") and x is not None:
            assert y == pytest.approx(x, abs=angle), f.name
        elif isinstance(x, float):
            assert y == pytest.approx(x, rel=rel, abs=1e-6), f.name
        else:
            assert y == x, f.name


@pytest.mark.parametrize("name", ["auv", "auv-prestero", "unicycle", "point-3d"])
def test_identify_log_of_a_rounded_csv(trials, name, tmp_path):
    """A logger's precision (1e-5 m and rad): 1e-5 rad of heading noise moves each yaw
    rate by at most 2e-5 / 0.1 s = 2e-4 rad/s, under 0.3 % of the slowest steady turn
    (0.073 rad/s); the fits average hundreds of samples. Tolerance: 0.1 % on lengths,
    times and speeds, 1e-4 rad (0.006 deg) on angles."""
    p, log = trials[name]
    path = write_log(log, tmp_path / "trials.csv", decimals=5)
    _close(p, identify_log(path, **_facts(p)), rel=1e-3, angle=1e-4)


@pytest.mark.parametrize("name", ["auv", "unicycle"])
def test_wrapped_and_unwrapped_headings_agree(trials, name):
    p, log = trials[name]
    unwrapped = {**log, "yaw": np.unwrap(log["yaw"]), "yaw_cmd": np.unwrap(log["yaw_cmd"])}
    assert np.ptp(unwrapped["yaw"]) > 4 * math.pi  # the turning circle went round twice
    shifted = {**log, "yaw": log["yaw"] + 6 * math.pi, "yaw_cmd": log["yaw_cmd"] - 2 * math.pi}
    q = identify_log(unwrapped, **_facts(p))
    _close(p, q, rel=1e-12, angle=1e-12)
    _close(p, identify_log(shifted, **_facts(p)), rel=1e-9, angle=1e-9)


def test_two_hertz_log(trials):
    p, log = trials["auv"]
    q = identify_log({k: v[::5] for k, v in log.items()}, **_facts(p))  # 10 Hz -> 2 Hz
    assert q.turn_radius == pytest.approx(p.turn_radius, rel=0.002)
    assert q.heading_lag == pytest.approx(p.heading_lag, rel=0.05)
    assert q.max_pitch == pytest.approx(p.max_pitch, rel=0.01)


def _reordered(log: dict, split: int) -> dict:
    """The log with rows ``split:`` flown first, then rows ``:split``: the first part is
    moved (time, position, heading rotated about its start) to continue the second."""
    a = {k: v[split:] for k, v in log.items()}
    b = {k: v[:split].copy() for k, v in log.items()}
    dt = float(log["t"][1] - log["t"][0])
    turn = float(a["yaw"][-1] - b["yaw"][0])
    c, s = math.cos(turn), math.sin(turn)
    x0, y0 = b["x"][0], b["y"][0]
    bx = c * (b["x"] - x0) - s * (b["y"] - y0)
    by = s * (b["x"] - x0) + c * (b["y"] - y0)
    step = np.array([math.cos(a["yaw"][-1]), math.sin(a["yaw"][-1])]) * 0.1
    b["x"] = bx + a["x"][-1] + step[0]
    b["y"] = by + a["y"][-1] + step[1]
    b["z"] = b["z"] - b["z"][0] + a["z"][-1]
    b["t"] = b["t"] - b["t"][0] + a["t"][-1] + dt
    b["yaw"] = b["yaw"] + turn
    b["yaw_cmd"] = b["yaw_cmd"] + turn
    return {k: np.concatenate([a[k], b[k]]) for k in log}


def test_manoeuvres_in_another_order(trials):
    p, log = trials["auv"]
    fit = _fit(log, p)
    split = fit.zigzags[0].start - 50  # in the settled straight run before the zig-zag
    moved = _fit(_reordered(log, split), p)
    assert moved.turn.start > moved.zigzags[0].stop  # the zig-zag now comes first
    _close(p, moved.profile, rel=0.01, angle=1e-3)


def test_extra_columns_are_ignored(trials, tmp_path):
    p, log = trials["unicycle"]
    path = tmp_path / "extra.csv"
    with path.open("w") as fh:
        fh.write("mode," + ",".join(log) + ",battery\n")
        for row in zip(*log.values(), strict=True):
            fh.write("auto," + ",".join(repr(float(v)) for v in row) + ",12.5\n")
    assert identify_log(path, **_facts(p)) == p
    assert set(read_log(path)) == set(LOG_COLUMNS)


def test_two_d_log_without_vertical_columns(trials):
    p, log = trials["unicycle"]
    flat = {k: v for k, v in log.items() if k not in ("z", "pitch", "pitch_cmd")}
    assert identify_log(flat, **_facts(p)) == p


def test_structured_array_input(trials):
    p, log = trials["point"]
    table = np.zeros(log["t"].shape[0], dtype=[(k, float) for k in log])
    for k, v in log.items():
        table[k] = v
    assert identify_log(table, **_facts(p)) == p


def test_speed_range_from_the_log(trials):
    p, log = trials["unicycle"]
    fit = fit_trials(log, hull_radius=0.22)  # the unicycle stops to turn on the spot
    assert fit.profile.speed_range == (0.0, p.speed) and fit.profile.can_stop
    assert any("speed_range not given" in n for n in fit.notes)
    p2, log2 = trials["auv"]
    fit2 = fit_trials(log2, hull_radius=0.5)
    assert fit2.profile.speed_range == (p2.speed, p2.speed) and not fit2.profile.can_stop


# --------------------------------------------------------------------------- bad logs


@pytest.fixture(scope="module")
def auv(trials):
    p, log = trials["auv"]
    return p, log, _fit(log, p)


def _bad(log, message, **kw):
    with pytest.raises(InputError, match=message):
        fit_trials(log, hull_radius=0.5, speed_range=(1.2, 2.5), **kw)


def test_missing_column(auv):
    _, log, _ = auv
    _bad({k: v for k, v in log.items() if k != "yaw_cmd"}, r"missing column\(s\) yaw_cmd")
    _bad({k: v for k, v in log.items() if k != "z"}, r"missing column\(s\) z.*pitch steps")


def test_nan(auv):
    _, log, _ = auv
    bad = {**log, "yaw": log["yaw"].copy()}
    bad["yaw"][100] = np.nan
    _bad(bad, r"column 'yaw' has 1 NaN .*row 101 \(t = 10 s\)")


def test_time_going_back(auv):
    _, log, _ = auv
    bad = {**log, "t": log["t"].copy()}
    bad["t"][40], bad["t"][41] = bad["t"][41], bad["t"][40]
    _bad(bad, r"time must increase: row 42 has t = 4 s after t = 4\.1 s")


def test_too_slow(auv):
    _, log, _ = auv
    _bad({k: v[::10] for k, v in log.items()}, r"samples 1 s apart .*2 Hz or faster")


def test_too_short(auv):
    _, log, _ = auv
    _bad({k: v[:10] for k, v in log.items()}, r"too short: 10 rows")


def _without(log: dict, a: int, b: int) -> dict:
    """``log`` without rows ``a:b``, later rows moved back in time to keep the rate."""
    out = {k: np.concatenate([v[:a], v[b:]]) for k, v in log.items()}
    out["t"] = np.concatenate([log["t"][:a], log["t"][b:] - log["t"][b] + log["t"][a]])
    return out


def test_no_zigzag(auv):
    _, log, fit = auv
    _bad(_without(log, fit.zigzags[0].start, fit.zigzags[0].stop), r"no zig-zag: three or more")


def test_no_turning_circle(auv):
    _, log, fit = auv
    tf = fit.turn
    _bad(_without(log, tf.start, tf.stop), r"no turning circle: a heading set-point held")
    # the circle cut short after 300 deg: too short, with the angle turned
    third = tf.start + int(0.85 * (tf.stop - tf.start) / 2)
    _bad(_without(log, third, tf.stop), r"turning circle too short: the heading turned only "
                                        r"\d+ deg .* needs at least 450 deg")


def test_no_pitch_steps(auv):
    _, log, fit = auv
    level = {k: v[: fit.pitch_steps[0].start] for k, v in log.items()}
    _bad(level, r"no pitch steps .*z and pitch are not zero.*dimension=2")
    q = fit_trials(level, hull_radius=0.5, speed_range=(1.2, 2.5), dimension=2)
    assert q.profile.dimension == 2 and q.profile.max_pitch is None
    _bad(level, r"no pitch step up", dimension=3)
    up_only = {k: v[: fit.pitch_steps[1].start] for k, v in log.items()}
    _bad(up_only, r"no pitch step down")


def test_rudder_sign(auv):
    _, log, _ = auv
    _bad({**log, "rudder": -log["rudder"]}, r"rudder column .* check its sign")


def test_bad_csv(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(InputError, match="empty.csv: empty file"):
        read_log(empty)
    text = tmp_path / "text.csv"
    text.write_text("t,x,y,yaw,yaw_cmd\n0,0,0,0,0\n0.1,0.1,0,zero,0\n")
    with pytest.raises(InputError, match=r"text.csv: line 3, column 'yaw': expected a number"):
        read_log(text)
    with pytest.raises(InputError, match="expected a CSV path, a dict"):
        fit_trials(42, hull_radius=0.5)


def test_bad_facts(auv):
    _, log, _ = auv
    with pytest.raises(ConfigError, match=r"VehicleProfile\.hull_radius"):
        fit_trials(log, hull_radius=-1.0, speed_range=(1.2, 2.5))
    with pytest.raises(InputError, match=r"speed 1\.51\d m/s is outside speed_range"):
        fit_trials(log, hull_radius=0.5, speed_range=(0.0, 1.0))


# --------------------------------------------------------------------------- flying


def test_fly_options_are_checked():
    with pytest.raises(ConfigError, match="dt must be"):
        fly_trials("point", dt=0.0)
    with pytest.raises(ConfigError, match="turn_offset_deg must be"):
        fly_trials("point", turn_offset_deg=200.0)
    with pytest.raises(ConfigError, match="zigzag_holds must be"):
        fly_trials("point", zigzag_holds=2)
    with pytest.raises(ConfigError, match="turn_direction must be"):
        fly_trials("point", turn_direction=0)
    with pytest.raises(ConfigError, match=r"vehicle: boat: unknown preset; valid: point"):
        make_preset("boat")


def test_identify_a_vehicle_object():
    from apfnav.sim.vehicles import Unicycle

    slow = Unicycle(speed=1.0, turn_rate=1.0)
    p, _ = identify(slow)
    assert p.can_turn_on_spot and p.speed == pytest.approx(1.0)
    assert vehicle_facts(slow) == {"speed_range": (0.0, 1.0), "hull_radius": 0.22}


def test_sensor_profile_of_simulator_sensors():
    from apfnav.sim.sensors import BeamSensor, LidarSensor, OmniSensor

    assert sensor_profile(BeamSensor(range=25.0)) == SensorProfile.paper_beams(range=25.0)
    assert sensor_profile(OmniSensor(range=8.0)) == SensorProfile(range=8.0, kind="omni")
    lidar = sensor_profile(LidarSensor(fov=math.radians(180.0)))
    assert lidar.kind == "lidar" and lidar.fov_deg == pytest.approx(180.0)
    with pytest.raises(ConfigError, match="sensor: expected"):
        sensor_profile(object())
