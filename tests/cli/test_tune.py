"""``apfnav tune``: the outputs of a small study, --multi, and the user errors."""

from __future__ import annotations

import csv
import tomllib

import pytest

from apfnav.cli.main import main
from apfnav.control.config import ControllerConfig

SUITE = """
name = "tiny-cli"
seeds = [0]

[[scenarios]]
generator = "random_circles"
count = 4
seed = 1
distance = 12.0
width = 5.0

[[controllers]]
name = "potential"

[tune]
train = "0:2"
holdout = "2:4"
"""

SPACE = """
[params.w_o]
low = 0.05
high = 3.0

[params.path_halfwidth]
"""


@pytest.fixture
def files(tmp_path):
    suite, space = tmp_path / "suite.toml", tmp_path / "space.toml"
    suite.write_text(SUITE)
    space.write_text(SPACE)
    return suite, space


def _lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.strip()]


def test_tune_writes_the_tuned_table_and_the_held_out_report(files, tmp_path, capsys):
    suite, space = files
    out, db = tmp_path / "out", tmp_path / "study.sqlite"
    args = ["tune", str(suite), "--trials", "3", "--space", str(space), "--study", str(db),
            "--out", str(out), "--workers", "0", "--chunks", "2"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "trial 2:" in captured.err and "3 trials run" in captured.err
    assert "default" in captured.out and "paper" in captured.out
    names = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {"best.toml", "report.md", "holdout.csv", "trials.csv", "history.png",
            "apfnav-manifest.json"} <= names
    table = tomllib.loads((out / "best.toml").read_text())["controller"]
    cfg = ControllerConfig.from_table(table)
    with (out / "trials.csv").open() as fh:
        trials = list(csv.DictReader(fh))
    assert len(trials) == 3 and all(t["state"] == "COMPLETE" for t in trials)
    best = min(trials, key=lambda t: float(t["value"]))
    assert cfg.w_o == pytest.approx(float(best["w_o"]), rel=1e-3)
    assert cfg.path_halfwidth == pytest.approx(float(best["path_halfwidth"]) * 8.0, rel=1e-3)
    with (out / "holdout.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["configuration"] for r in rows] == [f"tuned-{best['number']}", "default",
                                                  "paper"]
    assert all(r["runs"] == "2" for r in rows)
    report = (out / "report.md").read_text()
    assert "## Held-out worlds" in report and "95 % interval" in report
    assert "meets the target" in report or "does NOT meet the target" in report
    # the same command again: the study is complete, nothing runs, the outputs stay
    assert main(args) == 0
    assert "0 trials run (0 pruned), 3 in" in capsys.readouterr().err


def test_multi_writes_the_pareto_front_and_says_there_is_no_pruning(files, tmp_path,
                                                                   capsys):
    suite, space = files
    out = tmp_path / "out"
    assert main(["tune", str(suite), "--trials", "2", "--space", str(space), "--multi",
                 "--study", str(tmp_path / "m.sqlite"), "--out", str(out), "--workers", "0",
                 "--no-holdout", "-q"]) == 0
    front = sorted((out / "pareto").glob("trial-*.toml"))
    assert front
    for path in front:
        ControllerConfig.from_table(tomllib.loads(path.read_text())["controller"])
    report = (out / "report.md").read_text()
    assert "does not prune multi-objective" in report and "Not evaluated" in report
    with (out / "trials.csv").open() as fh:
        trials = list(csv.DictReader(fh))
    assert all(t["success"] and t["time_ratio"] and t["energy"] for t in trials)


@pytest.mark.parametrize("extra, match", [
    (["--trials", "0"], "error: --trials: expected an integer in [1, 100000], got 0"),
    (["--trials", "2", "--workers", "1", "--dask", "local"],
     "error: --dask: give either --workers"),
    (["--trials", "2", "--train", "0-2"], "error: --train: expected world indices as A:B"),
    (["--trials", "2", "--holdout", "1:3"], "error: --holdout: 1:3 overlaps the training"),
    (["--trials", "2", "--space", "SPACE_BAD"],
     "params.w_oo: unknown tunable parameter (did you mean 'params.w_o'?)"),
    (["--trials", "2", "--study", "SUITE"], "error: --study: "),
])
def test_user_errors_are_one_line_and_leave_nothing_behind(files, tmp_path, capsys, extra,
                                                           match):
    suite, space = files
    bad = tmp_path / "bad-space.toml"
    bad.write_text("[params.w_oo]\n")
    extra = [str(bad) if a == "SPACE_BAD" else str(suite) if a == "SUITE" else a
             for a in extra]
    out = tmp_path / "out"
    code = main(["tune", str(suite), "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2
    assert len(_lines(err)) == 1 and err.startswith("error: ") and match in err, err
    assert not out.exists()


def test_a_shipped_suite_needs_a_split(tmp_path, capsys):
    assert main(["tune", "clutter-2d", "--trials", "1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --train: the suite states no split") and len(
        _lines(err)) == 1


def test_ctrl_c_exits_130_and_the_same_command_resumes(files, tmp_path, capsys,
                                                       monkeypatch):
    from apfnav.experiments.tune import study as st

    suite, space = files
    db = tmp_path / "s.sqlite"
    args = ["tune", str(suite), "--trials", "2", "--space", str(space), "--study", str(db),
            "--out", str(tmp_path / "out"), "--workers", "0", "--no-holdout", "-q"]
    original = st.Evaluator.scores

    def interrupted(self, worlds, overrides):
        raise KeyboardInterrupt

    monkeypatch.setattr(st.Evaluator, "scores", interrupted)
    assert main(args) == 130
    assert "run the same command again to resume" in capsys.readouterr().err
    monkeypatch.setattr(st.Evaluator, "scores", original)
    assert main(args) == 0
    assert "2 trials run (0 pruned), 2 in" in capsys.readouterr().err
