"""Batch execution: a suite's runs on a process pool or a Dask cluster, into a store.

Every run is a pure function of (scenario, controller, overrides, seed) → (outcome,
metrics, wall_s), :func:`run_one`, simulated with ``record_hits=False``; so the metrics are
the same whatever executes it. Executors:

- :class:`InlineExecutor` (``workers=0``): in the calling process, one run at a time;
- :class:`ProcessExecutor` (default): a local :class:`concurrent.futures.ProcessPoolExecutor`
  of ``workers`` processes (default ``os.cpu_count()``), started with ``spawn``;
- :class:`DaskExecutor`: ``dask="local"`` starts a ``dask.distributed.LocalCluster`` of
  ``workers`` single-threaded worker processes listening on 127.0.0.1 only, without a
  dashboard; any other value is the address of a running scheduler to connect to.

:func:`run_batch` starts a process pool's workers before it expands the suite (they import
the simulator and load its compiled kernels meanwhile; a batch with nothing left to run
stops them), skips the runs already in the store, claims each run in the store just
before it is started (so concurrent batches on one file share the work: a run claimed by
another live batch is left to it, and waited for at the end), keeps a bounded number of runs in
flight, commits each result in the parent as it arrives, records a run that raised in the
``errors`` table (and carries on), and shows a progress bar on stderr. Ctrl-C stops the
workers (the runs in flight are lost, not stored), closes the store (every committed row
stays) and re-raises; SIGTERM does the same and raises :class:`BatchInterrupted`. Pool
workers also exit by themselves within a second of their parent's death (a batch killed
with SIGKILL leaves no process behind).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apfnav.errors import ApfnavError, require
from apfnav.experiments.batch.store import Claimant, ClaimRenewer, ResultStore
from apfnav.experiments.suites import load_suite
from apfnav.sim import simulate as sim_loop  # the module: its simulate() is looked up per run

__all__ = [
    "BatchError",
    "BatchInterrupted",
    "BatchSummary",
    "DaskExecutor",
    "InlineExecutor",
    "ProcessExecutor",
    "make_executor",
    "run_batch",
    "run_one",
]

log = logging.getLogger(__name__)

CLAIM_LEASE_S = 120.0
"""Lease of a claim, s: renewed every quarter of it while the batch runs (by a thread, so
a long run keeps its claim); a claim not renewed for this long is taken by another batch
(on this host a claim whose process is gone is taken at once)."""

CLAIM_POLL_S = (0.2, 5.0)
"""First and longest interval, s, between the checks of a batch waiting for runs claimed
by another batch (the interval doubles from the first to the longest)."""


class BatchError(ApfnavError, RuntimeError):
    """A batch cannot run: bad executor option, unreachable scheduler, dead workers."""


class BatchInterrupted(KeyboardInterrupt):
    """The batch received SIGTERM; a :class:`KeyboardInterrupt`, so it is handled as
    Ctrl-C is. ``signum`` is the signal's number."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """While the block runs, SIGTERM raises :class:`BatchInterrupted` in the main thread
    (a second SIGTERM gets the default action). Nothing changes outside the main thread
    or when SIGTERM already has a handler other than the default."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is not signal.SIG_DFL:
        yield
        return

    def handler(signum: int, frame: object) -> None:
        signal.signal(signal.SIGTERM, previous)
        raise BatchInterrupted(signum)

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


# --------------------------------------------------------------------------------------
# one run
# --------------------------------------------------------------------------------------


def run_one(task: tuple[Any, ...]) -> dict[str, Any]:
    """Simulate one run: ``task = (scenario, controller, overrides, seed[, backend])``
    (``backend``: ``"numba"`` or ``"numpy"``, the one the run is keyed by; this process
    switches to it, see :func:`apfnav.control.jit.set_enabled`).

    Returns ``{"ok": True, "outcome", "metrics", "wall_s"}``, or ``{"ok": False, "error",
    "traceback", "wall_s"}`` if the simulation raised (never raises itself).
    """
    scenario, controller, overrides, seed = task[:4]
    backend = task[4] if len(task) > 4 else None
    t0 = time.perf_counter()
    try:
        if backend:
            _use_backend(backend)

        res = sim_loop.simulate(
            scenario, controller, seed=seed, overrides=overrides or None, record_hits=False
        )
    except Exception as exc:  # a failing run is data, not the end of the batch
        return {
            "ok": False,
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(),
            "wall_s": time.perf_counter() - t0,
        }
    return {
        "ok": True,
        "outcome": res.outcome,
        "metrics": dict(res.metrics),
        "wall_s": float(res.wall_s),
    }


def _use_backend(backend: str) -> None:
    """Run the kernels of ``backend`` in this process (a worker follows its batch)."""
    from apfnav.control import jit

    want = backend == "numba"
    if jit.enabled() != want:
        jit.set_enabled(want)


def _task(spec: Any) -> tuple[Any, str, dict[str, Any], int, str]:
    return (spec.scenario, spec.controller, dict(spec.overrides), int(spec.seed),
            str(getattr(spec, "backend", "") or ""))


# --------------------------------------------------------------------------------------
# executors
# --------------------------------------------------------------------------------------


class InlineExecutor:
    """Runs in the calling process, one at a time (``workers=0``; tests, debugging)."""

    name = "inline"
    workers = 1

    def imap_unordered(self, fn: Callable, items: list) -> Iterator[tuple[int, Any]]:
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self) -> None:
        pass

    def terminate(self) -> None:
        """Nothing runs in the background: as :meth:`close`."""
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_ORPHAN_EXIT = 1
"""Exit status of a pool worker whose parent died."""


def _exit_with_parent(poll_s: float = 1.0) -> None:
    """Start a daemon thread that ends this process (``os._exit``) as soon as its parent
    is gone, even in the middle of a run.

    The thread blocks on the parent's sentinel (``multiprocessing.parent_process()``, ready
    when the parent dies) and checks ``os.getppid()`` every ``poll_s`` seconds; it costs
    the runs nothing. Without it a worker outlives a parent killed with SIGKILL forever:
    it holds the write end of its own call-queue pipe, so it never sees EOF.
    """
    import multiprocessing
    from multiprocessing.connection import wait

    parent = multiprocessing.parent_process()
    sentinel = parent.sentinel if parent is not None else None
    ppid = os.getppid()

    def watch() -> None:
        while os.getppid() == ppid:
            if sentinel is None:
                time.sleep(poll_s)
            elif wait([sentinel], timeout=poll_s):
                break
        os._exit(_ORPHAN_EXIT)

    threading.Thread(target=watch, name="apfnav-parent-watch", daemon=True).start()


def _worker_init(warm_up: bool = False) -> None:
    """Pool workers ignore Ctrl-C (the parent decides, and stops them, on an interrupt),
    exit when their parent dies, and keep BLAS to one thread: the pool's processes are
    the parallelism (N workers x a BLAS thread per core oversubscribed the cores and ran
    the reachable descent's products 2x slower; Dask's nanny does the same for its
    workers). With ``warm_up`` they also import the simulator and load its compiled
    kernels (:func:`_warm_up`) before their first run."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _exit_with_parent()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # installed without the cli extra: BLAS keeps its threads
        pass
    else:
        threadpool_limits(limits=1)
    if warm_up:
        _warm_up()


def _warm_up() -> None:
    """Import the simulator and load the ray-cast and controller kernels from numba's
    disk cache (about 2-3 s of a worker's start that its first run would otherwise pay:
    a batch starts its workers before it expands its suite, so this runs meanwhile).
    Never raises: a run that needs something that failed here fails with its own error."""
    try:
        from apfnav.control import jit
        from apfnav.sim import jit_raycast
        from apfnav.sim import simulate as _  # noqa: F401  (the imports a run makes)

        if jit.enabled():
            jit_raycast.warm_up()
            jit.warm_up()
    except Exception:  # noqa: BLE001 - a warm-up is an optimisation only
        log.debug("worker warm-up failed", exc_info=True)


class ProcessExecutor:
    """A local process pool of ``workers`` processes (``spawn`` start method)."""

    name = "processes"

    def __init__(self, workers: int | None = None, *, wait: bool = True,
                 warm_up: bool = False) -> None:
        """``workers`` processes (default: CPUs). ``wait``: return once every worker has
        started (else at once, so the caller's own work overlaps their start; the tasks
        submitted meanwhile queue behind it); ``warm_up``: workers load the simulator's
        kernels first (:func:`_warm_up`)."""
        import functools
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = int(workers or os.cpu_count() or 1)
        self._pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=functools.partial(_worker_init, bool(warm_up)),
        )
        # Start every worker now, with SIGINT ignored from birth (a Ctrl-C during their
        # start-up must not print tracebacks from the children).
        self._started: list | None = None
        try:
            with _sigint_ignored():
                self._started = [self._pool.submit(os.getpid) for _ in range(self.workers)]
            if wait:
                self._wait_started()
        except BaseException:
            self.terminate()
            raise

    def _wait_started(self) -> None:
        """Block until every worker has started (raises BatchError if one died)."""
        from concurrent.futures.process import BrokenProcessPool

        started, self._started = self._started, None
        try:
            for fut in started or ():
                fut.result()
        except BrokenProcessPool as exc:
            raise BatchError(f"a worker process died at its start: {exc}") from None

    def imap_unordered(self, fn: Callable, items: list) -> Iterator[tuple[int, Any]]:
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        # not waiting for the workers' start (with ``wait=False``): the runs queue behind
        # it, claimed now, as they were when the pool was started first
        self._started = None
        limit = 2 * self.workers + 2
        pending: dict[Any, int] = {}
        it = iter(enumerate(items))
        try:
            while True:
                while len(pending) < limit:
                    nxt = next(it, None)
                    if nxt is None:
                        break
                    pending[self._pool.submit(fn, nxt[1])] = nxt[0]
                if not pending:
                    return
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    try:
                        yield i, fut.result()
                    except BrokenProcessPool as exc:
                        raise BatchError(f"a worker process died: {exc}") from None
        finally:
            for fut in pending:
                fut.cancel()

    def close(self) -> None:
        """Let the workers finish their runs and exit (not waited for)."""
        self._pool.shutdown(wait=False, cancel_futures=True)

    def terminate(self, timeout: float = 5.0) -> None:
        """Stop now: drop the queued runs and end the workers (SIGTERM, SIGKILL for those
        still there after ``timeout`` s); their runs in flight are lost."""
        from multiprocessing.connection import wait

        # the pool's own table of its processes, as ProcessPoolExecutor.terminate_workers
        # (Python 3.14) uses it; copied first, shutdown() clears it
        procs = list((self._pool._processes or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        # a sentinel is ready once its process has ended (the pool's thread reaps them)
        pending = {proc.sentinel: proc for proc in procs}
        deadline = time.monotonic() + timeout
        while pending and time.monotonic() < deadline:
            for ended in wait(list(pending), max(0.0, deadline - time.monotonic())):
                del pending[ended]
        for proc in pending.values():
            proc.kill()

    def __enter__(self):
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self.terminate()


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT while child processes are started (they keep ignoring it)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _parent_logs_at(level: int) -> None:
    """Set the stream handlers of this process's ``distributed`` logger to ``level``
    (``LocalCluster`` sets them to its ``silence_logs`` for its lifetime, and restores
    them when it closes)."""
    for handler in logging.getLogger("distributed").handlers:
        if isinstance(handler, logging.StreamHandler):
            handler.setLevel(level)


class DaskExecutor:
    """Runs on Dask: ``address="local"`` starts a loopback-only ``LocalCluster`` of
    ``workers`` single-threaded processes (no dashboard); another address connects to
    that scheduler."""

    name = "dask"

    def __init__(self, address: str = "local", workers: int | None = None) -> None:
        distributed = require("distributed", "batch")
        self._cluster = None
        try:
            if address == "local":
                self.workers = int(workers or os.cpu_count() or 1)
                with _sigint_ignored():  # the worker processes inherit it: Ctrl-C is ours
                    self._cluster = distributed.LocalCluster(
                        n_workers=self.workers,
                        threads_per_worker=1,
                        processes=True,
                        host="127.0.0.1",
                        dashboard_address=None,
                        # the worker processes: CRITICAL (a run's error comes back
                        # through its future; what they log is shutdown chatter: a
                        # heartbeat to a scheduler that stopped first, with a traceback)
                        silence_logs=logging.CRITICAL,
                    )
                _parent_logs_at(logging.ERROR)  # the scheduler here: errors still show
                self._client = distributed.Client(self._cluster)
            else:
                self._client = distributed.Client(address, timeout="10s")
                info = self._client.scheduler_info()
                self.workers = max(
                    1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
                )
        except (OSError, TimeoutError, ValueError) as exc:
            self.close()
            raise BatchError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        self.address = address

    def imap_unordered(self, fn: Callable, items: list) -> Iterator[tuple[int, Any]]:
        from distributed import as_completed

        limit = 2 * self.workers + 2
        it = iter(enumerate(items))
        index: dict[str, int] = {}
        futures = []
        for _ in range(limit):
            nxt = next(it, None)
            if nxt is None:
                break
            f = self._client.submit(fn, nxt[1], pure=False)
            index[f.key] = nxt[0]
            futures.append(f)
        if not futures:
            return
        ac = as_completed(futures)
        try:
            for fut in ac:
                i = index.pop(fut.key)
                result = fut.result()
                fut.release()
                nxt = next(it, None)
                if nxt is not None:
                    f = self._client.submit(fn, nxt[1], pure=False)
                    index[f.key] = nxt[0]
                    ac.add(f)
                yield i, result
        finally:
            with contextlib.suppress(Exception):
                ac.clear()

    def close(self) -> None:
        client = getattr(self, "_client", None)
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close()
        self._cluster = None

    def terminate(self) -> None:
        """Stop now: :meth:`close` (the client's futures, and a local cluster's worker
        processes, go with it)."""
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def make_executor(workers: int | None = None, dask: str | None = None):
    """The executor for the CLI options: ``--dask`` (``local`` or an address) wins,
    ``workers == 0`` runs inline, else a process pool of ``workers`` (default: CPUs)."""
    if workers is not None and (isinstance(workers, bool) or workers < 0):
        raise BatchError(f"--workers: expected an integer >= 0, got {workers!r}")
    if dask is not None:
        if not str(dask).strip():
            raise BatchError("--dask: expected 'local' or a scheduler address, got ''")
        return DaskExecutor(str(dask).strip(), workers or None)
    if workers == 0:
        return InlineExecutor()
    return ProcessExecutor(workers)


# --------------------------------------------------------------------------------------
# the batch
# --------------------------------------------------------------------------------------


@dataclass
class BatchSummary:
    """What a batch did.

    Attributes:
        suite: suite name.
        total: runs in the suite.
        skipped: runs already in the store at the start.
        completed: runs stored by this batch.
        failed: runs that raised (recorded in ``errors``).
        wall_s: wall-clock seconds of the batch (expansion included).
        executor: executor name.
        errors: ``(scenario, label, seed, message)`` of each failed run.
        stale: runs stored under the suite's name that the suite does not produce (other
            worlds, controller settings or seeds: the suite file changed, or an earlier
            apfnav generated different worlds); kept, and counted by ``apfnav report``.
        by_others: runs not stored at the start that another batch on the same file
            stored (or recorded as failed) while this one ran: it had claimed them, and
            this batch left them to it (and waited for them).
        waited_for: ``pid → host`` of the other batches this one waited for.
    """

    suite: str
    total: int
    skipped: int = 0
    completed: int = 0
    failed: int = 0
    wall_s: float = 0.0
    executor: str = ""
    errors: list[tuple[str, str, int, str]] = field(default_factory=list)
    stale: int = 0
    by_others: int = 0
    waited_for: dict[int, str] = field(default_factory=dict)

    @property
    def remaining(self) -> int:
        """Runs neither stored nor failed (non-zero after an interrupt)."""
        return self.total - self.skipped - self.completed - self.failed - self.by_others


def _progress(enabled: bool):
    if not enabled:
        return None
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class RateColumn(ProgressColumn):
        def render(self, task) -> Text:
            speed = task.finished_speed or task.speed
            return Text("-- runs/s" if speed is None else f"{speed:.2f} runs/s")

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        RateColumn(),
        TextColumn("elapsed"),
        TimeElapsedColumn(),
        TextColumn("eta"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=False,
    )


def _claimed_results(ex: Any, store: ResultStore, todo: list, claimant: Claimant,
                     summary: BatchSummary, bar: Any, task_id: Any,
                     db: Any) -> Iterator[tuple[Any, dict[str, Any]]]:
    """``(spec, result)`` of each run of ``todo`` this batch claims and runs.

    The executor pulls the tasks lazily, and each run is claimed just before it is handed
    over: one stored meanwhile by another batch is counted in ``summary.by_others``, one
    claimed by another live batch is put aside. When the pass is over, the runs put aside
    are tried again (polling, :data:`CLAIM_POLL_S`) until each is stored by the other
    batch or claimed and run by this one (its claim released: the other batch failed it,
    stopped or died).
    """
    pending = list(todo)
    poll = CLAIM_POLL_S[0]
    said: set[tuple[int, str]] = set()
    while pending:
        started: list[Any] = []
        busy: list[tuple[Any, tuple[int, str]]] = []

        def feed(specs: list = pending, started: list = started,
                 busy: list = busy) -> Iterator[tuple[Any, ...]]:
            for spec in specs:
                state, other = store.claim(spec, claimant, CLAIM_LEASE_S)
                if state == "claimed":
                    started.append(spec)
                    yield _task(spec)
                elif state in ("stored", "failed"):
                    summary.by_others += 1
                    if bar is not None:
                        bar.update(task_id, advance=1)
                else:
                    busy.append((spec, other))

        for i, result in ex.imap_unordered(run_one, feed()):
            yield started[i], result
        pending = [spec for spec, _ in busy]
        others = sorted({other for _, other in busy})
        for pid, host in others:
            summary.waited_for[pid] = host
        if others and set(others) - said:
            said |= set(others)
            log.warning("%s: waiting for %d runs claimed by another batch (%s)", db,
                        len(pending), ", ".join(f"pid {p} on {h}" for p, h in others))
        if pending and not started:
            time.sleep(poll)
            poll = min(2 * poll, CLAIM_POLL_S[1])
        elif started:
            poll = CLAIM_POLL_S[0]


def run_batch(
    suite: Any,
    db: str | os.PathLike[str],
    *,
    workers: int | None = None,
    dask: str | None = None,
    executor: Any = None,
    progress: bool = True,
    on_result: Callable[[Any, dict[str, Any]], None] | None = None,
) -> BatchSummary:
    """Run every run of ``suite`` not yet in the store ``db``.

    Args:
        suite: a :class:`~apfnav.experiments.suites.Suite` (or any object with ``name`` and
            ``runs()``), a shipped suite name or a suite file path.
        db: the results file (created if missing).
        workers: process-pool size (default ``os.cpu_count()``; 0 = in this process).
        dask: ``"local"`` or a scheduler address (then ``workers`` is the local cluster's
            worker count).
        executor: an executor object instead of ``workers`` / ``dask`` (not closed here).
        progress: show the progress bar on stderr.
        on_result: called as ``on_result(spec, result)`` after each result is stored.

    While it runs (in the main thread), SIGTERM is handled as Ctrl-C, unless the program
    has its own SIGTERM handler: the batch stops and :class:`BatchInterrupted` is raised.

    Raises:
        SuiteError: an invalid suite. BatchError: a bad executor option. StoreError: a
        file that is not a results store. KeyboardInterrupt (Ctrl-C) or BatchInterrupted
        (SIGTERM): after stopping the workers it started and closing the store.
    """
    with sigterm_interrupts():
        return _run_batch(suite, db, workers, dask, executor, progress, on_result)


def _run_batch(
    suite: Any,
    db: str | os.PathLike[str],
    workers: int | None,
    dask: str | None,
    executor: Any,
    progress: bool,
    on_result: Callable[[Any, dict[str, Any]], None] | None,
) -> BatchSummary:
    """:func:`run_batch` (its SIGTERM handling aside)."""
    t0 = time.perf_counter()
    if isinstance(suite, str | os.PathLike):
        suite = load_suite(suite)
    own = executor is None
    if own and workers is not None and (isinstance(workers, bool) or workers < 0):
        raise BatchError(f"--workers: expected an integer >= 0, got {workers!r}")
    # the pool starts (and its workers load the kernels) while the suite is expanded
    early = None
    if own and dask is None and workers != 0:
        early = ProcessExecutor(workers, wait=False, warm_up=True)
    try:
        runs = suite.runs()
        store = ResultStore(Path(db))
    except BaseException:
        if early is not None:
            early.terminate()
        raise
    summary = BatchSummary(suite.name, len(runs))
    try:
        done = store.done_keys(suite.name)
        todo = [r for r in runs if r.key not in done]
        summary.skipped = len(runs) - len(todo)
        summary.stale = len(done - {r.key for r in runs})
        if summary.stale:
            log.warning(
                "warning: %s holds %d runs of suite %r that it does not produce (other worlds, "
                "controller settings or seeds: a changed suite file or an earlier apfnav); "
                "`apfnav report` would count them with this batch's: use another --db",
                db, summary.stale, suite.name,
            )
        if not todo:
            summary.wall_s = time.perf_counter() - t0
            return summary
        ex = early if early is not None else make_executor(workers, dask) if own else executor
        early = None
        summary.executor = getattr(ex, "name", type(ex).__name__)
        bar = _progress(progress)
        claimant = Claimant()
        try:
            with bar if bar is not None else contextlib.nullcontext(), \
                    ClaimRenewer(db, claimant, CLAIM_LEASE_S):
                task_id = None
                if bar is not None:
                    task_id = bar.add_task(f"{suite.name}", total=len(todo))
                for spec, result in _claimed_results(ex, store, todo, claimant, summary,
                                                     bar, task_id, db):
                    if result["ok"]:
                        store.add_run(spec, result["outcome"], result["metrics"], result["wall_s"])
                        summary.completed += 1
                    else:
                        store.add_error(spec, result["error"], result.get("traceback", ""))
                        summary.failed += 1
                        summary.errors.append(
                            (spec.scenario_name, spec.label, spec.seed, result["error"])
                        )
                        log.warning(
                            "run failed: %s %s seed %d: %s",
                            spec.scenario_name,
                            spec.label,
                            spec.seed,
                            result["error"],
                        )
                    if on_result is not None:
                        on_result(spec, result)
                    if bar is not None:
                        desc = suite.name + (
                            f" ({summary.failed} failed)" if summary.failed else ""
                        )
                        bar.update(task_id, advance=1, description=desc)
        except BaseException:
            if own:  # Ctrl-C, SIGTERM, a dead worker: stop the workers now
                ex.terminate()
            raise
        else:
            if own:
                ex.close()
        finally:  # the runs claimed and not stored (interrupted): free for another batch
            with contextlib.suppress(ApfnavError):
                store.release_claims(claimant)
    finally:
        if early is not None:  # not handed over (nothing to run, or an error)
            early.terminate()
        store.close()
        summary.wall_s = time.perf_counter() - t0
    return summary
