"""docs/custom-controller.md cannot rot: its code is the example files, and the example
runs through simulate, the conformance check, a suite, a batch and a report."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

import apfnav
from apfnav.scenarios import load_scenario

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "custom-controller.md"
EXAMPLES = ROOT / "docs" / "examples"
SPEC = "my_controller:slide"


@pytest.fixture()
def examples_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    yield
    sys.modules.pop("my_controller", None)


def test_the_page_shows_the_example_files_as_they_are():
    text = DOC.read_text(encoding="utf-8")
    blocks = re.findall(r"<!-- example: (\S+) -->\n```\w*\n(.*?)```", text, re.S)
    assert {path for path, _ in blocks} == {"docs/examples/my_controller.py",
                                           "docs/examples/clutter-slide.toml"}
    for path, code in blocks:
        assert code == (ROOT / path).read_text(encoding="utf-8"), path


def test_the_example_runs_through_simulate(examples_on_path):
    r = apfnav.simulate(load_scenario("deadlock-2d"), SPEC, overrides={"clearance": 3.0})
    assert r.outcome == "arrived" and r.controller == SPEC
    assert set(r.trajectory.mode.tolist()) == {"track", "slide"}
    assert r.metrics["escapes"] is None


@pytest.mark.parametrize("scenario", ["deadlock-2d", "vertical-3d"])
def test_the_example_keeps_the_contract(examples_on_path, scenario):
    from apfnav.control.registry import check_controller

    check_controller(SPEC, load_scenario(scenario))


TINY = """\
name = "tiny-slide"
seeds = [0]

[[scenarios]]
generator = "random_circles"
count = 1
seed = 7
distance = 10.0
max_duration = 20.0

[[controllers]]
name = "potential"

[[controllers]]
entry = "my_controller:slide"
params = { clearance = 1.5 }
"""


def test_the_example_runs_through_a_suite_batch_and_report(examples_on_path, tmp_path):
    from apfnav.experiments.batch import ResultStore, run_batch
    from apfnav.experiments.batch.report import write_report
    from apfnav.experiments.suites import load_suite

    suite_file = tmp_path / "tiny.toml"
    suite_file.write_text(TINY)
    db = tmp_path / "r.sqlite"
    summary = run_batch(load_suite(suite_file), db, workers=0, progress=False)
    assert summary.completed == 2 and summary.failed == 0
    again = run_batch(load_suite(suite_file), db, workers=0, progress=False)
    assert again.skipped == 2 and again.completed == 0  # resumes
    with ResultStore(db, create=False) as store:
        mine = [r for r in store.rows() if r["controller"] == SPEC]
    assert len(mine) == 1 and mine[0]["label"] == "slide"
    assert '"clearance":1.5' in mine[0]["config_json"]
    report = write_report(db, tmp_path / "report", figures=False, exports=False)
    assert {s.label for s in report.stats} == {"potential", "slide"}
    assert SPEC in report.markdown  # the provenance table names the entry


def test_the_pages_suite_file_loads(examples_on_path):
    from apfnav.experiments.suites import load_suite

    suite = load_suite(EXAMPLES / "clutter-slide.toml")
    labels = [c.display for c in suite.spec.controllers]
    assert labels == ["potential", "plain", "slide", "slide-wide"]
    assert suite.planned_runs() == 160
