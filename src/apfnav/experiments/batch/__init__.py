"""Experiments at scale: run suites on a process pool or Dask into a SQLite results store,
then report (markdown, figures, Parquet / CSV).

>>> from apfnav.experiments.batch import run_batch, write_report
>>> summary = run_batch("forest-3d", "results.sqlite", workers=2)   # doctest: +SKIP
>>> rep = write_report("results.sqlite", "report")                  # doctest: +SKIP

Command line: ``apfnav batch SUITE --db results.sqlite [--workers N] [--dask local|ADDRESS]``
and ``apfnav report results.sqlite [--out DIR] [--reference NAME]`` (see ``docs/batch.md``).
"""

from __future__ import annotations

from apfnav.experiments.batch.report import Report, summarize, wilson_interval, write_report
from apfnav.experiments.batch.runner import (
    BatchError,
    BatchInterrupted,
    BatchSummary,
    DaskExecutor,
    InlineExecutor,
    ProcessExecutor,
    make_executor,
    run_batch,
    run_one,
)
from apfnav.experiments.batch.store import ResultStore, StoreError

__all__ = [
    "BatchError",
    "BatchInterrupted",
    "BatchSummary",
    "DaskExecutor",
    "InlineExecutor",
    "ProcessExecutor",
    "Report",
    "ResultStore",
    "StoreError",
    "make_executor",
    "run_batch",
    "run_one",
    "summarize",
    "wilson_interval",
    "write_report",
]
