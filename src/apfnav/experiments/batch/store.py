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
- ``claims``: the runs a batch has started and not yet stored (same key, PRIMARY KEY),
  with the claiming process's ``pid``, ``host``, an ``owner`` token (one per batch) and a
  lease ``expires`` (Unix time), renewed while the run is in progress. It coordinates
  concurrent batches on one file (:meth:`ResultStore.claim`); it is created on opening a
  schema-2 file that lacks it, which is not a change of the runs' layout or key, so the
  schema stays 2 (an apfnav that predates claims reads and writes the file as before, it
  just does not see them).

The file is in WAL mode with ``synchronous = NORMAL``: each row is its own transaction,
committed by the parent process as its run completes, so a batch killed at any moment
(SIGKILL included) keeps every committed run and leaves a consistent file (an operating
system crash or power loss may lose the last few commits, never corrupt the file).

A failed write (disk full, read-only file or directory) rolls its transaction back and
raises :class:`StoreError` naming the file and the cause: the rows committed before stay.
A file that is not a results store (random bytes, another application's database, a
truncated or damaged file) is named as such by a :class:`StoreError`, on opening or on
the first read that meets the damage.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from apfnav.errors import ApfnavError
from apfnav.sim.metrics import METRIC_KEYS

__all__ = ["SCHEMA_VERSION", "Claimant", "ClaimRenewer", "ResultStore", "StoreError",
           "RUN_COLUMNS"]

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


_CLAIMS_SQL = """
CREATE TABLE IF NOT EXISTS claims (
    suite TEXT NOT NULL,
    scenario_hash TEXT NOT NULL,
    controller TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    pid INTEGER NOT NULL,
    host TEXT NOT NULL,
    owner TEXT NOT NULL,
    expires REAL NOT NULL,
    claimed_at TEXT NOT NULL,
    PRIMARY KEY (suite, scenario_hash, controller, config_hash, seed)
)
"""

_WHERE_KEY = " AND ".join(f"{k} = ?" for k in _KEY)


def cause(exc: BaseException) -> str:
    """What an ``sqlite3`` error means for a results file, in words (the message kept)."""
    msg = str(exc)
    low = msg.lower()
    if "disk is full" in low or "disk full" in low:
        return f"disk full ({msg}): free some space, then run the same command to resume"
    if "readonly" in low or "read-only" in low:
        return (f"read-only ({msg}): the file or its directory is not writable (WAL mode "
                "needs the -wal and -shm files beside it)")
    if "unable to open" in low:
        return (f"cannot open the file ({msg}): its directory is missing or not writable")
    if "not a database" in low:
        return f"not an SQLite database ({msg}): random bytes or another format"
    if "malformed" in low or "corrupt" in low:
        return (f"corrupt or truncated SQLite file ({msg}): move it away and run into a new "
                "--db (`sqlite3 FILE .recover` may save the rows)")
    if "locked" in low or "busy" in low:
        return f"locked by another process for over 30 s ({msg})"
    return msg


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` of this host exists (``os.kill(pid, 0)``; a zombie, exited
    but not reaped, counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OSError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state != "Z"


class Claimant:
    """Who claims runs: this process (``pid``, ``host``) and a token of one batch."""

    def __init__(self) -> None:
        self.pid = os.getpid()
        self.host = socket.gethostname()
        self.owner = f"{self.host}:{self.pid}:{uuid.uuid4().hex[:12]}"
        #: key → the run's error row (id, created_at, message) or None, as it was when
        #: the run was found claimed by another batch
        self.seen_busy: dict[tuple, tuple | None] = {}

    def __repr__(self) -> str:
        return f"Claimant({self.owner})"


def claim_is_live(pid: int, host: str, expires: float, now: float | None = None) -> bool:
    """Whether a claim still holds: its lease has not expired and, on this host, its
    process exists (a claim of a process gone, SIGKILL included, is released at once; on
    another host only the lease tells)."""
    if expires <= (time.time() if now is None else now):
        return False
    return host != socket.gethostname() or _pid_alive(int(pid))


class ClaimRenewer:
    """A daemon thread renewing a batch's claims every ``interval`` s (own connection):
    each claim of ``claimant`` gets ``expires = now + lease_s``. A failed renewal is
    skipped (the next one may work; a claim that expires meanwhile may be taken by
    another batch, which then runs it again: stored once all the same)."""

    def __init__(self, path: str | os.PathLike[str], claimant: Claimant, lease_s: float,
                 interval: float | None = None) -> None:
        self.path, self.claimant, self.lease_s = Path(path), claimant, float(lease_s)
        self.interval = float(interval if interval is not None else self.lease_s / 4)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="apfnav-claims", daemon=True)

    def _loop(self) -> None:
        conn = None
        while not self._stop.wait(self.interval):
            try:
                if conn is None:
                    conn = sqlite3.connect(str(self.path), timeout=10.0)
                with conn:
                    conn.execute("UPDATE claims SET expires = ? WHERE owner = ?",
                                 (time.time() + self.lease_s, self.claimant.owner))
            except sqlite3.Error:
                continue
        if conn is not None:
            with contextlib.suppress(sqlite3.Error):
                conn.close()

    def __enter__(self) -> ClaimRenewer:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=15)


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
            raise self._error(exc) from None

    def _error(self, exc: BaseException, doing: str = "") -> StoreError:
        """The :class:`StoreError` of an ``sqlite3`` error: the file, the cause, and for a
        file that is not a sound SQLite database "not an apfnav results file"."""
        text = cause(exc)
        low = str(exc).lower()
        bad = "not a database" in low or "malformed" in low or "corrupt" in low
        what = f"not an apfnav results file: {text}" if bad else text
        return StoreError(f"{self.path}: {what}" + (f" (while {doing})" if doing else ""))

    @contextlib.contextmanager
    def _guard(self, doing: str, write: bool = False) -> Iterator[None]:
        """Turn an ``sqlite3`` error into a :class:`StoreError` (a write's transaction
        rolled back first: every row committed before stays)."""
        try:
            yield
        except sqlite3.Error as exc:
            if write:
                with contextlib.suppress(sqlite3.Error):
                    self._conn.rollback()
            err = self._error(exc, doing)
            if write:
                err = StoreError(f"{err}; the runs stored before are intact")
            raise err from None

    # ---- set-up ------------------------------------------------------------------------

    def _setup(self, create: bool) -> None:
        c = self._conn
        tables = {r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if tables and "runs" not in tables:
            names = ", ".join(sorted(tables)[:8])
            raise StoreError(f"{self.path}: not an apfnav results file (no 'runs' table: an "
                             f"SQLite database of another application, with tables {names})")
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
            c.execute(_CLAIMS_SQL)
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
        with self._guard("storing a run", write=True), self._conn:
            cur = self._insert_run(cols, marks, tuple(values.values()))
            self._conn.execute(f"DELETE FROM errors WHERE {_WHERE_KEY}", spec.key)
            self._conn.execute(f"DELETE FROM claims WHERE {_WHERE_KEY}", spec.key)
        return cur.rowcount == 1

    def _insert_run(self, cols: str, marks: str, values: tuple) -> sqlite3.Cursor:
        """The INSERT of :meth:`add_run` (a seam for fault-injection tests)."""
        return self._conn.execute(f"INSERT OR IGNORE INTO runs ({cols}) VALUES ({marks})",
                                  values)

    def add_error(self, spec: Any, message: str, traceback: str = "") -> None:
        """Record a run that raised (replaces an earlier error of the same run)."""
        ident = _identity(spec)
        with self._guard("storing a run's error", write=True), self._conn:
            self._conn.execute(f"DELETE FROM claims WHERE {_WHERE_KEY}", spec.key)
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

    # ---- claims ------------------------------------------------------------------------

    def claim(self, spec: Any, claimant: Claimant, lease_s: float) -> tuple[str, Any]:
        """Claim ``spec``'s run for ``claimant`` before starting it, in one write
        transaction (``BEGIN IMMEDIATE``) with the check that it is neither stored nor
        validly claimed by another batch.

        Returns ``("claimed", None)``, ``("stored", None)``, ``("failed", None)`` (a run
        found claimed by another batch earlier whose error row has changed since: that
        batch ran it and it raised; it is retried by the next batch, not now) or
        ``("busy", (pid, host))`` (claimed by another live batch). A claim whose process
        is gone (same host, no such pid) or whose lease expired is replaced.
        """
        key = tuple(spec.key)
        now = time.time()
        with self._guard("claiming a run", write=True):
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                if self._conn.execute(f"SELECT 1 FROM runs WHERE {_WHERE_KEY}",
                                      key).fetchone():
                    return "stored", None
                error = self._conn.execute(
                    f"SELECT id, created_at, message FROM errors WHERE {_WHERE_KEY}", key
                ).fetchone()
                error = tuple(error) if error is not None else None
                if key in claimant.seen_busy and error is not None \
                        and error != claimant.seen_busy[key]:
                    return "failed", None
                row = self._conn.execute(
                    f"SELECT pid, host, owner, expires FROM claims WHERE {_WHERE_KEY}", key
                ).fetchone()
                if row is not None and row[2] != claimant.owner and claim_is_live(
                        row[0], row[1], row[3], now):
                    claimant.seen_busy.setdefault(key, error)
                    return "busy", (int(row[0]), str(row[1]))
                self._conn.execute(
                    "INSERT OR REPLACE INTO claims (suite, scenario_hash, controller, "
                    "config_hash, seed, pid, host, owner, expires, claimed_at) VALUES "
                    "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (*key, claimant.pid, claimant.host, claimant.owner, now + lease_s, _now()))
            except BaseException:
                self._conn.rollback()
                raise
            else:
                self._conn.commit()
            finally:
                if self._conn.in_transaction:  # a return above: the read-only checks
                    self._conn.commit()
        return "claimed", None

    def release_claims(self, claimant: Claimant) -> int:
        """Remove every claim of ``claimant`` (the runs it did not store); how many."""
        with self._guard("releasing claims", write=True), self._conn:
            cur = self._conn.execute("DELETE FROM claims WHERE owner = ?", (claimant.owner,))
        return int(cur.rowcount)

    def claims(self) -> list[dict[str, Any]]:
        """Every claim as a dict (the key, ``pid``, ``host``, ``owner``, ``expires``,
        ``claimed_at``, and ``live``: whether it still holds)."""
        with self._guard("reading the claims"):
            cur = self._conn.execute("SELECT * FROM claims ORDER BY claimed_at")
            names = [d[0] for d in cur.description]
            out = [dict(zip(names, r, strict=True)) for r in cur]
        for c in out:
            c["live"] = claim_is_live(c["pid"], c["host"], c["expires"])
        return out

    # ---- reading -----------------------------------------------------------------------

    @contextlib.contextmanager
    def snapshot(self) -> Iterator[ResultStore]:
        """One read transaction for every query inside the block: they all see the file
        as it was at the block's first read, whatever a batch commits meanwhile (WAL lets
        the writer go on)."""
        with self._guard("reading"):
            if self._conn.in_transaction:
                self._conn.commit()
            self._conn.execute("BEGIN")
        try:
            yield self
        finally:
            with contextlib.suppress(sqlite3.Error):
                self._conn.commit()

    def done_keys(self, suite: str) -> set[tuple[str, str, str, str, int]]:
        """The unique keys (suite, scenario_hash, controller, config_hash, seed) stored."""
        with self._guard("reading the stored runs"):
            rows = self._conn.execute(
                "SELECT suite, scenario_hash, controller, config_hash, seed FROM runs "
                "WHERE suite = ?", (suite,),
            )
            return {tuple(r) for r in rows}  # type: ignore[misc]

    def columns(self) -> list[str]:
        """Column names of the ``runs`` table (``id`` first)."""
        with self._guard("reading the columns"):
            return [r[1] for r in self._conn.execute("PRAGMA table_info(runs)")]

    def rows(self, suite: str | None = None) -> list[dict[str, Any]]:
        """Every stored run as a dict (column → value), ordered by ``id``."""
        sql = "SELECT * FROM runs" + (" WHERE suite = ?" if suite is not None else "")
        with self._guard("reading the runs"):
            cur = self._conn.execute(sql + " ORDER BY id", (() if suite is None else (suite,)))
            names = [d[0] for d in cur.description]
            return [dict(zip(names, r, strict=True)) for r in cur]

    def errors(self, suite: str | None = None) -> list[dict[str, Any]]:
        """Every stored error as a dict."""
        sql = "SELECT * FROM errors" + (" WHERE suite = ?" if suite is not None else "")
        with self._guard("reading the errors"):
            cur = self._conn.execute(sql + " ORDER BY id", (() if suite is None else (suite,)))
            names = [d[0] for d in cur.description]
            return [dict(zip(names, r, strict=True)) for r in cur]

    def suites(self) -> list[str]:
        """Suite names with at least one stored run or error, sorted."""
        with self._guard("reading the suites"):
            rows = self._conn.execute("SELECT suite FROM runs UNION SELECT suite FROM errors")
            return sorted(r[0] for r in rows)

    def count(self, suite: str | None = None) -> int:
        """Number of stored runs."""
        q = "SELECT COUNT(*) FROM runs" + (" WHERE suite = ?" if suite is not None else "")
        with self._guard("counting the runs"):
            return int(self._conn.execute(q, (() if suite is None else (suite,))).fetchone()[0])

    def integrity_check(self) -> str:
        """``PRAGMA integrity_check`` (``"ok"`` for a sound file)."""
        return str(self._conn.execute("PRAGMA integrity_check").fetchone()[0])

    def execute(self, sql: str, params: Iterable[Any] = ()) -> list[tuple]:
        """Run a read query (for reports and tests)."""
        with self._guard("reading"):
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
