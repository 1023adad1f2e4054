"""The batch and report commands, through a typer app built here with ``register``."""

from __future__ import annotations

import subprocess
import sys

import pytest
import typer
from typer.testing import CliRunner

from apfnav.cli.batch import main, register

TINY = """\
name = "tiny-cli"
[[scenarios]]
generator = "random_circles"
count = 2
distance = 8.0
max_duration = 15.0
[[controllers]]
name = "potential"
[[controllers]]
name = "plain"
"""


@pytest.fixture(scope="module")
def app() -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def _root() -> None:
        """test app"""

    register(app)
    return app


def _one_error_line(result) -> str:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in result.output
    return lines[0]


def test_batch_then_report(app, tmp_path):
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY)
    db = tmp_path / "r.sqlite"
    runner = CliRunner()
    res = runner.invoke(app, ["batch", str(suite), "--db", str(db), "--workers", "0", "-q"])
    assert res.exit_code == 0, res.output
    assert "4 done, 0 failed" in res.stderr
    res = runner.invoke(app, ["batch", str(suite), "--db", str(db), "--workers", "0", "-q"])
    assert res.exit_code == 0 and "4 already stored, 0 done" in res.stderr
    out = tmp_path / "rep"
    res = runner.invoke(app, ["report", str(db), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("| Suite | Controller |")
    assert "| tiny-cli | potential | 2 |" in res.stdout
    assert (out / "report.md").is_file() and (out / "runs.parquet").is_file()
    res = runner.invoke(app, ["report", str(db), "--out", str(out), "--reference", "nope"])
    assert "--reference" in _one_error_line(res)
    fresh = tmp_path / "never-made"
    res = runner.invoke(app, ["report", str(db), "--out", str(fresh), "--reference", "nope"])
    assert "--reference" in _one_error_line(res)
    assert not fresh.exists()  # the bad option is caught before the directory is made


def test_a_scenario_file_given_as_a_suite_gets_one_line_saying_so(app, tmp_path):
    from apfnav.scenarios.loader import builtin_path

    scenario = tmp_path / "seamount.toml"
    scenario.write_text(builtin_path("vertical-3d").read_text())
    res = CliRunner().invoke(app, ["batch", str(scenario), "--db", str(tmp_path / "r.sqlite")])
    line = _one_error_line(res)
    assert "scenario file" in line and "[[scenarios]]" in line and str(scenario) in line
    assert not (tmp_path / "r.sqlite").exists()


@pytest.mark.parametrize(
    "args, words",
    [
        (["batch", "forest-3dd"], "did you mean 'forest-3d'"),
        (["batch", "missing/suite.toml"], "not found"),
        (["batch", "paper", "--workers", "-3"], "--workers"),
        (["report", "no-such.sqlite"], "not found"),
    ],
)
def test_errors_are_one_line_exit_2(app, tmp_path, args, words, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, args)
    assert words in _one_error_line(res)


def test_malformed_suite_is_one_line_per_problem_naming_file_and_field(app, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "b"\nseedz = 1\n[[scenarios]]\ngenerator = "nope"\n'
        '[[controllers]]\nname = "plain"\n'
    )
    res = CliRunner().invoke(app, ["batch", str(bad), "--db", str(tmp_path / "r.sqlite")])
    assert res.exit_code == 2 and "Traceback" not in res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 2, res.stderr
    assert all(ln.startswith(f"error: {bad}: ") for ln in lines)
    assert any("seedz" in ln for ln in lines)
    assert any(f"{bad}: scenarios[0].generator: " in ln for ln in lines)
    assert not (tmp_path / "r.sqlite").exists()


def test_module_entry_point(tmp_path):
    assert main(["batch", "nope-suite"]) == 2
    assert main(["batch", "paper", "--no-such-option"]) == 2
    assert main(["--help"]) == 0
    res = subprocess.run(
        [sys.executable, "-m", "apfnav.cli.batch", "batch", "nope-suite"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("error: ")
