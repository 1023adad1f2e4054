"""The results store under faults: concurrent batches on one file (claims), a batch killed
while holding claims, a full disk or read-only directory, corrupt and foreign files, and a
report's snapshot while a batch writes."""

from __future__ import annotations

import os
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from apfnav.experiments.batch import ResultStore, run_batch
from apfnav.experiments.batch import runner as batch_runner
from apfnav.experiments.batch.store import Claimant, StoreError
from apfnav.experiments.suites import parse_suite

from child_process import default_sigint  # isort: skip
from test_runner import SLOW, TINY, _check_complete, _cleanup, _start, _wait_for_rows  # isort: skip
from test_store import METRICS, spec  # isort: skip

# A batch (`apfnav batch`, in this process: --workers 0) whose every simulation appends a
# line to COUNT_FILE and sleeps a little, so that two batches started together overlap.
_COUNTING = """
import os, sys, time
import apfnav.sim.simulate as sim
real, log, pause = sim.simulate, os.environ["COUNT_FILE"], float(os.environ["PAUSE_S"])
def counted(scenario, controller="potential", seed=0, **kw):
    with open(log, "a") as f:
        f.write(f"{os.getpid()} {scenario.name} {controller} {seed}\\n")
    time.sleep(pause)
    return real(scenario, controller, seed, **kw)
sim.simulate = counted
from apfnav.cli.batch import main
sys.exit(main(sys.argv[1:]))
"""


def _counting_batch(suite_file, db, count_file, pause: float = 0.15):
    env = {**os.environ, "COUNT_FILE": str(count_file), "PAUSE_S": str(pause)}
    return subprocess.Popen(
        [sys.executable, "-c", _COUNTING, "batch", str(suite_file), "--db", str(db),
         "--workers", "0", "-q"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        start_new_session=True, preexec_fn=default_sigint,
    )


def _executions(count_file: Path) -> list[tuple[str, str, str, str]]:
    if not count_file.exists():
        return []
    return [tuple(line.split()) for line in count_file.read_text().splitlines()]


def _stored_once(suite, db) -> None:
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    rows = con.execute("SELECT suite, scenario_hash, controller, config_hash, seed "
                       "FROM runs").fetchall()
    claims = con.execute("SELECT COUNT(*) FROM claims").fetchone()[0]
    con.close()
    assert len(rows) == len(set(rows)) == len(suite.runs())
    assert set(rows) == {r.key for r in suite.runs()}
    assert claims == 0  # every claim removed as its run was stored


# ---- claims in the store ---------------------------------------------------------------


def _sleeper():
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])


def _put_claim(db, s, pid: int, host: str, expires: float) -> None:
    con = sqlite3.connect(db)
    with con:
        con.execute("INSERT OR REPLACE INTO claims VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (*s.key, pid, host, f"{host}:{pid}:x", expires, "2026-01-01T00:00:00"))
    con.close()


def test_claim_states(tmp_path):
    db = tmp_path / "r.sqlite"
    me, other = Claimant(), Claimant()
    sleeper = _sleeper()
    try:
        with ResultStore(db) as store:
            assert store.claim(spec(0), me, 60) == ("claimed", None)
            assert store.claim(spec(0), me, 60) == ("claimed", None)  # its own: renewed
            assert store.claim(spec(0), other, 60)[0] == "busy"  # same process, other batch
            store.add_run(spec(0), "arrived", METRICS, 0.1)
            assert store.claims() == []  # removed with the row, in its transaction
            assert store.claim(spec(0), other, 60) == ("stored", None)
            now = time.time()
            host = socket.gethostname()
            _put_claim(db, spec(1), sleeper.pid, host, now + 60)  # live process
            assert store.claim(spec(1), me, 60) == ("busy", (sleeper.pid, host))
            _put_claim(db, spec(2), sleeper.pid, host, now - 1)  # lease expired
            assert store.claim(spec(2), me, 60) == ("claimed", None)
            _put_claim(db, spec(3), 12345, "elsewhere.example", now + 60)  # other host
            assert store.claim(spec(3), me, 60) == ("busy", (12345, "elsewhere.example"))
            _put_claim(db, spec(4), 12345, "elsewhere.example", now - 1)
            assert store.claim(spec(4), me, 60) == ("claimed", None)
            sleeper.kill()
            sleeper.wait()
            assert store.claim(spec(1), me, 60) == ("claimed", None)  # its process is gone
            assert store.claim(spec(2), other, 60)[0] == "busy"
            store.add_error(spec(2), "RuntimeError: boom")  # fails: its claim removed
            assert store.claim(spec(2), other, 60) == ("failed", None)  # not re-run now
            nxt = Claimant()
            assert store.claim(spec(2), nxt, 60) == ("claimed", None)  # the next batch
            assert store.release_claims(nxt) == 1
            assert store.release_claims(me) == 2  # specs 1 and 4
            [left] = store.claims()  # the other host's, still live
            assert left["host"] == "elsewhere.example" and left["live"]
    finally:
        sleeper.kill()
        sleeper.wait()


def test_a_schema_2_file_without_claims_gets_the_table(tmp_path):
    db = tmp_path / "r.sqlite"
    with ResultStore(db) as store:
        store.add_run(spec(0), "arrived", METRICS, 0.1)
    con = sqlite3.connect(db)
    with con:
        con.execute("DROP TABLE claims")
    con.close()
    with ResultStore(db, create=False) as store:
        assert store.count() == 1 and store.claims() == []
        assert store.execute("SELECT value FROM meta WHERE key = 'schema_version'") == [("2",)]


def test_claims_are_renewed_while_a_run_is_in_progress(tiny_suite_file, tmp_path,
                                                       monkeypatch):
    db = tmp_path / "r.sqlite"
    seen = []
    monkeypatch.setattr(batch_runner, "CLAIM_LEASE_S", 0.8)  # renewed every 0.2 s
    real = batch_runner.run_one

    def slow_first(task):
        if not seen:
            con = sqlite3.connect(db)
            first = con.execute("SELECT expires FROM claims").fetchone()[0]
            time.sleep(1.2)  # longer than the lease
            seen.append(con.execute("SELECT expires FROM claims").fetchone()[0] - first)
            con.close()
        return real(task)

    monkeypatch.setattr(batch_runner, "run_one", slow_first)
    suite = parse_suite(TINY, str(tiny_suite_file))
    summary = run_batch(suite, db, workers=0, progress=False)
    assert summary.completed == 7 and seen and seen[0] > 0.5
    _stored_once(suite, db)


@pytest.fixture
def tiny_suite_file(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def test_a_batch_waits_for_runs_claimed_by_a_live_batch_then_takes_them(
        tiny_suite_file, tmp_path, caplog):
    """A run claimed by another live process is not started; when that process dies
    (claims left behind), the waiting batch takes the run."""
    suite = parse_suite(TINY, str(tiny_suite_file))
    db = tmp_path / "r.sqlite"
    ResultStore(db).close()
    sleeper = _sleeper()
    try:
        claimed = suite.runs()[:2]
        for s in claimed:
            _put_claim(db, s, sleeper.pid, socket.gethostname(), time.time() + 600)
        threading.Timer(1.5, sleeper.kill).start()
        t0 = time.monotonic()
        with caplog.at_level("WARNING", logger="apfnav.experiments.batch.runner"):
            summary = run_batch(suite, db, workers=0, progress=False)
        assert time.monotonic() - t0 >= 1.4  # waited for the claims' process
    finally:
        sleeper.kill()
        sleeper.wait()
    assert summary.completed == 7 and summary.by_others == 0
    assert summary.waited_for == {sleeper.pid: socket.gethostname()}
    assert f"waiting for 2 runs claimed by another batch (pid {sleeper.pid}" in caplog.text
    _stored_once(suite, db)


@pytest.mark.slow
def test_two_concurrent_batches_share_the_work(tmp_path):
    """Two `apfnav batch` processes on one file: every run stored once and run once."""
    suite_file = tmp_path / "slow.toml"
    suite_file.write_text(SLOW)
    suite = parse_suite(SLOW, str(suite_file))
    db, count = tmp_path / "r.sqlite", tmp_path / "executions.txt"
    first = _counting_batch(suite_file, db, count)
    second = None
    try:
        deadline = time.monotonic() + 120
        while not _executions(count):  # the first has started its runs
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.05)
        second = _counting_batch(suite_file, db, count)
        out1, err1 = first.communicate(timeout=300)
        out2, err2 = second.communicate(timeout=300)
    finally:
        for proc in (first, second):
            if proc is not None:
                _cleanup(proc)
    assert first.returncode == 0 and second.returncode == 0, (err1, err2)
    runs = _executions(count)
    keys = [r[1:] for r in runs]
    assert len(keys) == len(set(keys)) == len(suite.runs())  # no run executed twice
    by_pid = {pid for pid, *_ in runs}
    assert by_pid == {str(first.pid), str(second.pid)}  # both did some of the work
    assert "runs done by another batch on the same file" in err1 + err2
    _stored_once(suite, db)


@pytest.mark.slow
def test_claims_of_a_sigkilled_batch_are_released(tmp_path):
    suite_file = tmp_path / "slow.toml"
    suite_file.write_text(SLOW)
    suite = parse_suite(SLOW, str(suite_file))
    db = tmp_path / "r.sqlite"
    proc = _start(suite_file, db, workers=1)
    try:
        _wait_for_rows(db, 2, proc)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        _cleanup(proc)
    con = sqlite3.connect(db)
    held = con.execute("SELECT pid FROM claims").fetchall()
    con.close()
    assert held and {p for (p,) in held} == {proc.pid}  # left behind by the kill
    t0 = time.monotonic()
    _check_complete(suite, db)  # another batch: takes them at once (the pid is gone)
    assert time.monotonic() - t0 < batch_runner.CLAIM_LEASE_S
    _stored_once(suite, db)


# ---- full disk, read-only directory ----------------------------------------------------


def _filled(path, n: int = 30) -> list[tuple]:
    with ResultStore(path) as store:
        for i in range(n):
            store.add_run(spec(i), "arrived", METRICS, 0.1)
        return store.execute("SELECT * FROM runs ORDER BY id")


def test_a_full_database_is_a_store_error_and_keeps_the_rows(tmp_path):
    db = tmp_path / "r.sqlite"
    before = _filled(db)
    with ResultStore(db) as store:
        pages = store.execute("PRAGMA page_count")[0][0]
        store._conn.execute(f"PRAGMA max_page_count = {pages}")  # no page more: "full"
        with pytest.raises(StoreError) as info:
            for i in range(1000, 3000):
                store.add_run(spec(i), "arrived", {**METRICS, "time_s": float(i)}, 0.1)
        stored = store.count()
    text = str(info.value)
    assert text.startswith(f"{db}: disk full (database or disk is full)")
    assert "runs stored before are intact" in text
    with ResultStore(db, create=False) as store:
        assert store.integrity_check() == "ok"
        assert store.count() == stored >= len(before)
        assert store.execute("SELECT * FROM runs ORDER BY id")[:len(before)] == before


def test_the_cli_exits_2_on_a_full_disk(tiny_suite_file, tmp_path, monkeypatch, capsys):
    from apfnav.cli.main import main

    db = tmp_path / "r.sqlite"
    before = _filled(db, 5)

    def full(self, *args):
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(ResultStore, "_insert_run", full)
    assert main(["batch", str(tiny_suite_file), "--db", str(db), "--workers", "0", "-q"]) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if not line.startswith("warning: ")]
    assert errors[0].startswith(f"error: {db}: disk full") and "Traceback" not in err
    monkeypatch.undo()
    with ResultStore(db, create=False) as store:
        assert store.integrity_check() == "ok"
        assert store.execute("SELECT * FROM runs ORDER BY id") == before
        assert store.claims() == []  # released on the way out


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs file permissions that apply (not root)")
def test_a_read_only_directory_is_a_store_error(tiny_suite_file, tmp_path, capsys):
    from apfnav.cli.main import main

    ro = tmp_path / "ro"
    ro.mkdir()
    db = ro / "r.sqlite"
    before = _filled(db, 3)
    ro.chmod(0o555)
    try:
        for target in (db, ro / "new.sqlite"):
            code = main(["batch", str(tiny_suite_file), "--db", str(target), "--workers",
                         "0", "-q"])
            err = capsys.readouterr().err
            assert code == 2 and err.startswith(f"error: {target}: ") and "Traceback" not in err
    finally:
        ro.chmod(0o755)
    con = sqlite3.connect(db)
    assert con.execute("SELECT * FROM runs ORDER BY id").fetchall() == before
    con.close()


def test_a_read_only_write_names_the_cause(tmp_path, monkeypatch):
    db = tmp_path / "r.sqlite"
    _filled(db, 2)

    def readonly(self, *args):
        raise sqlite3.OperationalError("attempt to write a readonly database")

    monkeypatch.setattr(ResultStore, "_insert_run", readonly)
    with ResultStore(db) as store, pytest.raises(StoreError, match="read-only .*not writable"):
        store.add_run(spec(99), "arrived", METRICS, 0.1)


# ---- corrupt and foreign files ---------------------------------------------------------


def _bad_files(tmp_path) -> dict[str, Path]:
    good = tmp_path / "good.sqlite"
    _filled(good, 300)
    data = good.read_bytes()
    files = {}
    files["random"] = tmp_path / "random.sqlite"
    files["random"].write_bytes(os.urandom(16384))
    files["foreign"] = tmp_path / "foreign.sqlite"
    con = sqlite3.connect(files["foreign"])
    con.executescript("CREATE TABLE contacts (name TEXT); CREATE TABLE notes (body TEXT);")
    con.close()
    files["truncated"] = tmp_path / "truncated.sqlite"
    files["truncated"].write_bytes(data[: len(data) // 2])
    files["header-only"] = tmp_path / "header.sqlite"
    files["header-only"].write_bytes(data[:60])
    return files


@pytest.mark.parametrize("kind, needle", [
    ("random", "not an apfnav results file: not an SQLite database"),
    ("foreign", "not an apfnav results file (no 'runs' table: an SQLite database of another "
                "application, with tables contacts, notes)"),
    ("truncated", "not an apfnav results file: corrupt or truncated SQLite file"),
    ("header-only", "not an apfnav results file: corrupt or truncated SQLite file"),
])
def test_corrupt_and_foreign_files_are_named(tmp_path, capsys, kind, needle):
    from apfnav.cli.main import main

    path = _bad_files(tmp_path)[kind]
    size = path.stat().st_size
    with pytest.raises(StoreError) as info, ResultStore(path, create=False) as store:
        store.count()  # the error may come on opening or on the first read
        store.rows()
    assert str(info.value).startswith(f"{path}: {needle}")
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY)
    for argv in (["batch", str(suite), "--db", str(path), "--workers", "0", "-q"],
                 ["report", str(path), "--out", str(tmp_path / "out")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {path}: {needle}") and "Traceback" not in err
    assert path.stat().st_size == size  # not written to


# ---- a report while a batch writes ----------------------------------------------------


def test_report_reads_one_snapshot(tmp_path, monkeypatch):
    """Rows committed by another connection between the report's queries are not seen by
    any of them."""
    from apfnav.experiments.batch import report as report_mod

    db = tmp_path / "r.sqlite"
    _filled(db, 4)
    with ResultStore(db) as store:
        store.add_error(spec(50), "RuntimeError: one")
    real_columns = ResultStore.columns
    writes = []

    def columns_then_write(self):
        if not writes:  # after rows(), before errors(): a batch commits a run and an error
            with ResultStore(self.path) as other:
                other.add_run(spec(60), "arrived", METRICS, 0.1)
                other.add_error(spec(61), "RuntimeError: two")
            writes.append(1)
        return real_columns(self)

    monkeypatch.setattr(ResultStore, "columns", columns_then_write)
    rep = report_mod.write_report(db, tmp_path / "out", figures=False)
    assert writes
    assert rep.errors == 1  # the error row committed meanwhile is not seen ...
    assert sum(s.runs for s in rep.stats) == 4  # ... nor the run
    with ResultStore(db) as store:
        assert store.count() == 5 and len(store.errors()) == 2  # both were committed
