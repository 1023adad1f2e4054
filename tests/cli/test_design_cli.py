"""``apfnav design``: the tables printed, a profile file read, and the user errors."""

from __future__ import annotations

import tomllib

import pytest

from apfnav.cli.main import main
from apfnav.control.config import ControllerConfig
from apfnav.control.profiles import VehicleProfile

POINT = VehicleProfile(speed=1.0, speed_range=(0.0, 1.0), turn_radius=0.0,
                       nomoto_time_constant=0.0, heading_lag=0.0, overshoot=0.0,
                       hull_radius=0.3, dimension=2, can_stop=True, can_turn_on_spot=True)


def _profile_file(tmp_path, profile: VehicleProfile):
    from apfnav.scenarios.toml_writer import dump_toml

    path = tmp_path / "profile.toml"
    path.write_text(dump_toml({"profile": profile.to_dict(), "identification": {"x": 1}}))
    return path


def _controller(out: str) -> dict:
    text = out.split("\nparameter ")[0]
    return tomllib.loads(text)["controller"]


def test_design_from_a_preset(capsys):
    assert main(["design", "--vehicle", "auv", "--sensor", "fls"]) == 0
    out = capsys.readouterr().out
    table = _controller(out)
    cfg = ControllerConfig.from_table(table)
    assert cfg.descent == "reachable" and cfg.sensor_range == 30.0
    assert "parameter" in out and "reason" in out and "avoidance distance" in out
    assert "warning:" not in out


def test_design_from_a_profile_file_with_warnings(tmp_path, capsys):
    path = _profile_file(tmp_path, POINT)
    assert main(["design", "--profile", str(path), "--sensor", "lidar", "--range", "8",
                 "--fov", "60"]) == 0
    out = capsys.readouterr().out
    cfg = ControllerConfig.from_table(_controller(out))
    assert cfg.sensor_range == 8.0 and cfg.braking_factor == 1.0
    assert "warning: this sensor sees 30 deg either side" in out


@pytest.mark.parametrize("args, where", [
    (["--sensor", "fls"], "--vehicle"),
    (["--vehicle", "auv", "--profile", "p.toml", "--sensor", "fls"], "--vehicle"),
    (["--vehicle", "bus", "--sensor", "fls"], "--vehicle"),
    (["--vehicle", "point", "--sensor", "sonar"], "--sensor"),
    (["--vehicle", "point", "--sensor", "omni", "--range", "-3"], "--range"),
    (["--vehicle", "point", "--sensor", "omni", "--fov", "90"], "--fov"),
    (["--vehicle", "point", "--sensor", "lidar", "--fov", "400"], "--fov"),
    (["--profile", "missing.toml", "--sensor", "omni"], "--profile"),
])
def test_user_errors_exit_2(args, where, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["design", *args]) == 2
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    lines = [ln for ln in cap.err.splitlines() if ln.startswith("error: ")]
    assert lines and lines[0].startswith(f"error: {where}")


def test_a_bad_profile_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[profile]\nspeed = 'fast'\n")
    assert main(["design", "--profile", str(bad), "--sensor", "omni"]) == 2
    assert "error: --profile" in capsys.readouterr().err
    junk = tmp_path / "junk.toml"
    junk.write_text("not = = toml")
    assert main(["design", "--profile", str(junk), "--sensor", "omni"]) == 2
    assert "not a TOML file" in capsys.readouterr().err
