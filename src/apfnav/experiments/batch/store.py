"""The results store: one SQLite file (stdlib ``sqlite3``), one row per completed run.

Tables:

- ``runs``: ``suite``, ``scenario`` (name), ``scenario_hash``, ``controller``, ``label``
  (the controller's name in reports), ``config_hash``, ``overrides`` (JSON, as written in
  the suite), ``seed``, one column per metric named as in :data:`apfnav.sim.metrics.METRIC_KEYS`
  (booleans as 0/1, NULL where not applicable), ``outcome``, ``straight_m`` (the straight
  start–goal distance, m, for path-length ratios), ``dimension``, ``config_json`` (every
  parameter the controller used, after defaults and vehicle hints), ``backend``
  (``numba``: compiled kernels, or ``numpy``), ``apfnav_version``, ``wall_s``,
  ``created_at`` (UTC, ISO 8601); UNIQUE on ``(suite, scenario_hash, controller,
  config_hash, seed)``, where ``config_hash`` covers the resolved configuration, the
  backend and the version (:mod:`apfnav.experiments.suites.identity`): a run made with
  another default, backend or apfnav is another run.
- ``errors``: runs that raised, with the message and traceback (same key, UNIQUE); a
  run is retried by the next batch, and its error row removed once it succeeds.
- ``meta``: ``schema_version`` (:data:`SCHEMA_VERSION`). A file of another schema version
  is refused with a :class:`StoreError` saying what to do (schema 1, apfnav 0.1.0 before
  this change, keyed runs by their overrides only: its runs cannot be resumed).
  A schema-2 file made before a metric existed gets its column on opening (``ALTER
  TABLE``), NULL in the rows already stored: e.g. ``hit_seen`` is NULL ("not measured")
  in a collided run stored before the collision-cause metrics, 0 or 1 in one stored after.

The file is in WAL mode with ``synchronous = NORMAL``: each row is its own transaction,
committed by the parent process as its run completes, so a batch killed at any moment
(SIGKILL included) keeps every committed run and leaves a consistent file (an operating
system crash or power loss may lose the last few commits, never corrupt the file).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import sqlite3
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from apfnav.errors import ApfnavError
from apfnav.sim.metrics import METRIC_KEYS

__all__ = ["SCHEMA_VERSION", "ResultStore", "StoreError", "RUN_COLUMNS"]

SCHEMA_VERSION = 2
"""Version of the file layout: 2 keys runs by resolved configuration, backend and version
(1 by the suite's overrides only)."""

#: SQL type of each metric column (others: REAL).
_METRIC_SQL = {"success": "INTEGER", "collided": "INTEGER", "escapes": "INTEGER",
               "hit_seen": "INTEGER"}
_BOOL_METRICS = ("success", "collided")

_KEY = ("suite", "scenario_hash", "controller", "config_hash", "seed")

#: Columns of the ``runs`` table, in order (after the ``id`` primary key).
RUN_COLUMNS: tuple[str, ...] = (
    "suite",
    "scenario",
    "scenario_hash",
    "controller",
    "label",
    "config_hash",
    "overrides",
    "seed",
    *METRIC_KEYS,
    "outcome",
    "straight_m",
    "dimension",
    "config_json",
    "backend",
    "apfnav_version",
    "wall_s",
    "created_at",
)


class StoreError(ApfnavError, ValueError):
    """The file is not an apfnav results store (or cannot be opened)."""


def _metric_sql(key: str) -> str:
    return _METRIC_SQL.get(key, "REAL")


_RUNS_SQL = f"""
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    suite TEXT NOT NULL,
    scenario TEXT NOT NULL,
    scenario_hash TEXT NOT NULL,
    controller TEXT NOT NULL,
    label TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    overrides TEXT NOT NULL,
    seed INTEGER NOT NULL,
    {", ".join(f'"{k}" {_metric_sql(k)}' for k in METRIC_KEYS)},
    outcome TEXT NOT NULL,
    straight_m REAL NOT NULL,
    dimension INTEGER NOT NULL,
    config_json TEXT NOT NULL,
    backend TEXT NOT NULL,
    apfnav_version TEXT NOT NULL,
    wall_s REAL NOT NULL,
    created_at TEXT NOT NULL,
    UNIQUE (suite, scenario_hash, controller, config_hash, seed)
)
"""

_ERRORS_SQL = """
CREATE TABLE IF NOT EXISTS errors (
    id INTEGER PRIMARY KEY,
    suite TEXT NOT NULL,
    scenario TEXT NOT NULL,
    scenario_hash TEXT NOT NULL,
    controller TEXT NOT NULL,
    label TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    message TEXT NOT NULL,
    traceback TEXT NOT NULL,
    config_json TEXT NOT NULL,
    backend TEXT NOT NULL,
    apfnav_version TEXT NOT NULL,
    created_at TEXT NOT NULL,
    UNIQUE (suite, scenario_hash, controller, config_hash, seed)
)
"""


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _version() -> str:
    import apfnav

    return str(apfnav.__version__)


def _identity(spec: Any) -> dict[str, str]:
    """The ``config_json``, ``backend`` and ``apfnav_version`` columns of ``spec``'s row
    (the version defaults to this apfnav's)."""
    return {
        "config_json": str(getattr(spec, "config_json", "") or "{}"),
        "backend": str(getattr(spec, "backend", "") or ""),
        "apfnav_version": str(getattr(spec, "apfnav_version", "") or _version()),
    }


class ResultStore:
    """A results store file; use as a context manager or call :meth:`close`.

    Args:
        path: the SQLite file (created with its tables if missing, unless ``create`` is
            False).
        create: create a missing file; False raises :class:`StoreError` instead.
    """

    def __init__(self, path: str | os.PathLike[str], *, create: bool = True) -> None:
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise StoreError(f"{self.path}: results file not found")
        if self.path.is_dir():
            raise StoreError(f"{self.path}: is a directory, not a results file")
        try:
            self._conn = sqlite3.connect(str(self.path), timeout=30.0)
            self._conn.execute("PRAGMA busy_timeout = 30000")
            self._setup(create)
        except StoreError:
            self._close_quietly()
            raise
        except sqlite3.DatabaseError as exc:
            self._close_quietly()
            raise StoreError(f"{self.path}: not an apfnav results file ({exc})") from None

    # ---- set-up ------------------------------------------------------------------------

    def _setup(self, create: bool) -> None:
        c = self._conn
        tables = {r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if tables and "runs" not in tables:
            raise StoreError(f"{self.path}: not an apfnav results file (no 'runs' table)")
        if not tables and not create:
            raise StoreError(f"{self.path}: not an apfnav results file (empty)")
        if tables:
            self._check_schema(tables)
        mode = c.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":  # pragma: no cover - e.g. a read-only directory
            raise StoreError(f"{self.path}: cannot switch the database to WAL mode ({mode})")
        c.execute("PRAGMA synchronous = NORMAL")
        with c:
            c.execute(_RUNS_SQL)
            c.execute(_ERRORS_SQL)
            c.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            c.execute(
                "INSERT OR IGNORE INTO meta (key, value) VALUES ('schema_version', ?)",
                (str(SCHEMA_VERSION),),
            )
            have = {r[1] for r in c.execute("PRAGMA table_info(runs)")}
            for key in METRIC_KEYS:  # metrics added since the file was created
                if key not in have:
                    c.execute(f'ALTER TABLE runs ADD COLUMN "{key}" {_metric_sql(key)}')

    def _check_schema(self, tables: set[str]) -> None:
        """Refuse a file of another schema version, saying what to do."""
        found = None
        if "meta" in tables:
            row = self._conn.execute(
                "SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
            found = row[0] if row is not None else None
        try:
            version = int(found) if found is not None else 1
        except (TypeError, ValueError):
            raise StoreError(f"{self.path}: not an apfnav results file (schema version "
                             f"{found!r})") from None
        if version == SCHEMA_VERSION:
            return
        if version < SCHEMA_VERSION:
            written = self._conn.execute(
                "SELECT group_concat(DISTINCT version) FROM runs").fetchone()[0] \
                if version == 1 and "version" in self._columns("runs") else None
            by = f" ({written})" if written else ""
            raise StoreError(
                f"{self.path}: written by an older apfnav{by} (results schema {version}; "
                f"this apfnav {_version()} writes schema {SCHEMA_VERSION}, which keys each "
                "run by its resolved configuration, backend and version, so the runs in it "
                "cannot be resumed or mixed with new ones): run the suite into a new "
                "results file (--db NEW.sqlite) or move this one away; its rows stay "
                "readable with sqlite3 or the apfnav that wrote it")
        raise StoreError(
            f"{self.path}: written by a newer apfnav (results schema {version}; this apfnav "
            f"{_version()} reads schema {SCHEMA_VERSION}): upgrade apfnav or use another "
            "results file")

    def _columns(self, table: str) -> set[str]:
        return {r[1] for r in self._conn.execute(f"PRAGMA table_info({table})")}

    # ---- writing -----------------------------------------------------------------------

    def add_run(self, spec: Any, outcome: str, metrics: dict[str, Any], wall_s: float) -> bool:
        """Store one completed run (one transaction); False if it was already stored."""
        values: dict[str, Any] = {
            "suite": spec.suite,
            "scenario": spec.scenario_name,
            "scenario_hash": spec.scenario_hash,
            "controller": spec.controller,
            "label": spec.label,
            "config_hash": spec.config_hash,
            "overrides": json.dumps(spec.overrides_table, sort_keys=True),
            "seed": int(spec.seed),
            "outcome": str(outcome),
            "straight_m": float(spec.straight_m),
            "dimension": int(spec.scenario.dimension),
            **_identity(spec),
            "wall_s": float(wall_s),
            "created_at": _now(),
        }
        for key in METRIC_KEYS:
            v = metrics.get(key)
            if v is not None and key in _BOOL_METRICS:
                v = int(bool(v))
            elif v is not None and _metric_sql(key) == "INTEGER":
                v = int(v)
            elif v is not None:
                v = float(v)
            values[key] = v
        cols = ", ".join(f'"{k}"' for k in values)
        marks = ", ".join("?" for _ in values)
        with self._conn:
            cur = self._conn.execute(
                f"INSERT OR IGNORE INTO runs ({cols}) VALUES ({marks})", tuple(values.values())
            )
            self._conn.execute(
                f"DELETE FROM errors WHERE {' AND '.join(f'{k} = ?' for k in _KEY)}", spec.key
            )
        return cur.rowcount == 1

    def add_error(self, spec: Any, message: str, traceback: str = "") -> None:
        """Record a run that raised (replaces an earlier error of the same run)."""
        ident = _identity(spec)
        with self._conn:
            self._conn.execute(
                "INSERT OR REPLACE INTO errors (suite, scenario, scenario_hash, controller, "
                "label, config_hash, seed, message, traceback, config_json, backend, "
                "apfnav_version, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    spec.suite,
                    spec.scenario_name,
                    spec.scenario_hash,
                    spec.controller,
                    spec.label,
                    spec.config_hash,
                    int(spec.seed),
                    str(message),
                    str(traceback),
                    ident["config_json"],
                    ident["backend"],
                    ident["apfnav_version"],
                    _now(),
                ),
            )

    # ---- reading -----------------------------------------------------------------------

    def done_keys(self, suite: str) -> set[tuple[str, str, str, str, int]]:
        """The unique keys (suite, scenario_hash, controller, config_hash, seed) stored."""
        rows = self._conn.execute(
            "SELECT suite, scenario_hash, controller, config_hash, seed FROM runs WHERE suite = ?",
            (suite,),
        )
        return {tuple(r) for r in rows}  # type: ignore[misc]

    def columns(self) -> list[str]:
        """Column names of the ``runs`` table (``id`` first)."""
        return [r[1] for r in self._conn.execute("PRAGMA table_info(runs)")]

    def rows(self, suite: str | None = None) -> list[dict[str, Any]]:
        """Every stored run as a dict (column → value), ordered by ``id``."""
        sql = "SELECT * FROM runs" + (" WHERE suite = ?" if suite is not None else "")
        cur = self._conn.execute(sql + " ORDER BY id", (() if suite is None else (suite,)))
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur]

    def errors(self, suite: str | None = None) -> list[dict[str, Any]]:
        """Every stored error as a dict."""
        sql = "SELECT * FROM errors" + (" WHERE suite = ?" if suite is not None else "")
        cur = self._conn.execute(sql + " ORDER BY id", (() if suite is None else (suite,)))
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur]

    def suites(self) -> list[str]:
        """Suite names with at least one stored run or error, sorted."""
        rows = self._conn.execute("SELECT suite FROM runs UNION SELECT suite FROM errors")
        return sorted(r[0] for r in rows)

    def count(self, suite: str | None = None) -> int:
        """Number of stored runs."""
        if suite is None:
            return int(self._conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        q = "SELECT COUNT(*) FROM runs WHERE suite = ?"
        return int(self._conn.execute(q, (suite,)).fetchone()[0])

    def integrity_check(self) -> str:
        """``PRAGMA integrity_check`` (``"ok"`` for a sound file)."""
        return str(self._conn.execute("PRAGMA integrity_check").fetchone()[0])

    def execute(self, sql: str, params: Iterable[Any] = ()) -> list[tuple]:
        """Run a read query (for reports and tests)."""
        return list(self._conn.execute(sql, tuple(params)))

    # ---- closing -----------------------------------------------------------------------

    def _close_quietly(self) -> None:
        conn = getattr(self, "_conn", None)
        if conn is not None:
            with contextlib.suppress(sqlite3.Error):
                conn.close()

    def close(self) -> None:
        """Close the connection (committed rows are already on disk)."""
        self._close_quietly()
        self._conn = None  # type: ignore[assignment]

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
