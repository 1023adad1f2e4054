"""The ``apfnav batch`` and ``apfnav report`` commands.

``register(app)`` adds both to a :class:`typer.Typer` app (the main ``apfnav`` command);
``python -m apfnav.cli.batch batch ...`` runs them stand-alone. A user error (bad suite,
bad file, bad option) prints ``error: <file or option>: <what was expected>`` on stderr
(one line per problem: a suite file with several problems gives a line for each, every
one naming the file and the field) and exits with status 2, without a traceback; Ctrl-C
exits with status 130, SIGTERM with 143, after stopping the workers and closing the
results file (the runs already stored stay, and the same command resumes).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from apfnav.cli.common import (
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    MAX_WORKERS,
    check_out_dir,
    check_range,
    check_results_file,
    error_lines,
    finish_out_dir,
    print_feasibility,
    run_command,
)
from apfnav.errors import ApfnavError

__all__ = ["batch", "check_report_inputs", "fail", "main", "register", "report", "run_standalone",
           "run_suite"]


def fail(exc: BaseException) -> typer.Exit:
    """Print ``exc`` (``error: ...``, one line per problem, see :mod:`apfnav.cli.common`);
    the :class:`typer.Exit` (status 2) to raise. The batch and benchmark commands share it."""
    for line in error_lines(exc):
        typer.echo(f"error: {line}", err=True)
    return typer.Exit(EXIT_USAGE)


def batch(
    suite: Annotated[str, typer.Argument(help="A shipped suite name or the path of a suite file.")],
    db: Annotated[
        Path, typer.Option("--db", help="Results file (SQLite; created if missing).")
    ] = Path("results.sqlite"),
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers", "-w", help="Worker processes (default: CPU count; 0: in this process)."
        ),
    ] = None,
    dask: Annotated[
        str | None,
        typer.Option(
            "--dask",
            help="'local' (a loopback LocalCluster) or the address of a running Dask scheduler.",
        ),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Run a suite into a results file; runs already stored are skipped (resume)."""
    run_suite(suite, db, workers=workers, dask=dask, quiet=quiet)


def run_suite(suite: Any, db: Path, *, workers: int | None, dask: str | None,
              quiet: bool) -> Any:
    """Run ``suite`` (a shipped name, a path or a suite object) into ``db`` as the commands
    do: a user error prints ``error: ...`` and exits 2, Ctrl-C exits 130 (SIGTERM 143)
    saying how many runs are stored; at the end, one summary line and the first failures
    on stderr.
    Returns the :class:`~apfnav.experiments.batch.runner.BatchSummary`."""
    from apfnav.experiments.batch.runner import BatchInterrupted, run_batch
    from apfnav.experiments.batch.store import ResultStore

    try:
        if workers is not None:
            check_range("--workers", workers, 0, MAX_WORKERS, "an integer")
        if isinstance(suite, str | os.PathLike):
            from apfnav.experiments.suites import load_suite

            suite = load_suite(suite)
        with ResultStore(db):  # a file that is not a results file fails before the warnings
            pass
        if hasattr(suite, "scenarios"):
            print_feasibility(sc for _, sc, _ in suite.scenarios())
        else:  # a BARN suite: its runs name the scenarios
            print_feasibility({r.scenario_hash: r.scenario for r in suite.runs()}.values())
        summary = run_batch(suite, db, workers=workers, dask=dask, progress=not quiet)
    except ApfnavError as exc:
        raise fail(exc) from None
    except KeyboardInterrupt as exc:
        try:
            with ResultStore(db, create=False) as store:
                stored = f"{store.count()} runs stored in {db}"
        except ApfnavError:
            stored = f"nothing stored in {db}"
        term = isinstance(exc, BatchInterrupted)
        how = f"interrupted ({exc})" if term else "interrupted"
        typer.echo(f"{how}: {stored}; run the same command again to resume", err=True)
        raise typer.Exit(EXIT_TERMINATED if term else EXIT_INTERRUPTED) from None
    rate = summary.completed / summary.wall_s if summary.wall_s > 0 else 0.0
    typer.echo(
        f"{summary.suite}: {summary.total} runs: {summary.skipped} already stored, "
        f"{summary.completed} done, {summary.failed} failed in {summary.wall_s:.1f} s "
        f"({rate:.2f} runs/s) -> {db}",
        err=True,
    )
    if summary.by_others or summary.waited_for:
        who = ", ".join(f"pid {pid} on {host}" for pid, host in sorted(summary.waited_for.items()))
        waited = f", claimed by another batch ({who}) and waited for" if who else ""
        typer.echo(f"{summary.by_others} runs done by another batch on the same file{waited}",
                   err=True)
    for scenario, label, seed, message in summary.errors[:10]:
        typer.echo(f"failed: {scenario} / {label} / seed {seed}: {message}", err=True)
    if len(summary.errors) > 10:
        typer.echo(f"... and {len(summary.errors) - 10} more (see the errors table)", err=True)
    return summary


def report(
    db: Annotated[Path, typer.Argument(help="Results file written by 'apfnav batch'.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created).")] = Path(
        "report"
    ),
    reference: Annotated[
        str | None,
        typer.Option(
            "--reference",
            help="Controller label the ratios refer to (default: "
            "sequential if present, else plain).",
        ),
    ] = None,
) -> None:
    """Summarise a results file: a markdown table (printed, and report.md), figures,
    Parquet and CSV."""
    from apfnav.experiments.batch.report import write_report

    try:
        check_results_file(db)
        check_report_inputs(db, reference)
        check_out_dir(out)
        rep = write_report(db, out, reference=reference)
    except (ApfnavError, OSError) as exc:
        raise fail(exc) from None
    typer.echo(rep.table, nl=False)
    if rep.errors:
        typer.echo(f"{rep.errors} run(s) raised an error; see {out / 'report.md'}", err=True)
    manifest = finish_out_dir(out, rep.files, "apfnav report",
                              {"db": db, "reference": reference})
    typer.echo(f"wrote {len(rep.files)} files to {out} (listed in {manifest.name})", err=True)


def check_report_inputs(db: Path, reference: str | None) -> None:
    """What :func:`~apfnav.experiments.batch.report.write_report` would reject after
    creating the output directory (``--reference`` naming no stored controller), checked
    before it is created, so a mistyped option leaves nothing behind (a results file with
    no runs is reported by ``write_report``, after the ``--out`` checks).

    Raises:
        ReportError: as ``write_report``.
    """
    from apfnav.experiments.batch.report import ReportError
    from apfnav.experiments.batch.store import ResultStore

    with ResultStore(db, create=False) as store:
        labels = {str(label) for (label,) in store.execute("SELECT DISTINCT label FROM runs")}
    if labels and reference is not None and reference not in labels:
        raise ReportError(
            f"--reference: no controller labelled {reference!r} in the results "
            f"(have: {', '.join(sorted(labels))})"
        )


def register(app: typer.Typer) -> None:
    """Add the ``batch`` and ``report`` commands to ``app``."""
    app.command("batch")(batch)
    app.command("report")(report)


def run_standalone(register_fn, help_text: str, argv: list[str] | None = None) -> int:
    """Run the commands ``register_fn`` adds as a stand-alone program; the exit status
    (errors printed as by the ``apfnav`` command, see :mod:`apfnav.cli.common`)."""
    app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, help=help_text)
    register_fn(app)
    return run_command(typer.main.get_command(app), argv, "apfnav")


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m apfnav.cli.batch``); returns the exit status."""
    return run_standalone(register, "apfnav batch runs and reports.", argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
