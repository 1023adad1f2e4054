"""The reproduce job: every file written, verdicts consistent with the numbers.

The controller's numbers are being tuned, so nothing here asserts a metric value or a
verdict; the tests check that results.md says what results.csv implies.
"""

from __future__ import annotations

import csv
import re

import pytest

from apfnav.experiments.reproduce import (
    FIGURES,
    ROW_KEYS,
    RUNS,
    Claim,
    results_markdown,
    results_table_markdown,
    verdicts,
)
from apfnav.plots.reproduce import reproduce


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    (out / "unrelated.txt").write_text("keep me")
    (out / "results.csv").write_text("old results\n")
    calls = []
    report = reproduce(out, lambda done, total, label: calls.append((done, total, label)),
                       dpi=50)
    return out, report, calls


def csv_rows(out):
    with (out / "results.csv").open() as fh:
        return list(csv.DictReader(fh))


def paragraph(md: str, key: str) -> str:
    m = re.search(rf"^\*\*\({key}\) .*$", md, flags=re.MULTILINE)
    assert m, f"no verdict paragraph ({key})"
    return m.group(0)


def test_every_file_is_written(job):
    out, report, _ = job
    names = [*FIGURES.values(), "results.csv", "results.md"]
    for name in names:
        p = out / name
        assert p.stat().st_size > 0, name
        if name.endswith(".png"):
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in report.files) == sorted(names)
    assert (out / "unrelated.txt").read_text() == "keep me"
    assert not [p for p in out.iterdir() if p.name.endswith(".part") or p.name[0] == "."]


def test_progress_is_reported(job):
    _, _, calls = job
    assert calls[0][0] == 0
    assert calls[-1][0] == calls[-1][1]
    dones = [c[0] for c in calls]
    assert dones == sorted(dones)
    assert all(isinstance(c[2], str) and c[2] for c in calls)


def test_results_csv_has_one_row_per_run(job):
    out, report, _ = job
    rows = csv_rows(out)
    assert [(r["scenario"], r["controller"]) for r in rows] == list(RUNS)
    assert list(rows[0]) == list(ROW_KEYS)
    for r in rows:
        assert r["success"] in ("True", "False")
        assert r["outcome"] in ("arrived", "collided", "timeout")
        assert (r["time_s"] != "") == (r["success"] == "True")
        float(r["energy_index"])
        float(r["path_length_m"])
    assert len(report.rows) == len(RUNS)


def _expected(rows):
    idx = {(r["scenario"], r["controller"]): r for r in rows}

    def ok(sc, c):
        return idx[(sc, c)]["success"] == "True"

    a = (ok("deadlock-2d", "potential") and not ok("deadlock-2d", "plain")
         and idx[("deadlock-2d", "plain")]["collided"] == "False")

    def better(metric):
        for sc in ("vertical-3d", "horizontal-3d"):
            if not (ok(sc, "potential") and ok(sc, "sequential")):
                return False
            if not float(idx[(sc, "potential")][metric]) < float(idx[(sc, "sequential")][metric]):
                return False
        return True

    return {"a": a, "b": better("time_s"), "c": better("energy_index")}, idx


def test_verdicts_match_results_csv(job):
    out, report, _ = job
    md = (out / "results.md").read_text()
    expected, idx = _expected(csv_rows(out))
    for key, want in expected.items():
        text = paragraph(md, key)
        verdict = "reproduced" if want else "NOT reproduced"
        assert f": {verdict}.**" in text, (key, text)
    assert [c.reproduced for c in report.claims] == [expected[k] for k in "abc"]
    # the numbers behind each verdict are quoted
    pot = idx[("deadlock-2d", "potential")]
    if pot["success"] == "True":
        assert f"{float(pot['time_s']):.1f} s" in paragraph(md, "a")
    for sc in ("vertical-3d", "horizontal-3d"):
        p, s = idx[(sc, "potential")], idx[(sc, "sequential")]
        if p["success"] == "True" and s["success"] == "True":
            assert f"{float(p['time_s']):.1f} s" in paragraph(md, "b")
            assert f"{float(s['time_s']):.1f} s" in paragraph(md, "b")
            assert f"{float(p['energy_index']):.2f}" in paragraph(md, "c")
            assert f"{float(s['energy_index']):.2f}" in paragraph(md, "c")
        else:
            assert f"`{sc}`" in paragraph(md, "b") and "no arrival time" in paragraph(md, "b")


def test_results_md_links_every_figure_and_has_the_table(job):
    out, _, _ = job
    md = (out / "results.md").read_text()
    for name in FIGURES.values():
        assert f"]({name})" in md
    assert "| scenario | controller | outcome |" in md
    assert md.count("\n| deadlock-2d |") == 2


def test_existing_results_are_replaced_others_kept(job):
    out, _, _ = job
    assert (out / "results.csv").read_text().startswith("scenario,controller,")
    assert (out / "unrelated.txt").read_text() == "keep me"


# --------------------------------------------------------------------------- verdict logic


def row(scenario, controller, outcome, time_s=None, energy=1.0, **kw):
    r = {"scenario": scenario, "controller": controller, "seed": 0, "outcome": outcome,
         "success": outcome == "arrived", "collided": outcome == "collided",
         "time_s": time_s, "path_length_m": 50.0, "energy_index": energy,
         "min_clearance_m": 1.0, "escapes": 1 if controller == "potential" else None,
         "end_time_s": time_s or 200.0, "final_distance_m": 0.5 if time_s else 20.0}
    r.update(kw)
    return r


GOOD = [
    row("deadlock-2d", "plain", "timeout"),
    row("deadlock-2d", "potential", "arrived", 50.0),
    row("vertical-3d", "sequential", "arrived", 150.0, 5.0),
    row("vertical-3d", "potential", "arrived", 140.0, 4.0),
    row("horizontal-3d", "sequential", "arrived", 170.0, 6.0),
    row("horizontal-3d", "potential", "arrived", 145.0, 3.0),
]


def test_verdict_logic_all_reproduced():
    a, b, c = verdicts(GOOD)
    assert all(isinstance(x, Claim) for x in (a, b, c))
    assert (a.reproduced, b.reproduced, c.reproduced) == (True, True, True)
    assert "140.0 s" in b.text and "150.0 s" in b.text and "-6.7 %" in b.text
    assert "3.00" in c.text and "6.00" in c.text and "-50.0 %" in c.text
    md = results_markdown(GOOD, (a, b, c))
    assert "3 of 3 claims reproduced" in md


@pytest.mark.parametrize("change, claim", [
    ({("deadlock-2d", "plain"): row("deadlock-2d", "plain", "arrived", 60.0)}, "a"),
    ({("deadlock-2d", "plain"): row("deadlock-2d", "plain", "collided")}, "a"),
    ({("deadlock-2d", "potential"): row("deadlock-2d", "potential", "timeout")}, "a"),
    ({("vertical-3d", "potential"): row("vertical-3d", "potential", "arrived", 160.0, 4.0)},
     "b"),
    ({("horizontal-3d", "potential"): row("horizontal-3d", "potential", "collided")}, "b"),
    ({("vertical-3d", "potential"): row("vertical-3d", "potential", "arrived", 140.0, 9.0)},
     "c"),
    ({("horizontal-3d", "sequential"): row("horizontal-3d", "sequential", "timeout")}, "c"),
])
def test_verdict_logic_not_reproduced(change, claim):
    rows = [change.get((r["scenario"], r["controller"]), r) for r in GOOD]
    claims = {c.key: c for c in verdicts(rows)}
    assert not claims[claim].reproduced
    assert claims[claim].verdict == "NOT reproduced"
    assert "NOT reproduced" in results_markdown(rows, list(claims.values()))


def test_verdicts_accept_csv_strings():
    as_csv = [{k: ("" if v is None else str(v)) for k, v in r.items()} for r in GOOD]
    assert [c.reproduced for c in verdicts(as_csv)] == [True, True, True]


def test_missing_runs_are_not_reproduced():
    assert not any(c.reproduced for c in verdicts([]))


def test_table_markdown():
    md = results_table_markdown(GOOD)
    assert md.count("\n") == len(GOOD) + 2
    assert "| deadlock-2d | plain | timeout | n/a |" in md
