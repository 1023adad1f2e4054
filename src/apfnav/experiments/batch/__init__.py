"""Experiments at scale: run suites on a process pool or Dask into a SQLite results store,
then report (markdown, figures, Parquet / CSV).

>>> from apfnav.experiments.batch import run_batch, write_report
>>> summary = run_batch("forest-3d", "results.sqlite", workers=2)   # doctest: +SKIP
>>> rep = write_report("results.sqlite", "report")                  # doctest: +SKIP

Command line: ``apfnav batch SUITE --db results.sqlite [--workers N] [--dask local|ADDRESS]``
and ``apfnav report results.sqlite [--out DIR] [--reference NAME]`` (see ``docs/batch.md``).
"""

from __future__ import annotations

from typing import Any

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

#: name → the module that defines it. The modules load on first use: importing one of
#: them (``apfnav.experiments.batch.store``, say) runs this file without loading the
#: others, so the benchmark modules built on the runner and the store can be imported
#: by the report, which includes their section.
_LAZY = {
    "Report": "report",
    "summarize": "report",
    "wilson_interval": "report",
    "write_report": "report",
    "BatchError": "runner",
    "BatchInterrupted": "runner",
    "BatchSummary": "runner",
    "DaskExecutor": "runner",
    "InlineExecutor": "runner",
    "ProcessExecutor": "runner",
    "make_executor": "runner",
    "run_batch": "runner",
    "run_one": "runner",
    "ResultStore": "store",
    "StoreError": "store",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
