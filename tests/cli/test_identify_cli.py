"""``apfnav identify``: a preset flown and fitted, a log fitted, and the user errors."""

from __future__ import annotations

import math
import tomllib

import pytest

from apfnav.cli.main import main
from apfnav.control.profiles import VehicleProfile
from apfnav.sim.identify import identify, write_log


def error_lines(capsys) -> list[str]:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    lines = [ln for ln in cap.err.strip().splitlines() if ln.startswith("error: ")]
    assert lines, f"expected an error message, got {cap.err!r}"
    return lines


def test_identify_a_preset(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["identify", "--vehicle", "unicycle", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "turns on the spot" in cap.out and "heading lag" in cap.out
    assert {p.name for p in out.iterdir()} >= {"profile.toml", "trials.png", "trials.csv",
                                                "apfnav-manifest.json"}
    data = tomllib.loads((out / "profile.toml").read_text())
    prof = VehicleProfile.from_dict(data["profile"])
    assert prof.can_turn_on_spot and prof.dimension == 2
    assert data["identification"]["source"] == "preset unicycle"
    assert (out / "trials.png").stat().st_size > 10_000
    # the log written beside it gives the same profile through --log
    out2 = tmp_path / "out2"
    assert main(["identify", "--log", str(out / "trials.csv"), "--hull-radius", "0.22",
                 "--speed-range", "0,2", "--out", str(out2)]) == 0
    again = VehicleProfile.from_dict(tomllib.loads((out2 / "profile.toml").read_text())["profile"])
    assert again == prof
    assert not (out2 / "trials.csv").exists()


def test_identify_a_3d_log(tmp_path, capsys):
    _, log = identify("auv")
    path = write_log(log, tmp_path / "auv.csv", decimals=6)
    out = tmp_path / "out"
    assert main(["identify", "--log", str(path), "--hull-radius", "0.5", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "max pitch" in cap.out and "check on the zig-zag" in cap.out
    assert "note: speed_range not given" in cap.err
    data = tomllib.loads((out / "profile.toml").read_text())
    assert data["profile"]["turn_radius"] == pytest.approx(20.8, rel=0.01)
    assert 10 < data["profile"]["max_pitch_deg"] < 30
    assert data["identification"]["pitch_steps"][0]["limited"] is True
    assert math.isfinite(data["identification"]["check_error"])


@pytest.mark.parametrize(("args", "message"), [
    ([], "error: --vehicle: give either --vehicle PRESET or --log FILE"),
    (["--vehicle", "auv", "--log", "x.csv"], "not both"),
    (["--vehicle", "boat"], "error: --vehicle: expected one of point, point-3d"),
    (["--log", "missing.csv", "--hull-radius", "1"], "error: --log: missing.csv: no such file"),
    (["--vehicle", "point", "--dimension", "4"], "error: --dimension: expected 2 or 3"),
    (["--vehicle", "point", "--speed-range", "fast"], "error: --speed-range: expected"),
])
def test_usage_errors(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["identify", *args]) == 2
    assert message in error_lines(capsys)[0]
    assert not (tmp_path / "apfnav-identify").exists()


def test_log_errors(tmp_path, capsys):
    _, log = identify("point")
    path = write_log(log, tmp_path / "log.csv")
    assert main(["identify", "--log", str(path), "--out", str(tmp_path / "o")]) == 2
    assert error_lines(capsys) == [
        "error: --hull-radius: required with --log (a log cannot show the hull's size), in m"]
    short = write_log({k: v[:400] for k, v in log.items()}, tmp_path / "short.csv")
    assert main(["identify", "--log", str(short), "--hull-radius", "0.5",
                 "--out", str(tmp_path / "o")]) == 2
    (line,) = error_lines(capsys)
    assert line.startswith(f"error: {short}: no zig-zag")
