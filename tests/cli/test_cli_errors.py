"""One error style for every ``apfnav`` command: ``error: <subject>: <message>``.

Every user mistake, whichever command (the core ones, ``batch``/``report``, ``barn``/
``barn-report``) and whichever layer (typer's own option parsing, the command, the
library) caught it, prints lines starting ``error: `` that name the option as it is
typed (``--out``, not ``out``), exits with 2 and shows no traceback.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from apfnav.cli.main import main


def error_lines(capsys) -> list[str]:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    lines = cap.err.strip().splitlines()
    assert lines, "expected an error message"
    for line in lines:
        assert line.startswith("error: "), line
        assert "apfnav: error" not in line and "Invalid value for" not in line
    return lines


@pytest.fixture()
def a_file(tmp_path):
    path = tmp_path / "a-file"
    path.write_text("keep me")
    return path


@pytest.mark.parametrize("args, start", [
    # typer / click parsing: the option as typed, the argument as in the usage line
    (["run", "deadlock-2d", "--seed", "-1"], "error: --seed: "),
    (["run", "deadlock-2d", "--seed", "x"], "error: --seed: "),
    (["run", "deadlock-2d", "--seed"], "error: --seed: "),
    (["run", "deadlock-2d", "--dpi", "1"], "error: --dpi: "),
    (["run", "deadlock-2d", "--jso"], "error: --jso: no such option (did you mean --json"),
    (["run", "deadlock-2d", "--json=3"], "error: --json: "),
    (["run"], "error: SCENARIO: required argument is missing"),
    (["run", "deadlock-2d", "extra"], "error: extra: unexpected extra argument"),
    (["frobnicate"], "error: frobnicate: no such command"),
    (["batch", "paper", "-w", "x"], "error: --workers: "),
    # the commands' own checks
    (["run", "deadlock-2d", "--controller", "bogus"], "error: --controller: expected one of"),
    (["run", "deadlock-2d", "-c", "sequential"], "error: --controller: 'sequential'"),
    (["compare", "deadlock-2d", "--controllers", "potential,sequential"],
     "error: --controllers: 'sequential'"),
    (["compare", "deadlock-2d", "--controllers", ","], "error: --controllers: expected"),
    (["barn", "--worlds", "x", "-q"], "error: --worlds: expected"),
    (["barn-report", "x.sqlite", "--limit", "-1"], "error: --limit: expected"),
    # the library: files named first
    (["run", "no-such-scenario"], "error: no-such-scenario: "),
    (["run", "missing.toml"], "error: missing.toml: scenario file not found"),
    (["batch", "forest-3dd"], "error: forest-3dd: unknown suite"),
    (["report", "no-such.sqlite"], "error: no-such.sqlite: results file not found"),
])
def test_every_error_has_the_same_form(args, start, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1, lines
    assert lines[0].startswith(start), lines[0]


@pytest.mark.parametrize("cmd, default_out", [("report", "report"),
                                              ("barn-report", "barn-report")])
def test_missing_results_file_creates_no_output_directory(cmd, default_out, capsys, tmp_path,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([cmd, "typo.sqlite"]) == 2
    assert error_lines(capsys) == ["error: typo.sqlite: results file not found"]
    assert not (tmp_path / default_out).exists()
    assert list(tmp_path.iterdir()) == []


def test_usage_errors_point_to_the_commands_help(capsys):
    assert main(["run", "deadlock-2d", "--seed"]) == 2
    assert error_lines(capsys)[0].endswith("(see 'apfnav run --help')")
    assert main(["batch", "paper", "--no-such-option"]) == 2
    assert error_lines(capsys)[0].endswith("(see 'apfnav batch --help')")


@pytest.mark.parametrize("cmd", [
    ["run", "deadlock-2d"],
    ["compare", "deadlock-2d"],
    ["reproduce"],
    ["report", "RESULTS"],
    ["barn-report", "RESULTS"],
])
def test_out_that_is_a_file_names_the_option_and_keeps_the_file(cmd, a_file, tmp_path,
                                                                capsys):
    from apfnav.experiments.batch.store import ResultStore

    db = tmp_path / "r.sqlite"
    ResultStore(db).close()
    args = [str(db) if a == "RESULTS" else a for a in cmd]
    assert main([*args, "--out", str(a_file)]) == 2
    assert error_lines(capsys) == [f"error: --out: {a_file}: expected a directory, got a file"]
    assert a_file.read_text() == "keep me"


def test_field_out_that_is_a_directory(tmp_path, capsys):
    assert main(["field", "deadlock-2d", "--out", str(tmp_path)]) == 2
    assert error_lines(capsys) == [
        f"error: --out: {tmp_path}: expected a file name, got a directory"]


def test_unwritable_out_names_the_option(a_file, tmp_path, capsys):
    from apfnav.experiments.batch.store import ResultStore

    db = tmp_path / "r.sqlite"
    ResultStore(db).close()
    assert main(["report", str(db), "--out", str(a_file / "sub")]) == 2
    (line,) = error_lines(capsys)
    assert line.startswith(f"error: --out: {a_file / 'sub'}: cannot write here")


def test_a_suite_with_several_problems_gives_a_line_for_each(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad name"\nseeds = 0\n[[scenarios]]\nbuiltin = "vertical-3dd"\n'
                   '[[controllers]]\nname = "potentail"\n')
    assert main(["batch", str(bad), "--db", str(tmp_path / "r.sqlite")]) == 2
    lines = error_lines(capsys)
    assert all(ln.startswith(f"error: {bad}: ") for ln in lines)
    fields = {ln.split(": ")[2] for ln in lines}
    assert {"name", "seeds", "scenarios[0].builtin", "controllers[0].name"} <= fields


def test_validate_and_run_print_the_same_lines(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ndimension = 4\n')
    assert main(["validate", str(bad)]) == 2
    from_validate = error_lines(capsys)
    assert main(["run", str(bad)]) == 2
    assert error_lines(capsys) == from_validate


@pytest.mark.parametrize("module, args", [
    ("apfnav.cli.batch", ["report", "RESULTS", "--out", "A_FILE"]),
    ("apfnav.cli.batch", ["batch", "nope-suite"]),
    ("apfnav.cli.barn", ["barn", "--worlds", "999", "-q"]),
    ("apfnav.cli.barn", ["barn-report", "RESULTS", "--frob"]),
])
def test_stand_alone_entry_points_share_the_style(module, args, a_file, tmp_path):
    from apfnav.experiments.batch.store import ResultStore

    db = tmp_path / "r.sqlite"
    ResultStore(db).close()
    args = [{"RESULTS": str(db), "A_FILE": str(a_file)}.get(a, a) for a in args]
    r = subprocess.run([sys.executable, "-m", module, *args], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
