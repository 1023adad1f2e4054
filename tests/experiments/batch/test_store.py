"""The SQLite results store: schema, unique key, errors table, WAL, bad files."""

from __future__ import annotations

import sqlite3
from types import SimpleNamespace

import pytest

from apfnav.experiments.batch.store import RUN_COLUMNS, ResultStore, StoreError
from apfnav.sim.metrics import METRIC_KEYS

METRICS = {
    "success": True,
    "collided": False,
    "time_s": 12.5,
    "path_length_m": 13.0,
    "energy_index": 2.0,
    "min_clearance_m": 0.7,
    "escapes": None,
}


def spec(seed: int = 0, controller: str = "plain", scenario: str = "s1", suite: str = "t"):
    return SimpleNamespace(
        suite=suite,
        scenario=SimpleNamespace(name=scenario, dimension=2),
        scenario_name=scenario,
        scenario_hash=f"h-{scenario}",
        controller=controller,
        label=controller,
        config_hash=f"c-{controller}",
        overrides_table={"w_o": 0.02} if controller == "plain" else {},
        seed=seed,
        straight_m=10.0,
        config_json='{"w_o":0.02}',
        backend="numpy",
        apfnav_version="0.0.test",
        key=(suite, f"h-{scenario}", controller, f"c-{controller}", seed),
    )


def test_schema_columns_and_unique_key(tmp_path):
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as store:
        cols = store.columns()
        assert cols[0] == "id"
        assert tuple(cols[1:]) == RUN_COLUMNS
        for key in METRIC_KEYS:
            assert key in cols
        for key in (
            "suite",
            "scenario_hash",
            "controller",
            "config_hash",
            "seed",
            "outcome",
            "config_json",
            "backend",
            "apfnav_version",
            "wall_s",
            "straight_m",
        ):
            assert key in cols
        assert store.add_run(spec(0), "arrived", METRICS, 0.1)
        assert not store.add_run(spec(0), "arrived", METRICS, 0.2)  # same key: ignored
        assert store.add_run(spec(1), "arrived", METRICS, 0.1)
        assert store.count() == 2
        assert store.done_keys("t") == {spec(0).key, spec(1).key}
        assert store.done_keys("other") == set()
        row = store.rows()[0]
        assert row["success"] == 1 and row["collided"] == 0 and row["escapes"] is None
        assert row["overrides"] == '{"w_o": 0.02}'
        assert row["config_json"] == '{"w_o":0.02}' and row["backend"] == "numpy"
        assert row["apfnav_version"] == "0.0.test"  # the version the run is keyed by
        assert store.integrity_check() == "ok"
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    with pytest.raises(sqlite3.IntegrityError):
        con.execute(
            "INSERT INTO runs (suite, scenario, scenario_hash, controller, label, config_hash, "
            "overrides, seed, outcome, straight_m, dimension, config_json, backend, "
            "apfnav_version, wall_s, created_at) "
            "SELECT suite, scenario, scenario_hash, controller, label, config_hash, overrides, "
            "seed, outcome, straight_m, dimension, config_json, backend, apfnav_version, "
            "wall_s, created_at FROM runs LIMIT 1"
        )
    con.close()


def test_errors_table_and_retry(tmp_path):
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.add_error(spec(2), "ValueError: boom", "Traceback ...")
        store.add_error(spec(2), "ValueError: boom again", "Traceback ...")
        errs = store.errors()
        assert len(errs) == 1 and errs[0]["message"] == "ValueError: boom again"
        assert errs[0]["backend"] == "numpy" and errs[0]["apfnav_version"] == "0.0.test"
        assert store.count() == 0
        assert store.suites() == ["t"]
        store.add_run(spec(2), "arrived", METRICS, 0.1)  # the retry succeeded
        assert store.errors() == []
        assert store.count() == 1


def test_reopen_keeps_rows(tmp_path):
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as store:
        store.add_run(spec(0), "arrived", METRICS, 0.1)
    with ResultStore(path, create=False) as store:
        assert store.count() == 1


def test_bad_files(tmp_path):
    with pytest.raises(StoreError, match="not found"):
        ResultStore(tmp_path / "missing.sqlite", create=False)
    junk = tmp_path / "junk.sqlite"
    junk.write_text("this is not a database, just text " * 50)
    with pytest.raises(StoreError, match="not an apfnav results file"):
        ResultStore(junk)
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE something (x)")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match="no 'runs' table"):
        ResultStore(other)
    with pytest.raises(StoreError, match="directory"):
        ResultStore(tmp_path)


# The ``runs`` table of a results file written by apfnav 0.1.0 (schema 1: runs keyed by
# the suite's overrides only).
_SCHEMA_1 = """
CREATE TABLE runs (
    id INTEGER PRIMARY KEY, suite TEXT NOT NULL, scenario TEXT NOT NULL,
    scenario_hash TEXT NOT NULL, controller TEXT NOT NULL, label TEXT NOT NULL,
    config_hash TEXT NOT NULL, overrides TEXT NOT NULL, seed INTEGER NOT NULL,
    "success" INTEGER, outcome TEXT NOT NULL, straight_m REAL NOT NULL,
    dimension INTEGER NOT NULL, version TEXT NOT NULL, wall_s REAL NOT NULL,
    created_at TEXT NOT NULL,
    UNIQUE (suite, scenario_hash, controller, config_hash, seed)
);
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT);
INSERT INTO meta VALUES ('schema_version', '1');
INSERT INTO runs (suite, scenario, scenario_hash, controller, label, config_hash, overrides,
    seed, success, outcome, straight_m, dimension, version, wall_s, created_at)
    VALUES ('paper', 'deadlock-2d', 'h', 'potential', 'potential', 'c', '{}', 0, 1,
            'arrived', 10.0, 2, '0.1.0', 0.5, '2026-01-01T00:00:00+00:00');
"""


def _old_file(path):
    con = sqlite3.connect(path)
    con.executescript(_SCHEMA_1)
    con.close()
    return path


@pytest.mark.parametrize("create", [True, False])
def test_a_file_of_the_older_schema_is_refused_with_what_to_do(tmp_path, create):
    from apfnav.errors import ApfnavError

    path = _old_file(tmp_path / "old.sqlite")
    with pytest.raises(ApfnavError) as info:
        ResultStore(path, create=create)
    text = str(info.value)
    assert isinstance(info.value, StoreError)
    assert str(path) in text and "older apfnav (0.1.0)" in text and "schema 1" in text
    assert "--db" in text  # how to proceed
    con = sqlite3.connect(path)  # untouched: no column added, nothing written
    assert con.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 1
    assert "config_json" not in {r[1] for r in con.execute("PRAGMA table_info(runs)")}
    con.close()


def test_a_file_of_a_newer_schema_is_refused(tmp_path):
    path = tmp_path / "new.sqlite"
    with ResultStore(path):
        pass
    con = sqlite3.connect(path)
    with con:
        con.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    con.close()
    with pytest.raises(StoreError, match="newer apfnav"):
        ResultStore(path)


def test_collision_cause_columns_and_a_file_from_before_them(tmp_path):
    path = tmp_path / "r.sqlite"
    hit = {**METRICS, "success": False, "collided": True, "time_s": None,
           "hit_seen": 1, "hit_first_seen_m": 29.5, "hit_first_seen_s": 19.0}
    never = {**hit, "hit_seen": 0, "hit_first_seen_m": None, "hit_first_seen_s": None}
    with ResultStore(path) as store:
        types = {r[1]: r[2] for r in store._conn.execute("PRAGMA table_info(runs)")}
        assert types["hit_seen"] == "INTEGER"
        assert types["hit_first_seen_m"] == types["hit_first_seen_s"] == "REAL"
        store.add_run(spec(0), "collided", hit, 0.1)
        store.add_run(spec(1), "collided", never, 0.1)
        store.add_run(spec(2), "arrived", METRICS, 0.1)  # a dict without the keys: NULL
        got = [(r["hit_seen"], r["hit_first_seen_m"], r["hit_first_seen_s"])
               for r in store.rows()]
    assert got == [(1, 29.5, 19.0), (0, None, None), (None, None, None)]
    # a schema-2 file written before the metrics existed: the columns are added, NULL
    old = tmp_path / "old2.sqlite"
    with ResultStore(old) as store:
        store.add_run(spec(0), "collided", hit, 0.1)
    con = sqlite3.connect(old)
    with con:
        for key in ("hit_seen", "hit_first_seen_m", "hit_first_seen_s"):
            con.execute(f'ALTER TABLE runs DROP COLUMN "{key}"')
    con.close()
    with ResultStore(old, create=False) as store:
        row = store.rows()[0]
        assert row["collided"] == 1 and row["hit_seen"] is None
        assert set(RUN_COLUMNS) <= set(store.columns())
