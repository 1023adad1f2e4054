"""Report numbers on a hand-built results file; Wilson interval; exported files."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from apfnav.experiments.batch.report import (
    ReportError,
    collision_summary,
    collision_table,
    markdown_table,
    median_of_ratios,
    ratio_of_totals,
    summarize,
    wilson_interval,
    write_report,
)
from apfnav.experiments.batch.store import ResultStore, StoreError


def test_wilson_interval_known_values():
    # Wilson score interval, 95 %: 8 of 10 -> [0.4902, 0.9433]; 0 of 10 -> [0, 0.2775]
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert lo == pytest.approx(0.7225, abs=1e-4) and hi == 1.0
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_paired_ratios_hand_computed():
    # per-pair ratios 1.5, 1.25, 0.25 -> median 1.25; totals (3 + 5 + 1) / (2 + 4 + 4) = 0.9
    pairs = [(3.0, 2.0), (5.0, 4.0), (1.0, 4.0)]
    assert median_of_ratios(pairs) == 1.25
    assert ratio_of_totals(pairs) == pytest.approx(0.9)
    # an unknown value drops its pair from both; a reference value of 0 drops the pair
    # from the median only (it adds 2 to the controller's total, 0 to the reference's)
    more = pairs + [(None, 7.0), (7.0, None), (2.0, 0.0)]
    assert median_of_ratios(more) == 1.25
    assert ratio_of_totals(more) == pytest.approx(11 / 10)
    assert math.isnan(median_of_ratios([])) and math.isnan(ratio_of_totals([]))
    assert math.isnan(ratio_of_totals([(1.0, 0.0)])) and math.isnan(median_of_ratios([(1.0, 0.0)]))


def test_near_zero_reference_energy_blows_up_the_median_not_the_totals():
    # two pairs; in the second the reference barely moved (energy 0.001): ratios 0.5 and
    # 2000, so the median is about 1000 while the totals give 4 / 4.001
    pairs = [(2.0, 4.0), (2.0, 0.001)]
    assert median_of_ratios(pairs) == pytest.approx((0.5 + 2000.0) / 2)
    assert ratio_of_totals(pairs) == pytest.approx(4.0 / 4.001)
    # the same through summarize: a reference with a near-zero energy on most worlds
    rows = [
        _row("seq", f"w{i}", success=True, time_s=100.0, energy=5.0 if i == 0 else 0.001)
        for i in range(3)
    ] + [_row("pot", f"w{i}", success=True, time_s=110.0, energy=2.0) for i in range(3)]
    pot = _by_label(summarize(rows, reference="seq"))["pot"]
    assert pot.pairs == 3
    assert pot.energy_ratio_median == pytest.approx(2000.0)
    assert pot.energy_ratio_total == pytest.approx(6.0 / 5.002)
    assert (pot.time_ratio_total, pot.time_ratio_median) == pytest.approx((1.1, 1.1))


def test_pairs_need_both_runs_successful():
    rows = [
        _row("ref", "w0", success=True, time_s=10.0, energy=1.0),
        _row("ref", "w1", success=False, time_s=None, energy=1.0),
        _row("ref", "w2", success=True, time_s=10.0, energy=1.0),
        _row("c", "w0", success=True, time_s=20.0, energy=3.0),
        _row("c", "w1", success=True, time_s=50.0, energy=9.0),  # reference failed
        _row("c", "w2", success=False, time_s=None, energy=9.0),  # this one failed
        _row("c", "w3", success=True, time_s=50.0, energy=9.0),  # no reference run
    ]
    c = _by_label(summarize(rows, reference="ref"))["c"]
    assert c.pairs == 1
    assert (c.time_ratio_total, c.energy_ratio_total) == (2.0, 3.0)
    assert (c.time_ratio_median, c.energy_ratio_median) == (2.0, 3.0)


def _row(label, scenario, *, success, time_s, energy, suite="s", seed=0):
    """A stored-run row with the columns summarize reads."""
    return {
        "suite": suite,
        "label": label,
        "controller": label,
        "scenario_hash": f"h-{scenario}",
        "seed": seed,
        "success": success,
        "collided": False,
        "outcome": "arrived" if success else "timeout",
        "time_s": time_s,
        "energy_index": energy,
        "path_length_m": 10.0,
        "straight_m": 10.0,
    }


def _spec(suite, scenario, controller, seed=0):
    return SimpleNamespace(
        suite=suite,
        scenario=SimpleNamespace(name=scenario, dimension=2),
        scenario_name=scenario,
        scenario_hash=f"h-{scenario}",
        controller=controller,
        label=controller,
        config_hash=f"c-{controller}",
        overrides_table={},
        seed=seed,
        straight_m=10.0,
        key=(suite, f"h-{scenario}", controller, f"c-{controller}", seed),
    )


def _m(success, collided=False, time_s=None, path=10.0, energy=1.0, escapes=None):
    return {
        "success": success,
        "collided": collided,
        "time_s": time_s,
        "path_length_m": path,
        "energy_index": energy,
        "min_clearance_m": 0.5,
        "escapes": escapes,
    }


@pytest.fixture()
def db(tmp_path):
    """Suite "s": plain succeeds on 8 of 10 worlds (time 20, energy 4, path 12), collides
    on w8 and times out on w9; potential succeeds on all 10 (time 10 + i, energy 2,
    path 11). Suite "t": one plain run. One error row."""
    path = tmp_path / "hand.sqlite"
    with ResultStore(path) as store:
        for i in range(10):
            w = f"w{i}"
            if i < 8:
                store.add_run(
                    _spec("s", w, "plain"),
                    "arrived",
                    _m(True, time_s=20.0, path=12.0, energy=4.0),
                    1.0,
                )
            elif i == 8:
                store.add_run(_spec("s", w, "plain"), "collided", _m(False, collided=True), 1.0)
            else:
                store.add_run(_spec("s", w, "plain"), "timeout", _m(False), 1.0)
            store.add_run(
                _spec("s", w, "potential"),
                "arrived",
                _m(True, time_s=10.0 + i, path=11.0, energy=2.0, escapes=1),
                1.0,
            )
        store.add_run(_spec("t", "w0", "plain"), "arrived", _m(True, time_s=5.0), 1.0)
        store.add_error(_spec("s", "w0", "sequential"), "RuntimeError: boom", "tb")
    return path


def _by_label(stats, suite="s"):
    return {s.label: s for s in stats if s.suite == suite}


def test_numbers(db):
    with ResultStore(db) as store:
        stats = summarize(store.rows())
    g = _by_label(stats)
    plain, pot = g["plain"], g["potential"]
    assert plain.runs == 10 and plain.successes == 8
    assert plain.success_rate == 0.8
    assert (plain.success_lo, plain.success_hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert plain.collision_rate == pytest.approx(0.1)
    assert plain.timeout_rate == pytest.approx(0.1)
    assert plain.time_median == 20.0 and plain.time_mean == 20.0
    assert plain.energy_mean == 4.0
    assert plain.path_ratio_mean == pytest.approx(1.2)
    assert plain.reference == "plain"  # no sequential in the suite
    assert pot.success_rate == 1.0 and pot.collision_rate == 0 and pot.timeout_rate == 0
    assert pot.time_median == pytest.approx(14.5) and pot.time_mean == pytest.approx(14.5)
    assert pot.energy_mean == 2.0 and pot.path_ratio_mean == pytest.approx(1.1)
    # paired with plain on w0..w7: time ratios (10 + i) / 20, energy ratio 2 / 4
    assert pot.pairs == 8
    assert pot.time_ratio_median == pytest.approx((13 / 20 + 14 / 20) / 2)
    assert pot.energy_ratio_median == pytest.approx(0.5)
    # ratio of totals over the same pairs: (10 + ... + 17) / (8 x 20), (8 x 2) / (8 x 4)
    assert pot.time_ratio_total == pytest.approx(108 / 160)
    assert pot.energy_ratio_total == pytest.approx(0.5)
    # the other suite is summarised on its own
    t = _by_label(stats, "t")["plain"]
    assert t.runs == 1 and t.time_median == 5.0


def test_reference_option(db):
    with ResultStore(db) as store:
        rows = store.rows()
    g = _by_label(summarize(rows, reference="potential"))
    assert g["plain"].reference == "potential"
    assert g["plain"].time_ratio_median == pytest.approx((20 / 13 + 20 / 14) / 2)
    assert g["plain"].energy_ratio_median == pytest.approx(2.0)
    assert g["plain"].time_ratio_total == pytest.approx(160 / 108)
    assert g["plain"].energy_ratio_total == pytest.approx(2.0)
    # suite "t" has no potential runs: no ratios there
    t = _by_label(summarize(rows, reference="potential"), "t")["plain"]
    assert t.reference is None and math.isnan(t.time_ratio_median)
    with pytest.raises(ReportError, match="no controller labelled 'nope'"):
        summarize(rows, reference="nope")


def test_markdown_table(db):
    with ResultStore(db) as store:
        table = markdown_table(summarize(store.rows()))
    lines = table.strip().splitlines()
    assert lines[0].startswith("| Suite | Controller | Runs | Success [95 % CI]")
    assert len(lines) == 2 + 3
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    plain = next(x for x in lines if x.startswith("| s | plain"))
    assert "80 % [49 %, 94 %]" in plain and "1 (ref)" in plain
    pot = next(x for x in lines if x.startswith("| s | potential"))
    # totals (time, energy), then medians (time, energy), then pairs
    assert "| 0.68 | 0.50 | 0.68 | 0.50 | 8 |" in pot and "14.5" in pot
    assert lines[0].endswith(
        "| Time / ref (totals) | Energy / ref (totals) "
        "| Time / ref (median) | Energy / ref (median) | Pairs |"
    )


def test_write_report_files(db, tmp_path):
    pa = pytest.importorskip("pyarrow")
    import csv

    import pyarrow.parquet as pq

    out = tmp_path / "rep"
    rep = write_report(db, out)
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(
        [
            "report.md",
            "runs.parquet",
            "runs.csv",
            "s-time.png",
            "s-energy.png",
            "s-success.png",
            "t-time.png",
            "t-energy.png",
            "t-success.png",
        ]
    )  # no temporary files left behind
    md = (out / "report.md").read_text()
    assert rep.table in md and "1 run(s) raised an error" in md and "RuntimeError: boom" in md
    assert rep.errors == 1
    table = pq.read_table(out / "runs.parquet")
    assert table.num_rows == 21
    assert table.schema.field("success").type == pa.bool_()
    assert table.schema.field("time_s").type == pa.float64()
    with ResultStore(db) as store:
        assert table.column_names == store.columns()
    with open(out / "runs.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 21 and rows[0]["suite"] == "s"
    for name in ("s-time.png", "s-success.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # written again over the old files: still complete
    write_report(db, out, reference="potential")
    assert "potential" in (out / "report.md").read_text()


def test_box_plots_have_a_legend_for_the_mean_marker(db, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt

    closed = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig: (closed.append(fig), close(fig)))
    write_report(db, tmp_path / "rep", exports=False)
    titles = [f.axes[0].get_title() for f in closed]
    boxes = [f for f, t in zip(closed, titles, strict=True) if not t.endswith("success")]
    assert len(boxes) == 4  # time and energy, suites s and t
    for fig in boxes:
        legend = fig.axes[0].get_legend()
        assert [t.get_text() for t in legend.get_texts()] == ["median", "mean", "beyond 1.5 IQR"]


def test_report_errors(tmp_path):
    with pytest.raises(StoreError, match="not found"):
        write_report(tmp_path / "none.sqlite", tmp_path / "o")
    ResultStore(tmp_path / "empty.sqlite").close()
    with pytest.raises(ReportError, match="no runs"):
        write_report(tmp_path / "empty.sqlite", tmp_path / "o")


def test_generic_report_carries_the_barn_section(tmp_path):
    import subprocess
    import sys

    db = tmp_path / "barn.sqlite"
    cmd = [sys.executable, "-m", "apfnav.cli.main"]
    p = subprocess.run(cmd + ["barn", "--worlds", "0", "--controllers", "plain", "--db",
                              str(db), "--workers", "0", "-q"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    p = subprocess.run(cmd + ["report", str(db), "--out", str(tmp_path / "rep")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "rep" / "report.md").read_text()
    assert "DWA (published)" in text and "Score" in text


def test_collision_table(tmp_path):
    path = tmp_path / "hits.sqlite"

    def hit(seen_m, seen_s):
        failure = None if seen_m is None else int(seen_m >= 24.0)
        return {**_m(False, collided=True), "hit_seen": 0 if seen_m is None else 1,
                "hit_first_seen_m": seen_m, "hit_first_seen_s": seen_s,
                "avoidance_distance_m": 24.0, "control_failure": failure}

    with ResultStore(path) as store:
        for i, (m, s) in enumerate([(30.0, 20.0), (10.0, 6.0), (20.0, 12.0), (None, None)]):
            store.add_run(_spec("s", f"w{i}", "plain"), "collided", hit(m, s), 1.0)
        store.add_run(_spec("s", "w4", "plain"), "collided", _m(False, collided=True), 1.0)
        store.add_run(_spec("s", "w5", "plain"), "arrived", _m(True, time_s=3.0), 1.0)
        store.add_run(_spec("s", "w0", "potential"), "arrived", _m(True, time_s=3.0), 1.0)
        store.add_run(_spec("t", "w0", "potential"), "collided", hit(None, None), 1.0)
        rows = store.rows()
    stats = {(c.suite, c.label): c for c in collision_summary(rows)}
    assert set(stats) == {("s", "plain"), ("t", "potential")}  # only groups with collisions
    p = stats["s", "plain"]
    assert (p.collisions, p.seen, p.never_seen, p.not_measured) == (5, 3, 1, 1)
    assert p.seen_m_median == 20.0 and (p.seen_m_min, p.seen_m_max) == (10.0, 30.0)
    assert p.seen_s_median == 12.0
    assert p.control_failures == 1 and p.avoidance_m == 24.0  # only the one seen at 30 m
    t = stats["t", "potential"]
    assert (t.collisions, t.seen, t.never_seen) == (1, 0, 1) and math.isnan(t.seen_m_median)
    table = collision_table(collision_summary(rows))
    lines = table.strip().splitlines()
    assert lines[0].startswith("| Suite | Controller | Collisions | Control failures | Seen "
                               "| Never seen")
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    assert "| s | plain | 5 | 1 | 3 | 1 | 1 | 24.0 | 20.0 | 10.0–30.0 | 12.0 |" in lines
    assert "| t | potential | 1 | 0 | 0 | 1 | 0 | 24.0 | — | — | — |" in lines
    assert collision_table([]) == ""
    md = write_report(path, tmp_path / "rep", figures=False, exports=False).markdown
    assert "## Collisions by first detection of the part hit" in md and table in md


def test_report_rows_never_pool_variants_or_dimensions():
    from apfnav.experiments.batch.report import by_variant

    def row(scenario, dim, suite="transfer"):
        return {"suite": suite, "scenario": scenario, "dimension": dim}

    rows = [row("sphere_forest-auv-beams30-1000001", 3), row("wall_3d-prestero-fls30-3000002", 3),
            row("sphere_forest-auv-beams30-1000002", 3)]
    assert [r["suite"] for r in by_variant(rows)] == [
        "transfer [auv-beams30, 3D]", "transfer [prestero-fls30, 3D]",
        "transfer [auv-beams30, 3D]"]
    mixed = [row("u_trap_2d-1", 2, "traps"), row("u_trap_3d-4", 3, "traps")]
    assert [r["suite"] for r in by_variant(mixed)] == ["traps [2D]", "traps [3D]"]
    one = [row("sphere_forest-1", 3, "f"), row("pillar_field-2", 3, "f"), row("barn-000", 3, "f")]
    assert [r["suite"] for r in by_variant(one)] == ["f", "f", "f"]  # one group: as is
    assert rows[0]["suite"] == "transfer"  # copies
