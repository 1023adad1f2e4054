"""Fault variants in a batch: the shipped faults-3d suite, and the report's section pairing
each fault with the fault-free variant (same world and seed)."""

from __future__ import annotations

import json

from apfnav.experiments.batch import run_batch
from apfnav.experiments.batch.report import (
    FAULTS_ENTRY,
    fault_pairs,
    fault_table,
    write_report,
)
from apfnav.experiments.suites import load_suite, parse_suite
from apfnav.sim.navigation import FAULT_KEYS


def row(label, world, outcome, params, controller=FAULTS_ENTRY, seed=0, **extra):
    return {"suite": "s", "label": label, "controller": controller,
            "overrides": json.dumps(params), "scenario": f"w{world}",
            "scenario_hash": f"h{world}", "seed": seed, "success": outcome == "arrived",
            "collided": outcome == "collided", "outcome": outcome, **extra}


def test_pairs_hand_counted():
    ref = {"controller": "potential"}
    bad = {"controller": "potential", "dropout": 0.5}
    rows = [
        *(row("ok", w, o, ref) for w, o in enumerate(["arrived", "arrived", "collided",
                                                      "timeout"])),
        row("drop", 0, "collided", bad, hit_seen=0),
        row("drop", 1, "arrived", bad),
        row("drop", 2, "arrived", bad),
        row("drop", 3, "timeout", bad),
        row("drop", 9, "collided", bad),  # no fault-free run on that world: not paired
        row("potential", 0, "arrived", {}, controller="potential"),  # not a variant
        # a variant of another inner controller, with no fault-free variant: left out
        row("plain-drop", 0, "collided", {"controller": "plain", "dropout": 0.5}),
    ]
    [s] = fault_pairs(rows)
    assert (s.label, s.reference, s.controller, s.pairs) == ("drop", "ok", "potential", 4)
    assert (s.success_ref, s.success, s.collision_ref, s.collision) == (0.5, 0.5, 0.25, 0.25)
    assert (s.lost, s.gained, s.new_collisions, s.cleared) == (1, 1, 1, 1)
    assert s.new_collision_worlds == (("w0", 0, "part hit never seen"),)
    assert s.faults == "dropout = 0.5" and s.success_delta_pts == 0.0
    table = fault_table([s])
    assert "| s | potential | drop | dropout = 0.5 | 4 | 50.0 % → 50.0 % | +0.0 |" in table
    assert "- s / drop: w0 (seed 0: part hit never seen)" in table
    assert fault_table([]) == "" and fault_pairs(rows[5:6]) == []


TINY_FAULTS = """\
name = "tiny-faults"
seeds = [0]

[[scenarios]]
generator = "random_circles"
count = 3
seed = 5
distance = 12.0
max_duration = 30.0

[[controllers]]
entry = "apfnav.sim.navigation:with_faults"
label = "fault-free"

[[controllers]]
entry = "apfnav.sim.navigation:with_faults"
label = "blind"
params = { dead_beams = [RAYS] }

[[controllers]]
entry = "apfnav.sim.navigation:with_faults"
label = "drift"
params = { drift = 0.01 }
"""


def test_a_fault_suite_runs_and_the_report_pairs_it(tmp_path):
    rays = ", ".join(str(k) for k in range(72))  # every ray of the 2D omni sensor dead
    suite = parse_suite(TINY_FAULTS.replace("RAYS", rays), "tiny-faults.toml")
    db = tmp_path / "r.sqlite"
    summary = run_batch(suite, db, workers=0, progress=False)
    assert summary.failed == 0
    report = write_report(db, tmp_path / "out", figures=False, exports=False)
    md = report.markdown
    assert "## Paired against the fault-free variant" in md
    blind = [line for line in md.splitlines() if line.startswith("| tiny-faults | potential "
                                                                 "| blind |")]
    assert len(blind) == 1 and "| 3 |" in blind[0]  # three worlds paired
    assert "| drift | drift = 0.01 | 3 |" in md
    [b] = [s for s in fault_pairs(report_rows(db)) if s.label == "blind"]
    assert b.collision == 1.0 or b.success < b.success_ref  # blind: it hits something


def report_rows(db):
    from apfnav.experiments.batch import ResultStore

    with ResultStore(db, create=False) as store:
        return store.rows()


def test_the_shipped_suite():
    suite = load_suite("faults-3d")
    spec = suite.spec
    assert suite.planned_runs() == 300 * 11  # 300 pairs per fault level
    labels = [c.display for c in spec.controllers]
    assert labels[0] == "fault-free" and len(set(labels)) == 11
    assert all(c.entry == FAULTS_ENTRY for c in spec.controllers)
    free = [c for c in spec.controllers if not any(k in c.params for k in FAULT_KEYS)]
    assert [c.display for c in free] == ["fault-free"]
    faults = {k: sorted({json.dumps(c.params[k]) for c in spec.controllers if k in c.params})
              for k in FAULT_KEYS}
    assert faults["noise_std"] == ["0.5", "2.0"] and faults["dropout"] == ["0.3", "0.5"]
    assert faults["false_rate"] == ["0.01"] and faults["drift"] == ["0.001", "0.01"]
    assert faults["dead_beams"] == ["[0]", "[1]", "[2]"]
    # the worlds are forest-3d-beams' generator blocks, extended to 150 worlds each
    beams = load_suite("forest-3d-beams").spec
    for a, b in zip(spec.scenarios, beams.scenarios, strict=True):
        assert (a.generator, a.seed, a.params) == (b.generator, b.seed, b.params)
        assert a.count == 150


def test_the_shipped_2d_suite_pairs_the_clutter_worlds_with_each_fault():
    suite = load_suite("faults-2d")
    spec = suite.spec
    assert suite.planned_runs() == 200 * 8
    labels = [c.display for c in spec.controllers]
    assert labels[0] == "fault-free" and len(set(labels)) == 8
    assert not any("dead_beams" in c.params for c in spec.controllers)
    clutter = load_suite("clutter-2d").spec
    for a, b in zip(spec.scenarios, clutter.scenarios, strict=True):
        assert (a.generator, a.seed, a.count) == (b.generator, b.seed, b.count)
