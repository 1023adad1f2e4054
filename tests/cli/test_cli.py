"""The ``apfnav`` command: every subcommand, its error paths, and the atomic writers.

Most tests call :func:`apfnav.cli.main.main` in-process (fast); a few run the installed
console script in a subprocess where the process boundary matters (``--json`` stdout,
module imports of ``--help``, Ctrl-C).
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from apfnav.cli.main import JSON_KEYS, main
from apfnav.io import atomic_path, write_csv, write_json, write_parquet, write_text

from child_process import default_sigint  # isort: skip

SCENARIO_2D = """\
name = "cli-2d"
description = "a circle and a triangle, for CLI tests"
dimension = 2
dt = 0.1
duration = 40.0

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
range = 6.0
rays = 36

[[obstacles]]
type = "circle"
center = [10.0, 0.5]
radius = 2.0

[[obstacles]]
type = "polygon"
vertices = [[14.0, -4.0], [16.0, -4.0], [15.0, -2.0]]
"""

SCENARIO_3D = """\
name = "cli-3d"
dimension = 3
dt = 0.1
duration = 40.0

[start]
position = [0.0, 0.0, -20.0]

[goal]
position = [40.0, 0.0, -20.0]
radius = 2.0

[vehicle]
model = "point"
speed = 1.5
radius = 0.5

[sensor]
model = "omni"
range = 10.0
rays = 64

[[obstacles]]
type = "sphere"
center = [20.0, 1.0, -20.0]
radius = 3.0

[[obstacles]]
type = "heightfield"
origin = [-10.0, -20.0]
spacing = 20.0
heights = [[-45.0, -44.0], [-44.0, -42.0], [-43.0, -41.0], [-45.0, -43.0]]
"""

APFNAV = [sys.executable, "-m", "apfnav.cli.main"]
ENV = {**os.environ, "COLUMNS": "120", "NO_COLOR": "1"}


def run_cli(*args: str, timeout: float = 60.0, cwd: Path | None = None):
    return subprocess.run([*APFNAV, *args], capture_output=True, text=True, env=ENV,
                          timeout=timeout, cwd=cwd)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("scenarios")
    s2, s3 = d / "cli-2d.toml", d / "cli-3d.toml"
    s2.write_text(SCENARIO_2D)
    s3.write_text(SCENARIO_3D)
    bad = d / "bad.toml"
    bad.write_text(SCENARIO_2D.replace("radius = 2.0", "radius = -2.0")
                   .replace('model = "omni"', 'model = "sonar"'))
    return {"2d": s2, "3d": s3, "bad": bad, "dir": d}


def assert_clean_error(text: str) -> None:
    assert "Traceback" not in text
    assert text.strip(), "expected an error message"


def one_line_error(capsys) -> str:
    cap = capsys.readouterr()
    assert_clean_error(cap.err)
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    return lines[0]


# --------------------------------------------------------------------------- help, imports


def test_import_does_not_load_matplotlib_or_the_simulator():
    code = "import sys, json, apfnav.cli.main; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=ENV).stdout
    mods = set(json.loads(out))
    assert not {m for m in mods if m.split(".")[0] in ("matplotlib", "pyarrow", "pydantic")}
    assert "apfnav.sim.simulate" not in mods
    assert "apfnav.plots.paths" not in mods


def test_console_script_help_exits_0():
    r = run_cli("--help")
    assert r.returncode == 0, r.stderr
    for cmd in ("scenarios", "validate", "run", "compare", "field", "reproduce"):
        assert cmd in r.stdout


@pytest.mark.parametrize("cmd", ["scenarios", "validate", "run", "compare", "field",
                                 "reproduce"])
def test_every_subcommand_has_help(cmd, capsys):
    assert main([cmd, "--help"]) == 0
    out = capsys.readouterr().out
    assert "Usage" in out and cmd in out


def test_version(capsys):
    from apfnav import __version__

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"apfnav {__version__}"


def test_no_arguments_prints_help(capsys):
    assert main([]) == 0
    assert "Usage" in capsys.readouterr().out


def test_unknown_subcommand_exits_2(capsys):
    assert main(["frobnicate"]) == 2
    assert "frobnicate" in one_line_error(capsys)


# --------------------------------------------------------------------------- scenarios


def test_scenarios_lists_builtins(capsys):
    from apfnav.scenarios import builtin_scenarios

    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in builtin_scenarios():
        assert name in out


# --------------------------------------------------------------------------- validate


def test_validate_valid_files(files, capsys):
    assert main(["validate", str(files["2d"]), str(files["3d"])]) == 0
    out = capsys.readouterr().out
    assert f"{files['2d']}: ok" in out and f"{files['3d']}: ok" in out


def test_validate_reports_each_problem_on_one_line(files, capsys):
    missing = files["dir"] / "missing.toml"
    rc = main(["validate", str(files["2d"]), str(files["bad"]), str(missing)])
    assert rc == 2
    cap = capsys.readouterr()
    assert_clean_error(cap.err)
    lines = cap.err.strip().splitlines()
    assert all(ln.startswith("error: ") for ln in lines)  # as every other command
    bad = [ln for ln in lines if ln.startswith(f"error: {files['bad']}: ")]
    assert len(bad) >= 2  # the negative radius and the unknown sensor model
    assert any("obstacles[0].radius" in ln for ln in bad)
    assert any("sensor" in ln for ln in bad)
    assert any(ln.startswith(f"error: {missing}: ") for ln in lines)
    for ln in bad:  # error: file: field: message
        assert len(ln.split(": ", 3)) == 4


def test_validate_needs_a_file(capsys):
    assert main(["validate"]) == 2
    assert_clean_error(capsys.readouterr().err)


# --------------------------------------------------------------------------- run


def test_run_json_prints_exactly_one_object():
    r = run_cli("run", "deadlock-2d", "--json")
    assert r.returncode == 0, r.stderr
    obj = json.loads(r.stdout)  # the whole of stdout is one JSON document
    assert isinstance(obj, dict)
    assert r.stdout.strip().count("\n") == 0
    assert tuple(obj) == JSON_KEYS
    assert obj["scenario"] == "deadlock-2d" and obj["controller"] == "potential"
    assert obj["seed"] == 0
    assert isinstance(obj["success"], bool) and isinstance(obj["collided"], bool)
    assert obj["time_s"] is None or obj["time_s"] > 0
    assert obj["escapes"] is None or obj["escapes"] >= 0


def test_run_json_plain_has_null_escapes(files, capsys):
    assert main(["run", str(files["2d"]), "-c", "plain", "--seed", "3", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["controller"] == "plain" and obj["seed"] == 3
    assert obj["escapes"] is None


def test_run_summary(files, capsys):
    assert main(["run", str(files["2d"])]) == 0
    out = capsys.readouterr().out
    for word in ("outcome", "time [s]", "energy index", "min clearance [m]"):
        assert word in out


def test_run_out_writes_every_file(files, tmp_path, capsys):
    import pyarrow.parquet as pq

    out = tmp_path / "run"
    assert main(["run", str(files["3d"]), "--out", str(out), "--json", "--dpi", "60"]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)  # --out does not add anything to stdout
    for name in ("trajectory.csv", "trajectory.parquet", "metrics.json", "path.png",
                 "path3d.png"):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.glob("*.part")) and not list(out.glob(".*"))
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    table = pq.read_table(out / "trajectory.parquet")
    assert table.num_rows == len(rows) > 1
    assert {"t", "x", "y", "z", "mode"} <= set(table.column_names)
    assert table.column_names == list(rows[0])
    meta = json.loads((out / "metrics.json").read_text())
    assert set(JSON_KEYS) <= set(meta) and meta["outcome"] in ("arrived", "collided",
                                                                 "timeout")
    assert (out / "path.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_record_every_thins_the_trajectory_not_the_metrics(files, tmp_path, capsys):
    rows, metrics = {}, {}
    for k in (1, 10):
        out = tmp_path / f"every{k}"
        assert main(["run", str(files["2d"]), "--out", str(out), "--json",
                     "--record-every", str(k)]) == 0
        metrics[k] = json.loads(capsys.readouterr().out)
        with (out / "trajectory.csv").open() as fh:
            rows[k] = list(csv.DictReader(fh))
    assert metrics[10] == metrics[1]
    assert 1 < len(rows[10]) < len(rows[1]) / 5
    assert rows[10][0] == rows[1][0] and rows[10][-1] == rows[1][-1]


@pytest.mark.parametrize("args, needle", [
    (["run", "deadlock-2d", "--record-every", "0"], "--record-every"),
    (["run", "no-such-scenario"], "no-such-scenario"),
    (["run", "missing-file.toml"], "missing-file.toml"),
    (["run", "deadlock-2d", "--controller", "bogus"], "--controller"),
    (["run", "deadlock-2d", "--seed", "-1"], "--seed"),
    (["run", "deadlock-2d", "--seed", "x"], "--seed"),
    (["run", "deadlock-2d", "--controller", "sequential"], "3D"),
    (["run", "deadlock-2d", "--no-such-option"], "--no-such-option"),
    (["run"], "SCENARIO: required argument is missing"),
])
def test_run_errors_exit_2_with_one_line(args, needle, capsys):
    assert main(args) == 2
    assert needle in one_line_error(capsys)


def test_run_invalid_file_one_line_per_problem(files, capsys):
    assert main(["run", str(files["bad"])]) == 2
    cap = capsys.readouterr()
    assert_clean_error(cap.err)
    lines = cap.err.strip().splitlines()
    assert len(lines) >= 2 and all(str(files["bad"]) in ln for ln in lines)
    assert cap.out == ""


def test_run_error_in_subprocess_has_no_traceback():
    r = run_cli("run", "no-such-scenario", "--json")
    assert r.returncode == 2
    assert r.stdout == ""
    assert_clean_error(r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1


# --------------------------------------------------------------------------- compare


def test_compare_default_2d(files, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(files["2d"]), "--out", str(out), "--dpi", "60"]) == 0
    cap = capsys.readouterr()
    assert "potential" in cap.out and "plain" in cap.out
    for name in ("compare.png", "time.png", "energy.png", "compare.csv"):
        assert (out / name).stat().st_size > 0, name
    with (out / "compare.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["controller"] for r in rows] == ["potential", "plain"]


def test_compare_explicit_3d(files, capsys):
    assert main(["compare", str(files["3d"]), "--controllers", "sequential,potential"]) == 0
    out = capsys.readouterr().out
    assert "sequential" in out and "potential" in out


@pytest.mark.parametrize("value", ["potential,bogus", ",", "plain,plain"])
def test_compare_bad_controllers(files, value, capsys):
    assert main(["compare", str(files["2d"]), "--controllers", value]) == 2
    assert "--controllers" in one_line_error(capsys)


# --------------------------------------------------------------------------- field


def test_field_2d(files, tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["field", str(files["2d"]), "--out", str(out), "--dpi", "50"]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_field_3d_slice_default_name(files, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["field", str(files["3d"]), "--z", "-21", "--dpi", "50"]) == 0
    assert (tmp_path / "cli-3d-field.png").stat().st_size > 0


@pytest.mark.parametrize("z, words", [
    ("nan", "expected a finite height in m, got nan"),
    ("inf", "expected a finite height in m, got inf"),
    ("-1e9", "expected a height in [-55, -7] m for 'cli-3d'"),
    ("10", "got z = 10 m"),
])
def test_field_z_must_be_finite_and_within_the_scenario(files, z, words, tmp_path, capsys,
                                                        monkeypatch):
    import apfnav.plots.field

    def no_simulation(*a, **k):  # the check comes before any simulation
        raise AssertionError("simulated")

    monkeypatch.setattr(apfnav.plots.field, "simulate", no_simulation)
    out = tmp_path / "f.png"
    assert main(["field", str(files["3d"]), f"--z={z}", "--out", str(out)]) == 2
    line = one_line_error(capsys)
    assert line.startswith("error: --z: ") and words in line
    assert not out.exists()


def test_field_z_is_not_for_a_2d_scenario(files, tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["field", str(files["2d"]), "--z", "0", "--out", str(out)]) == 2
    line = one_line_error(capsys)
    assert line.startswith("error: --z: not applicable to the 2D scenario 'cli-2d'")
    assert not out.exists()


def test_field_z_at_the_edge_of_the_range_is_drawn(files, tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["field", str(files["3d"]), "--z", "-7", "--out", str(out), "--dpi", "40"]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_field_unknown_scenario(capsys):
    assert main(["field", "no-such-scenario"]) == 2
    assert "no-such-scenario" in one_line_error(capsys)


# --------------------------------------------------------------------------- reproduce


def test_reproduce_command(tmp_path):
    out = tmp_path / "results"
    r = run_cli("reproduce", "--out", str(out), "--dpi", "50", timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    for name in ("fig1_field.png", "fig4_deadlock_2d.png", "fig5_vertical_3d.png",
                 "fig6_horizontal_3d.png", "fig7_time.png", "fig8_energy.png",
                 "results.md", "results.csv"):
        assert (out / name).stat().st_size > 0, name
    assert "reproduced" in r.stdout


def test_reproduce_bad_option(capsys):
    assert main(["reproduce", "--seed", "-3"]) == 2
    assert "--seed" in one_line_error(capsys)



def test_ctrl_c_exits_130_and_keeps_old_results(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "results.md").write_text("OLD\n")
    (out / "results.csv").write_text("OLD\n")
    proc = subprocess.Popen([*APFNAV, "reproduce", "--out", str(out), "--dpi", "50"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV, preexec_fn=default_sigint)
    deadline = time.monotonic() + 60
    while not (out / "fig1_field.png").exists() and time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:  # pragma: no cover - the machine finished before the signal
        pytest.skip("reproduce finished before the interrupt arrived")
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert (out / "results.md").read_text() == "OLD\n"
    assert (out / "results.csv").read_text() == "OLD\n"
    leftovers = [p.name for p in out.iterdir() if p.name.endswith(".part")
                 or p.name.startswith(".")]
    assert leftovers == []
    for p in out.glob("*.png"):  # whatever was written is complete
        assert p.read_bytes()[-8:] == b"IEND\xaeB`\x82"


# --------------------------------------------------------------------------- atomic io


def test_atomic_path_replaces_on_success(tmp_path):
    target = tmp_path / "sub" / "a.txt"
    with atomic_path(target) as tmp:
        assert tmp.parent == target.parent and tmp != target
        tmp.write_text("new")
        assert not target.exists()
    assert target.read_text() == "new"
    assert os.listdir(target.parent) == ["a.txt"]


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_atomic_path_keeps_the_old_file_on_an_exception(tmp_path, exc):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(exc), atomic_path(target) as tmp:
        tmp.write_text("half-writ")
        raise exc()
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_writers(tmp_path):
    import pyarrow.parquet as pq

    write_text(tmp_path / "t.txt", "hello\n")
    write_json(tmp_path / "m.json", {"a": float("nan"), "b": (1, 2), "c": None})
    write_csv(tmp_path / "c.csv", {"x": [1.0, 2.0], "mode": ["track", "escape"]})
    write_parquet(tmp_path / "p.parquet", {"x": [1.0, 2.0], "mode": ["track", "escape"]})
    assert (tmp_path / "t.txt").read_text() == "hello\n"
    assert json.loads((tmp_path / "m.json").read_text()) == {"a": None, "b": [1, 2],
                                                             "c": None}
    assert (tmp_path / "c.csv").read_text().splitlines() == ["x,mode", "1.0,track",
                                                             "2.0,escape"]
    assert pq.read_table(tmp_path / "p.parquet").to_pydict() == {
        "x": [1.0, 2.0], "mode": ["track", "escape"]}
    with pytest.raises(ValueError, match="equal lengths"):
        write_csv(tmp_path / "c.csv", {"x": [1], "y": [1, 2]})
    assert (tmp_path / "c.csv").read_text().startswith("x,mode")  # untouched
    assert sorted(os.listdir(tmp_path)) == ["c.csv", "m.json", "p.parquet", "t.txt"]


def test_installed_console_script():
    script = Path(sys.executable).with_name("apfnav")
    if not script.exists():  # pragma: no cover - not installed with its scripts
        pytest.skip("the apfnav console script is not installed next to this Python")
    r = subprocess.run([str(script), "--version"], capture_output=True, text=True, env=ENV)
    assert r.returncode == 0 and r.stdout.startswith("apfnav ")


def test_internal_error_is_one_line_exit_1(monkeypatch, capsys):
    import apfnav.scenarios

    def boom():
        raise RuntimeError("something\nbroke")

    monkeypatch.setattr(apfnav.scenarios, "builtin_scenarios", boom)
    monkeypatch.delenv("APFNAV_DEBUG", raising=False)
    assert main(["scenarios"]) == 1
    line = one_line_error(capsys)
    assert "internal error" in line and "RuntimeError: something broke" in line
    monkeypatch.setenv("APFNAV_DEBUG", "1")
    with pytest.raises(RuntimeError):
        main(["scenarios"])


def test_field_slice_inside_the_obstacles(files, tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["field", str(files["3d"]), "--z", "-100", "--out", str(out)]) == 2
    assert "z = -100 m" in one_line_error(capsys)
    assert not out.exists()
    # within the range but below the seabed (-45 m at its lowest): solid everywhere
    assert main(["field", str(files["3d"]), "--z", "-50", "--out", str(out)]) == 2
    line = one_line_error(capsys)
    assert line.startswith("error: --z: the slice z = -50 m lies inside the obstacles")
    assert not out.exists()


def test_unwritable_out_fails_before_any_simulation(tmp_path):
    import subprocess
    import sys

    blocker = tmp_path / "a-file"
    blocker.write_text("keep me")
    p = subprocess.run(
        [sys.executable, "-m", "apfnav.cli.main", "run", "deadlock-2d", "--out",
         str(blocker / "sub")],
        capture_output=True, text=True,
    )
    assert p.returncode == 2
    assert "--out" in p.stderr and "cannot write here" in p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""
    assert blocker.read_text() == "keep me"
