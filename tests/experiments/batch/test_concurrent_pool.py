"""Two concurrent batches on one results file share the work with worker processes: on a
process pool (``--workers 2``) and on a Dask ``LocalCluster`` (``--dask local``); every
run is executed once and stored once.

The suite's controller is a user's factory (``counted_ctrl:factory``, on the Python path
of the batches and of their worker processes, which inherit the environment) that
appends ``BATCH_TAG scenario`` to ``COUNT_FILE`` when it builds the controller of a run,
in the worker, and sleeps ``PAUSE_S`` so that the two batches overlap.
"""

from __future__ import annotations

import importlib.util
import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from apfnav.experiments.suites import parse_suite

from child_process import default_sigint  # isort: skip
from test_runner import _cleanup  # isort: skip

COUNTED = """\
import os, time
from apfnav.sim.controllers import resolve

def factory(scenario):
    with open(os.environ["COUNT_FILE"], "a") as f:
        f.write(f"{os.environ['BATCH_TAG']} {os.getpid()} {scenario.name}\\n")
    time.sleep(float(os.environ["PAUSE_S"]))
    return resolve("potential").build(scenario)
"""

SUITE = """\
name = "shared"
seeds = [0]

[[scenarios]]
generator = "random_circles"
count = 14
seed = 11
distance = 8.0
max_duration = 20.0

[[controllers]]
entry = "counted_ctrl:factory"
"""


def _batch(tmp_path: Path, tag: str, *executor: str, pause: float):
    env = {**os.environ, "COUNT_FILE": str(tmp_path / "executions.txt"), "PAUSE_S": str(pause),
           "BATCH_TAG": tag,
           "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen(
        [sys.executable, "-m", "apfnav.cli.batch", "batch", str(tmp_path / "shared.toml"),
         "--db", str(tmp_path / "r.sqlite"), "-q", *executor],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        start_new_session=True, preexec_fn=default_sigint,
    )


def _executions(path: Path) -> list[list[str]]:
    return [line.split() for line in path.read_text().splitlines()] if path.exists() else []


def _two_batches_share(tmp_path: Path, monkeypatch, *executor: str, pause: float,
                       wait: bool = True) -> None:
    """Start a batch, then (after its first run started, with ``wait``; else at once)
    a second one on the same file; check the work was shared and stored once."""
    (tmp_path / "counted_ctrl.py").write_text(COUNTED)
    (tmp_path / "shared.toml").write_text(SUITE)
    monkeypatch.syspath_prepend(str(tmp_path))
    suite = parse_suite(SUITE, "shared.toml")
    count = tmp_path / "executions.txt"
    first = _batch(tmp_path, "first", *executor, pause=pause)
    second = None
    try:
        deadline = time.monotonic() + 120
        while wait and not _executions(count):  # the first batch's workers started runs
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline, "the first batch never started a run"
            time.sleep(0.05)
        second = _batch(tmp_path, "second", *executor, pause=pause)
        _, err1 = first.communicate(timeout=300)
        _, err2 = second.communicate(timeout=300)
    finally:
        for proc in (first, second):
            if proc is not None:
                _cleanup(proc)
    assert first.returncode == 0 and second.returncode == 0, (err1, err2)
    runs = _executions(count)
    names = [name for _, _, name in runs]
    assert len(names) == len(set(names)) == len(suite.runs())  # no run executed twice
    assert {tag for tag, _, _ in runs} == {"first", "second"}  # both batches did work
    pids = {pid for _, pid, _ in runs}
    assert str(first.pid) not in pids and str(second.pid) not in pids  # in the workers
    assert "runs done by another batch on the same file" in err1 + err2
    con = sqlite3.connect(tmp_path / "r.sqlite")
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        keys = con.execute("SELECT suite, scenario_hash, controller, config_hash, seed "
                           "FROM runs").fetchall()
        claims = con.execute("SELECT COUNT(*) FROM claims").fetchone()[0]
    finally:
        con.close()
    assert len(keys) == len(set(keys)) == len(suite.runs())  # every run stored once
    assert set(keys) == {r.key for r in suite.runs()}
    assert claims == 0


@pytest.mark.slow
def test_two_batches_on_process_pools_share_the_work(tmp_path, monkeypatch):
    _two_batches_share(tmp_path, monkeypatch, "--workers", "2", pause=0.6)


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("distributed") is None,
                    reason="needs dask.distributed (the batch extra)")
def test_two_batches_on_dask_local_clusters_share_the_work(tmp_path, monkeypatch):
    # a LocalCluster takes seconds to start on a loaded machine: both batches start at
    # once (each claims the runs it has in flight, the other waits for or skips them)
    _two_batches_share(tmp_path, monkeypatch, "--dask", "local", "--workers", "2", pause=1.0,
                       wait=False)
