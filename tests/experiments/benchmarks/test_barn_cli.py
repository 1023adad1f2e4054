"""``apfnav barn`` / ``apfnav barn-report`` on a few worlds with a temporary results file,
resume, report, gallery, and the error paths (exit 2, one line)."""

from __future__ import annotations

import sqlite3

import pytest
import typer
from typer.testing import CliRunner

from apfnav.cli.barn import main, parse_seeds, register
from apfnav.errors import ConfigError


@pytest.fixture(scope="module")
def app() -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def _root() -> None:
        """test app"""

    register(app)
    return app


@pytest.fixture(scope="module")
def db(app, tmp_path_factory):
    """Worlds 0 and 1 with the design (the default) and the paper's literal logic
    in this process."""
    path = tmp_path_factory.mktemp("barn") / "barn.sqlite"
    res = CliRunner().invoke(app, ["barn", "--worlds", "0-1", "--controllers",
                                   "potential,paper", "--db", str(path),
                                   "--workers", "0", "-q"])
    assert res.exit_code == 0, res.output
    assert "4 runs: 0 already stored, 4 done, 0 failed" in res.stderr
    return path, res


def _one_error_line(result) -> str:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in result.output
    return lines[0]


def test_barn_prints_its_table(db):
    _, res = db
    out = res.stdout
    assert "| potential | 2 x 1 |" in out and "| paper | 2 x 1 |" in out
    assert "DWA (published)" in out
    with sqlite3.connect(db[0]) as c:
        rows = c.execute("SELECT scenario, label, seed, outcome FROM runs ORDER BY id").fetchall()
    assert len(rows) == 4
    assert {r[0] for r in rows} == {"barn-000", "barn-001"}
    assert {r[1] for r in rows} == {"potential", "paper"}


def test_barn_resumes(app, db):
    path, _ = db
    res = CliRunner().invoke(app, ["barn", "--worlds", "0-1", "--controllers",
                                   "potential,paper", "--db", str(path),
                                   "--workers", "0", "-q"])
    assert res.exit_code == 0, res.output
    assert "4 already stored, 0 done" in res.stderr
    # a subset asks for nothing new either, and prints only its own rows
    res = CliRunner().invoke(app, ["barn", "--worlds", "1", "--controllers", "potential",
                                   "--db", str(path), "--workers", "0", "-q"])
    assert res.exit_code == 0 and "1 already stored, 0 done" in res.stderr
    assert "| potential | 1 x 1 |" in res.stdout and "| paper |" not in res.stdout


def test_barn_report_and_gallery(app, db, tmp_path):
    path, _ = db
    out = tmp_path / "rep"
    res = CliRunner().invoke(app, ["barn-report", str(path), "--out", str(out),
                                   "--workers", "0", "--limit", "1"])
    assert res.exit_code == 0, res.output
    text = (out / "barn.md").read_text()
    assert "BARN geometry, kinematic protocol" in text
    assert "The challenge's test worlds (1 of 50" in text  # world 0 is a test world
    assert "DWA (challenge, published)" in text
    pngs = sorted(p.name for p in (out / "gallery").glob("*.png"))
    with sqlite3.connect(path) as c:
        failed = c.execute("SELECT COUNT(DISTINCT label) FROM runs WHERE success = 0")
        n_labels = failed.fetchone()[0]
    assert len(pngs) == n_labels  # --limit 1 per label
    if pngs:
        assert pngs[0].startswith("barn-00") and "## Failure gallery" in text
        assert (out / "gallery" / pngs[0]).stat().st_size > 10_000
    import json

    listed = json.loads((out / "apfnav-manifest.json").read_text())["files"]
    assert listed[0] == "barn.md" and sorted(listed[1:]) == [f"gallery/{p}" for p in pngs]
    if pngs:  # without the gallery the earlier figures stay, named as not rewritten
        res = CliRunner().invoke(app, ["barn-report", str(path), "--out", str(out),
                                       "--no-gallery"])
        assert res.exit_code == 0, res.output
        assert f"gallery/{pngs[0]}" in res.stderr and "warning: --out: " in res.stderr
        assert (out / "gallery" / pngs[0]).exists()


@pytest.mark.parametrize("args, needle", [
    (["barn", "--worlds", "0-300"], "world 300 does not exist"),
    (["barn", "--worlds", "x"], "--worlds"),
    (["barn", "--worlds", "0", "--controllers", "dwa"], "unknown controller 'dwa'"),
    (["barn", "--worlds", "0", "--seeds", "a"], "--seeds"),
    (["barn", "--worlds", "0", "--workers", "-1"], "--workers"),
])
def test_barn_errors_exit_2_with_one_line(app, tmp_path, args, needle):
    res = CliRunner().invoke(app, [*args, "--db", str(tmp_path / "x.sqlite"), "-q"])
    assert needle in _one_error_line(res)


def test_barn_report_errors(app, tmp_path):
    missing = tmp_path / "missing.sqlite"
    assert "not found" in _one_error_line(CliRunner().invoke(app, ["barn-report",
                                                                   str(missing)]))
    junk = tmp_path / "junk.sqlite"
    junk.write_text("not a database")
    assert "not an apfnav results file" in _one_error_line(
        CliRunner().invoke(app, ["barn-report", str(junk), "--out", str(tmp_path / "o")]))
    empty = tmp_path / "empty.sqlite"
    from apfnav.experiments.batch.store import ResultStore

    ResultStore(empty).close()
    assert "no BARN runs" in _one_error_line(
        CliRunner().invoke(app, ["barn-report", str(empty), "--out", str(tmp_path / "o")]))
    assert "--limit" in _one_error_line(
        CliRunner().invoke(app, ["barn-report", str(empty), "--limit", "-2"]))


def test_barn_report_unknown_gallery_label_is_an_error(app, db, tmp_path):
    path, _ = db
    out = tmp_path / "o"
    line = _one_error_line(CliRunner().invoke(app, ["barn-report", str(path), "--out", str(out),
                                                    "--controllers", "potentail"]))
    assert line.startswith("error: --controllers: ") and "'potentail'" in line
    assert "have: paper, potential" in line
    assert not out.exists()  # the bad option is caught before the directory is made


def test_barn_report_checks_labels_before_building_the_tables(db, tmp_path, monkeypatch):
    from apfnav.experiments.benchmarks import barn_report

    def _not_called(rows):
        raise AssertionError("barn_markdown ran before the label check")

    monkeypatch.setattr(barn_report, "barn_markdown", _not_called)
    with pytest.raises(barn_report.BarnReportError, match="'potentail'"):
        barn_report.write_barn_report(db[0], tmp_path / "o", labels=["potentail"])
    with pytest.raises(barn_report.BarnReportError, match="got none"):
        barn_report.write_barn_report(db[0], tmp_path / "o", labels=[])


def test_parse_seeds():
    assert parse_seeds("0") == (0,)
    assert parse_seeds("0-2,7") == (0, 1, 2, 7)
    for bad in ("", "-1", "3-1", "a"):
        with pytest.raises(ConfigError, match="seeds"):
            parse_seeds(bad)


def test_stand_alone_entry_point(capsys):
    assert main(["barn", "--worlds", "999", "-q"]) == 2
    assert "error:" in capsys.readouterr().err
    assert main(["--help"]) == 0


def test_registered_in_the_main_command():
    from apfnav.cli.main import app as main_app

    names = {c.name for c in main_app.registered_commands}
    assert {"barn", "barn-report"} <= names
