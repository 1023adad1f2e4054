"""Batch execution: same metrics on every executor, resume, failures recorded, and a
batch killed (SIGKILL, SIGTERM, SIGINT) part-way loses no completed run, leaves no worker
process behind and resumes."""

from __future__ import annotations

import contextlib
import operator
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from apfnav.experiments.batch import (
    BatchError,
    BatchInterrupted,
    ResultStore,
    make_executor,
    run_batch,
    run_one,
)
from apfnav.experiments.batch.runner import ProcessExecutor
from apfnav.experiments.suites import parse_suite
from apfnav.sim.metrics import METRIC_KEYS

from child_process import PROC, alive, children, default_sigint, kill_all, wait_gone  # isort: skip

TINY = """\
name = "tiny"
seeds = [0]

[[scenarios]]
generator = "random_circles"
count = 2
seed = 7
distance = 10.0
max_duration = 20.0

[[scenarios]]
generator = "symmetric_3d"
count = 1
distance = 40.0
max_duration = 30.0

[[controllers]]
name = "potential"

[[controllers]]
name = "plain"
[controllers.overrides]
w_o = 0.02

[[controllers]]
name = "sequential"
"""

# Long enough to be killed part-way: 24 short 2D runs.
# long enough that an interrupt sent after the first rows lands part-way (24 runs of 20 m
# finished in 2 s once the controller got faster, before the signal arrived)
SLOW = """\
name = "slow"
seeds = 3

[[scenarios]]
generator = "random_circles"
count = 8
seed = 3
distance = 30.0
max_duration = 60.0

[[controllers]]
name = "potential"

[[controllers]]
name = "plain"
"""

KEY = "scenario_hash, controller, config_hash, seed"


def _rows(db) -> list[tuple]:
    con = sqlite3.connect(db)
    cols = ", ".join(f'"{k}"' for k in METRIC_KEYS)
    rows = con.execute(f"SELECT {KEY}, outcome, {cols} FROM runs ORDER BY {KEY}").fetchall()
    con.close()
    return rows


@pytest.fixture(scope="module")
def tiny_suite():
    return parse_suite(TINY, "tiny.toml")


@pytest.fixture(scope="module")
def inline_db(tiny_suite, tmp_path_factory):
    db = tmp_path_factory.mktemp("inline") / "r.sqlite"
    summary = run_batch(tiny_suite, db, workers=0, progress=False)
    assert summary.completed == summary.total == 7 and summary.failed == 0
    return db


def test_run_one_is_pure(tiny_suite):
    spec = tiny_suite.runs()[0]
    task = (spec.scenario, spec.controller, spec.overrides, spec.seed)
    a, b = run_one(task), run_one(task)
    assert a["ok"] and b["ok"]
    assert a["metrics"] == b["metrics"] and a["outcome"] == b["outcome"]
    assert set(a["metrics"]) == set(METRIC_KEYS)


def test_process_pool_gives_the_same_metrics(tiny_suite, inline_db, tmp_path):
    db = tmp_path / "pool.sqlite"
    summary = run_batch(tiny_suite, db, workers=2, progress=False)
    assert summary.completed == 7 and summary.executor == "processes"
    assert _rows(db) == _rows(inline_db)


def test_dask_local_cluster_gives_the_same_metrics(tiny_suite, inline_db, tmp_path):
    pytest.importorskip("distributed")
    db = tmp_path / "dask.sqlite"
    summary = run_batch(tiny_suite, db, workers=2, dask="local", progress=False)
    assert summary.completed == 7 and summary.executor == "dask"
    assert _rows(db) == _rows(inline_db)


def test_rerun_skips_stored_runs(tiny_suite, inline_db):
    before = _rows(inline_db)
    summary = run_batch(tiny_suite, inline_db, workers=0, progress=False)
    assert summary.skipped == 7 and summary.completed == 0
    assert _rows(inline_db) == before


def test_runs_the_suite_no_longer_produces_are_counted_and_warned(tiny_suite, inline_db,
                                                                  tmp_path, caplog):
    """A results file from a changed suite (or an earlier apfnav's worlds) under the same
    name: the old rows stay, and the batch says they are there."""
    db = tmp_path / "r.sqlite"
    db.write_bytes(inline_db.read_bytes())
    changed = parse_suite(TINY.replace("seeds = [0]", "seeds = [0, 1]").replace(
        "w_o = 0.02", "w_o = 0.03"), "tiny.toml")
    plain_runs = sum(1 for r in tiny_suite.runs() if r.label == "plain")
    with caplog.at_level("WARNING", logger="apfnav.experiments.batch.runner"):
        summary = run_batch(changed, db, workers=0, progress=False)
    assert summary.stale == plain_runs  # w_o changed: the old plain runs are not produced
    assert summary.skipped == len(tiny_suite.runs()) - plain_runs
    assert f"holds {plain_runs} runs of suite 'tiny'" in caplog.text
    with ResultStore(db) as store:
        assert store.count() == len(changed.runs()) + plain_runs  # nothing deleted
    again = run_batch(tiny_suite, db, workers=0, progress=False)
    assert again.completed == 0 and again.stale == len(changed.runs()) - len(
        tiny_suite.runs()) + plain_runs


def test_failing_run_is_recorded_and_the_batch_goes_on(tiny_suite, tmp_path, monkeypatch):
    import apfnav.sim.simulate as sim

    real = sim.simulate

    def flaky(scenario, controller="potential", seed=0, **kw):
        if controller == "plain":
            raise RuntimeError("injected failure")
        return real(scenario, controller, seed, **kw)

    monkeypatch.setattr(sim, "simulate", flaky)
    db = tmp_path / "r.sqlite"
    summary = run_batch(tiny_suite, db, workers=0, progress=False)
    assert summary.failed == 3 and summary.completed == 4
    assert all("injected failure" in e[3] for e in summary.errors)
    with ResultStore(db) as store:
        errs = store.errors()
        assert len(errs) == 3 and all(e["controller"] == "plain" for e in errs)
        assert "RuntimeError: injected failure" in errs[0]["message"]
        assert "Traceback" in errs[0]["traceback"]
    monkeypatch.setattr(sim, "simulate", real)
    again = run_batch(tiny_suite, db, workers=0, progress=False)  # failed runs are retried
    assert again.skipped == 4 and again.completed == 3 and again.failed == 0
    with ResultStore(db) as store:
        assert store.errors() == [] and store.count() == 7


def test_progress_bar_on_stderr(tiny_suite, tmp_path, capsys):
    run_batch(tiny_suite, tmp_path / "r.sqlite", workers=0, progress=True)
    err = capsys.readouterr().err
    assert "7/7" in err and "runs/s" in err and "eta" in err


def _simulator_loaded() -> bool:
    """Whether this process has the controller's compiled kernels loaded (or, with the
    kernels off, the simulator imported: nothing more to load)."""
    from apfnav.control import jit

    return "kernels" in jit._state if jit.enabled() else "apfnav.sim.simulate" in sys.modules


def test_a_batch_starts_its_warmed_up_pool_before_expanding_the_suite(tiny_suite, tmp_path,
                                                                     monkeypatch):
    """The pool's workers start (and load the simulator) while the parent expands the
    suite; a batch with nothing left to run, or whose suite fails to expand, stops them."""
    import multiprocessing

    with ProcessExecutor(1, wait=False, warm_up=True) as ex:
        [(_, loaded)] = list(ex.imap_unordered(operator.call, [_simulator_loaded]))
    assert loaded
    from apfnav.control import jit

    if jit.enabled():
        with ProcessExecutor(1) as ex:  # without warm_up a worker loads no kernel
            [(_, loaded)] = list(ex.imap_unordered(operator.call, [_simulator_loaded]))
        assert not loaded

    def no_workers_left() -> bool:  # closed pools' workers exit by themselves, soon
        deadline = time.monotonic() + 60.0
        while multiprocessing.active_children() and time.monotonic() < deadline:
            time.sleep(0.05)
        return not multiprocessing.active_children()

    db = tmp_path / "r.sqlite"
    assert run_batch(tiny_suite, db, workers=1, progress=False).completed == 7
    assert no_workers_left()
    again = run_batch(tiny_suite, db, workers=1, progress=False)
    assert again.skipped == 7 and again.completed == 0
    assert no_workers_left()  # the early pool was stopped

    class Broken:
        name = "broken"

        def runs(self):
            raise ValueError("no runs")

    with pytest.raises(ValueError, match="no runs"):
        run_batch(Broken(), tmp_path / "b.sqlite", workers=1, progress=False)
    assert no_workers_left()


def test_pool_workers_keep_blas_to_one_thread():
    """N workers x one BLAS thread per core oversubscribed the machine (the reachable
    descent's products ran 2x slower in a 2-worker batch)."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    pytest.importorskip("numpy")
    with ProcessExecutor(1) as ex:
        [(_, info)] = list(ex.imap_unordered(operator.call, [threadpoolctl.threadpool_info]))
    blas = [lib for lib in info if lib["user_api"] == "blas"]
    assert blas, info  # numpy's BLAS is loaded in the worker
    assert all(lib["num_threads"] == 1 for lib in blas), blas


def test_bad_executor_options():
    with pytest.raises(BatchError, match="--workers"):
        make_executor(-1)
    with pytest.raises(BatchError, match="--dask"):
        make_executor(2, "  ")
    assert make_executor(0).name == "inline"


def test_sigterm_is_handled_as_ctrl_c(tiny_suite, tmp_path):
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("this process already handles SIGTERM")

    def terminate(spec, result):
        # the batch's handler must be there, or this kill would end the test session
        assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
        os.kill(os.getpid(), signal.SIGTERM)

    db = tmp_path / "r.sqlite"
    with pytest.raises(BatchInterrupted) as info:
        run_batch(tiny_suite, db, workers=0, progress=False, on_result=terminate)
    assert isinstance(info.value, KeyboardInterrupt) and info.value.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored
    with ResultStore(db) as store:
        assert store.integrity_check() == "ok"
        assert 1 <= store.count() < 7


def test_a_programs_own_sigterm_handler_is_kept(tiny_suite, tmp_path):
    def mine(signum, frame):
        pass

    seen = []
    previous = signal.signal(signal.SIGTERM, mine)
    try:
        run_batch(tiny_suite, tmp_path / "r.sqlite", workers=0, progress=False,
                  on_result=lambda spec, result: seen.append(signal.getsignal(signal.SIGTERM)))
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert len(seen) == 7 and all(h is mine for h in seen)


def _start(suite_file, db, *extra, workers: int = 1):
    cmd = [
        sys.executable,
        "-m",
        "apfnav.cli.batch",
        "batch",
        str(suite_file),
        "--db",
        str(db),
        "--workers",
        str(workers),
        "-q",
        *extra,
    ]
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, text=True,
        preexec_fn=default_sigint,
    )



def _wait_for_rows(db, n: int, proc, timeout: float = 60.0) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if db.exists():
            try:
                con = sqlite3.connect(db, timeout=1.0)
                count = con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
                con.close()
            except sqlite3.OperationalError:
                count = 0
            if count >= n:
                return count
        if proc.poll() is not None:
            pytest.fail(f"batch ended early: {proc.communicate()}")
        time.sleep(0.02)
    pytest.fail("no rows appeared")


def _cleanup(proc) -> None:
    # the batch's own process group (its pool worker may outlive a SIGKILLed parent)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


def _check_complete(suite, db, workers: int = 0) -> None:
    summary = run_batch(suite, db, workers=workers, progress=False)
    assert summary.failed == 0
    runs = suite.runs()
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    rows = con.execute(f"SELECT suite, {KEY} FROM runs").fetchall()
    con.close()
    assert len(rows) == len(runs)  # every run stored ...
    assert len(set(rows)) == len(rows)  # ... exactly once
    assert set(rows) == {r.key for r in runs}


@pytest.mark.slow
def test_sigkill_part_way_then_resume(tmp_path):
    suite_file = tmp_path / "slow.toml"
    suite_file.write_text(SLOW)
    suite = parse_suite(SLOW, str(suite_file))
    total = len(suite.runs())
    db = tmp_path / "r.sqlite"
    proc = _start(suite_file, db)
    try:
        seen = _wait_for_rows(db, 3, proc)
        os.kill(proc.pid, signal.SIGKILL)  # the parent only: it owns the database
        proc.wait(timeout=30)
    finally:
        _cleanup(proc)
    assert proc.returncode == -signal.SIGKILL
    with ResultStore(db) as store:
        assert store.integrity_check() == "ok"
        kept = store.count()
    assert seen <= kept < total  # nothing committed was lost; killed part-way
    _check_complete(suite, db)


@pytest.mark.slow
def test_ctrl_c_leaves_a_consistent_file(tmp_path):
    suite_file = tmp_path / "slow.toml"
    suite_file.write_text(SLOW)
    suite = parse_suite(SLOW, str(suite_file))
    db = tmp_path / "r.sqlite"
    proc = _start(suite_file, db)
    try:
        _wait_for_rows(db, 2, proc)
        os.kill(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        _cleanup(proc)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume" in err
    assert "Traceback" not in err
    with ResultStore(db) as store:
        assert store.integrity_check() == "ok"
        assert 2 <= store.count() < len(suite.runs())
    _check_complete(suite, db)


# a worker process left alive after its batch was stopped, checked before _cleanup (which
# kills the batch's whole process group, orphans included)
GONE_S = 30.0


@pytest.mark.slow
@pytest.mark.skipif(not PROC, reason="lists the batch's processes through /proc (Linux)")
@pytest.mark.parametrize(
    "extra, sig, status",
    [
        ((), signal.SIGKILL, -signal.SIGKILL),
        ((), signal.SIGTERM, 143),
        ((), signal.SIGINT, 130),
        (("--dask", "local"), signal.SIGTERM, 143),
        (("--dask", "local"), signal.SIGKILL, -signal.SIGKILL),
    ],
    ids=["pool-SIGKILL", "pool-SIGTERM", "pool-SIGINT", "dask-SIGTERM", "dask-SIGKILL"],
)
def test_no_worker_outlives_a_stopped_batch(tmp_path, extra, sig, status):
    if extra:
        pytest.importorskip("distributed")
    suite_file = tmp_path / "slow.toml"
    suite_file.write_text(SLOW)
    suite = parse_suite(SLOW, str(suite_file))
    db = tmp_path / "r.sqlite"
    proc = _start(suite_file, db, *extra, workers=2)
    kids: list[int] = []
    try:
        _wait_for_rows(db, 1, proc)
        kids = children(proc.pid)  # the 2 workers (and multiprocessing's resource tracker)
        assert len(kids) >= 2, kids
        os.kill(proc.pid, sig)  # the main process only
        proc.wait(timeout=120)
        left = wait_gone(kids, GONE_S)
        assert not left, f"alive {GONE_S:.0f} s after {sig.name} of the batch: {left}"
        _, err = proc.communicate(timeout=60)  # EOF: no orphan holds the pipes open
    finally:
        kill_all([k for k in kids if alive(k)])
        _cleanup(proc)
    assert proc.returncode == status, err
    if sig != signal.SIGKILL:
        assert "interrupted" in err and "resume" in err and "Traceback" not in err, err
    _check_complete(suite, db, workers=2)


# a worker that runs forever (pure Python, so the GIL is busy) or waits for work
_ORPHAN_SCRIPT = """
import pathlib, sys, threading, time
from apfnav.experiments.batch.runner import ProcessExecutor
mode, marker = sys.argv[1], sys.argv[2]
ex = ProcessExecutor(1)
if mode == "busy":
    task = f"open({marker!r}, 'w').close()\\nwhile True: pass"
    threading.Thread(target=lambda: list(ex.imap_unordered(exec, [task])), daemon=True).start()
else:
    pathlib.Path(marker).touch()
time.sleep(600)
"""


@pytest.mark.slow
@pytest.mark.skipif(not PROC, reason="lists the processes through /proc (Linux)")
@pytest.mark.parametrize("mode", ["idle", "busy"])
def test_pool_worker_exits_when_its_parent_is_killed(tmp_path, mode):
    marker = tmp_path / "started"
    proc = subprocess.Popen(
        [sys.executable, "-c", _ORPHAN_SCRIPT, mode, str(marker)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True, text=True,
    )
    kids: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():
            if proc.poll() is not None:
                pytest.fail(f"the script ended early: {proc.communicate()}")
            assert time.monotonic() < deadline, "the worker never started"
            time.sleep(0.05)
        kids = children(proc.pid)
        assert kids
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        left = wait_gone(kids, GONE_S)
        assert not left, f"alive {GONE_S:.0f} s after SIGKILL of its parent: {left}"
    finally:
        kill_all([k for k in kids if alive(k)])
        _cleanup(proc)


def test_a_changed_default_does_not_resume_into_old_runs(tiny_suite, inline_db, tmp_path,
                                                         monkeypatch):
    """The store keys a run by its resolved configuration: with another default of the
    controller (here the weight of what lies behind), the same suite file is new runs, and the old
    ones are reported as not produced, not silently reused."""
    import dataclasses

    from apfnav.control.config import ControllerConfig
    from apfnav.sim import controllers

    db = tmp_path / "r.sqlite"
    db.write_bytes(inline_db.read_bytes())

    @dataclasses.dataclass(frozen=True)
    class Changed(ControllerConfig):
        behind_factor: float = 2 * ControllerConfig.behind_factor  # a default the design keeps

    monkeypatch.setattr(controllers, "ControllerConfig", Changed)
    again = parse_suite(TINY, "tiny.toml")  # the same file
    # plain reads eq. 1-4 only, not behind_factor: its configuration is the same too
    potential_like = sum(1 for r in again.runs() if r.controller == "potential")
    summary = run_batch(again, db, workers=0, progress=False)
    assert summary.skipped == 7 - potential_like  # sequential's configuration is the same
    assert summary.completed == potential_like and summary.stale == potential_like
    with ResultStore(db, create=False) as store:
        rows = store.rows()
    assert len(rows) == 7 + potential_like
    new = [r for r in rows if r["config_hash"] in {s.config_hash for s in again.runs()}]
    assert {'"behind_factor":' + repr(float(2 * ControllerConfig.behind_factor))
            in r["config_json"]
            for r in new if r["controller"] == "potential"} == {True}


def test_a_results_file_of_the_older_schema_is_refused(tiny_suite, tmp_path, capsys):
    from apfnav.cli.main import main
    from apfnav.experiments.batch.store import StoreError

    db = tmp_path / "old.sqlite"
    con = sqlite3.connect(db)
    con.executescript(
        "CREATE TABLE runs (id INTEGER PRIMARY KEY, suite TEXT, version TEXT);"
        "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT);"
        "INSERT INTO meta VALUES ('schema_version', '1');"
        "INSERT INTO runs (suite, version) VALUES ('tiny', '0.1.0');")
    con.close()
    with pytest.raises(StoreError, match="older apfnav"):
        run_batch(tiny_suite, db, workers=0, progress=False)
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY)
    assert main(["batch", str(suite), "--db", str(db), "--workers", "0", "-q"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.startswith("error: ")
    assert str(db) in err and "written by an older apfnav (0.1.0)" in err
