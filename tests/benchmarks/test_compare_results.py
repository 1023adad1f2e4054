"""benchmarks/compare_results.py: matching runs of two results files and its exit status."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "compare_results.py"

# The ``runs`` table of apfnav's results store (batch/store.py, schema version 1).
_RUNS_SQL = """
CREATE TABLE runs (
    id INTEGER PRIMARY KEY,
    suite TEXT NOT NULL, scenario TEXT NOT NULL, scenario_hash TEXT NOT NULL,
    controller TEXT NOT NULL, label TEXT NOT NULL, config_hash TEXT NOT NULL,
    overrides TEXT NOT NULL, seed INTEGER NOT NULL,
    "success" INTEGER, "collided" INTEGER, "time_s" REAL, "path_length_m" REAL,
    "energy_index" REAL, "min_clearance_m" REAL, "escapes" INTEGER,
    outcome TEXT NOT NULL, straight_m REAL NOT NULL, dimension INTEGER NOT NULL,
    version TEXT NOT NULL, wall_s REAL NOT NULL, created_at TEXT NOT NULL,
    UNIQUE (suite, scenario_hash, controller, config_hash, seed)
)
"""

# (suite, scenario, label, seed, outcome, success, collided, time_s, energy_index)
ROWS = [
    ("s1", "w-000", "potential", 0, "success", 1, 0, 41.25, 3.5),
    ("s1", "w-000", "plain", 0, "collision", 0, 1, None, 1.75),
    ("s1", "w-001", "potential", 0, "success", 1, 0, 40.0, 2.0),
    ("s2", "x-000", "potential", 3, "timeout", 0, 0, None, 9.0),
]


def _load():
    spec = importlib.util.spec_from_file_location("compare_results", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["compare_results"] = mod  # dataclasses look the module up
    spec.loader.exec_module(mod)
    return mod


cr = _load()


def _make(path: Path, rows, hash_prefix: str = "h") -> Path:
    conn = sqlite3.connect(path)
    with conn:
        conn.execute(_RUNS_SQL)
        for i, (suite, scen, label, seed, outcome, succ, coll, t, e) in enumerate(rows):
            conn.execute(
                "INSERT INTO runs (suite, scenario, scenario_hash, controller, label, "
                "config_hash, overrides, seed, success, collided, time_s, path_length_m, "
                "energy_index, min_clearance_m, escapes, outcome, straight_m, dimension, "
                "version, wall_s, created_at) "
                "VALUES (?, ?, ?, ?, ?, ?, '{}', ?, ?, ?, ?, 10.0, ?, 0.5, 0, ?, 9.0, 2, "
                "'0.1.0', 0.1, '2026-01-01T00:00:00+00:00')",
                (suite, scen, f"{hash_prefix}s{i}", label, label, f"{hash_prefix}c{i}", seed,
                 succ, coll, t, e, outcome),
            )
    conn.close()
    return path


def _run(before: Path, after: Path, *args: str) -> tuple[int, str]:
    """The script's main() on two files: (exit status, report)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = cr.main([str(before), str(after), *args])
    return status, buf.getvalue()


def test_same_file_is_same(tmp_path):
    a = _make(tmp_path / "a.sqlite", ROWS)
    status, text = _run(a, a, "--strict")
    assert status == 0
    assert "RESULT: SAME" in text
    assert "Differing runs" not in text
    assert "| s1 " in text and "| s2 " in text


def test_hashes_are_not_used_for_matching(tmp_path):
    a = _make(tmp_path / "a.sqlite", ROWS, hash_prefix="old")
    b = _make(tmp_path / "b.sqlite", list(reversed(ROWS)), hash_prefix="new")
    status, text = _run(a, b, "--strict")
    assert status == 0, text
    assert "only" in text and "Runs in one file only" not in text


def test_metric_difference_reported_fatal_only_with_strict(tmp_path):
    a = _make(tmp_path / "a.sqlite", ROWS)
    rows = list(ROWS)
    rows[2] = (*rows[2][:8], 2.0 * (1 + 1e-6))  # energy index off by 1e-6 relative
    b = _make(tmp_path / "b.sqlite", rows)
    status, text = _run(a, b)
    assert status == 0
    assert "Differing runs (1)" in text
    assert "w-001" in text and "energy_index=2.000002" in text
    assert "1 run(s) differ" in text
    status, _ = _run(a, b, "--strict")
    assert status == 1
    status, _ = _run(a, b, "--strict", "--rtol", "1e-5")
    assert status == 0


def test_outcome_change_changes_counts_and_fails(tmp_path):
    a = _make(tmp_path / "a.sqlite", ROWS)
    rows = list(ROWS)
    rows[0] = ("s1", "w-000", "potential", 0, "collision", 0, 1, None, 3.5)
    b = _make(tmp_path / "b.sqlite", rows)
    status, text = _run(a, b)
    assert status == 1
    assert "success or collision counts differ" in text
    line = next(ln for ln in text.splitlines() if "w-000" in ln and "potential" in ln)
    assert "success" in line and "collision" in line and "time_s=41.25" in line
    s1 = next(ln for ln in text.splitlines() if ln.startswith("| s1 "))
    assert "2/1" in s1 and "1/2" in s1  # success and collided, before/after


def test_missing_runs_fail(tmp_path):
    a = _make(tmp_path / "a.sqlite", ROWS)
    b = _make(tmp_path / "b.sqlite", ROWS[:-1])
    status, text = _run(a, b)
    assert status == 1
    assert "Runs in one file only (1)" in text
    assert "| before | s2" in text
    assert "runs missing from one file" in text


def test_rel_diff():
    assert cr.rel_diff(None, None) == 0.0
    assert cr.rel_diff(1.0, None) == float("inf")
    assert cr.rel_diff(0.0, 0.0) == 0.0
    assert cr.rel_diff(2.0, 1.0) == pytest.approx(0.5)


def test_command_line(tmp_path):
    a = _make(tmp_path / "a.sqlite", ROWS)
    b = _make(tmp_path / "b.sqlite", ROWS[:-1])
    run = [sys.executable, str(SCRIPT)]
    same = subprocess.run([*run, str(a), str(a)], capture_output=True, text=True)
    assert same.returncode == 0, same.stderr
    assert "RESULT: SAME" in same.stdout
    diff = subprocess.run([*run, str(a), str(b)], capture_output=True, text=True)
    assert diff.returncode == 1
    assert "RESULT: DIFFERENT" in diff.stdout
    bad = subprocess.run([*run, str(a), str(tmp_path / "nope.sqlite")],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert "file not found" in bad.stderr
    (tmp_path / "x.sqlite").write_bytes(b"not a database at all" * 10)
    bad = subprocess.run([*run, str(a), str(tmp_path / "x.sqlite")],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert "not an apfnav results file" in bad.stderr
