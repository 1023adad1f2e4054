"""The ``apfnav barn`` and ``apfnav barn-report`` commands.

``register(app)`` adds both to a :class:`typer.Typer` app (the main ``apfnav`` command);
``python -m apfnav.cli.barn barn ...`` runs them stand-alone.

- ``apfnav barn [--worlds 0-299] [--controllers potential,paper,plain]
  [--seeds 0] [--db barn.sqlite] [--workers N] [--dask local|ADDRESS] [--quiet]`` runs the
  BARN worlds through the batch machinery (results store, resume, process pool or Dask)
  and prints the BARN table of the worlds, controllers and seeds asked for;
- ``apfnav barn-report DB [--out barn-report] [--no-gallery] [--controllers ...]
  [--limit N] [--workers N]`` writes ``barn.md`` (the table beside the published DWA
  results) and the failure gallery (a PNG per failed run).

A user error (bad world list, unknown controller, a file that is not a results store)
prints one line ``error: <file or option>: <what was expected>`` on stderr and exits
with status 2; Ctrl-C exits with 130 after closing the results file (the same command
resumes).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Annotated

import typer

from apfnav.cli.batch import fail, run_standalone, run_suite
from apfnav.cli.common import (
    MAX_WORKERS,
    check_out_dir,
    check_range,
    check_results_file,
    finish_out_dir,
)
from apfnav.errors import ApfnavError, ConfigError

__all__ = ["barn", "barn_report", "main", "parse_seeds", "register"]

_DEFAULT_CONTROLLERS = "potential,paper,plain"


def parse_seeds(text: str) -> tuple[int, ...]:
    """Seeds from ``"0"``, ``"0-4"``, ``"0,3,7"`` (sorted, distinct, in [0, MAX_SEED], at
    most MAX_SEEDS of them)."""
    from apfnav.scenarios.bounds import MAX_SEED, MAX_SEEDS

    out: set[int] = set()
    for part in str(text).split(","):
        m = re.fullmatch(r"\s*(\d+)(?:\s*-\s*(\d+))?\s*", part)
        if not m:
            raise ConfigError(f"--seeds: expected e.g. 0 or 0-4 or 0,3,7, got {text!r}")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise ConfigError(f"--seeds: range {part.strip()!r} runs backwards")
        check_range("--seeds", hi, 0, MAX_SEED, "seeds")
        if hi - lo + 1 > MAX_SEEDS:  # before the range is built
            raise ConfigError(f"--seeds: expected at most {MAX_SEEDS} seeds, got "
                              f"{hi - lo + 1} ({part.strip()!r})")
        out.update(range(lo, hi + 1))
        if len(out) > MAX_SEEDS:
            raise ConfigError(f"--seeds: expected at most {MAX_SEEDS} seeds, got more "
                              f"({text!r})")
    return tuple(sorted(out))


def barn(
    worlds: Annotated[
        str, typer.Option("--worlds", help="Worlds to run: 0-299, 5, or 0,6,12-20.")
    ] = "0-299",
    controllers: Annotated[
        str,
        typer.Option("--controllers", "-c",
                     help="Comma-separated controller labels: potential (the paper's "
                          "logic designed for the robot and its LiDAR), paper (the paper's "
                          "literal logic), plain, or another registered controller or "
                          "package.module:factory."),
    ] = _DEFAULT_CONTROLLERS,
    seeds: Annotated[
        str, typer.Option("--seeds", help="Seeds of the LiDAR noise: 0, 0-4 or 0,3.")
    ] = "0",
    db: Annotated[
        Path, typer.Option("--db", help="Results file (SQLite; created if missing).")
    ] = Path("barn.sqlite"),
    workers: Annotated[
        int | None,
        typer.Option("--workers", "-w",
                     help="Worker processes (default: CPU count; 0: in this process)."),
    ] = None,
    dask: Annotated[
        str | None,
        typer.Option("--dask",
                     help="'local' (a loopback LocalCluster) or a Dask scheduler address."),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Run the BARN benchmark (300 worlds, unicycle, 2D LiDAR) into a results file and
    print its table; runs already stored are skipped (resume)."""
    from apfnav.experiments.batch.store import ResultStore
    from apfnav.experiments.benchmarks.barn import barn_suite
    from apfnav.experiments.benchmarks.barn_report import (
        barn_table,
        reference_stats,
        summarize_barn,
    )

    try:
        suite = barn_suite(worlds, controllers, parse_seeds(seeds))
    except ApfnavError as exc:
        raise fail(exc) from None
    run_suite(suite, db, workers=workers, dask=dask, quiet=quiet)
    with ResultStore(db, create=False) as store:
        rows = store.rows(suite.name)
    wanted = {(h, lab, sd) for h, lab, sd in
              ((r.scenario_hash, r.label, r.seed) for r in suite.runs())}
    rows = [r for r in rows if (r["scenario_hash"], r["label"], r["seed"]) in wanted]
    stats = summarize_barn(rows)
    ref = reference_stats(suite.worlds)
    typer.echo(barn_table(stats + ([ref] if ref else [])), nl=False)


def barn_report(
    db: Annotated[Path, typer.Argument(help="Results file written by 'apfnav barn'.")],
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Output directory (created).")
    ] = Path("barn-report"),
    gallery: Annotated[
        bool, typer.Option("--gallery/--no-gallery", help="Draw every failed run.")
    ] = True,
    controllers: Annotated[
        str | None,
        typer.Option("--controllers", "-c",
                     help="Gallery of these labels only (comma-separated; default all)."),
    ] = None,
    limit: Annotated[
        int | None, typer.Option("--limit", help="At most N gallery figures per controller.")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", "-w", help="Processes re-running the failed runs (0: here)."),
    ] = None,
) -> None:
    """The BARN table beside the published DWA results (barn.md, printed) and the
    failure gallery."""
    from apfnav.experiments.benchmarks.barn_report import check_barn_labels, write_barn_report

    labels = None
    if controllers is not None:
        labels = [c.strip() for c in controllers.split(",") if c.strip()]
    if limit is not None and limit < 0:
        raise fail(ConfigError(f"--limit: expected an integer >= 0, got {limit}"))
    try:
        if workers is not None:
            check_range("--workers", workers, 0, MAX_WORKERS, "an integer")
        check_results_file(db)
        check_barn_labels(db, labels)
        check_out_dir(out)
        rep = write_barn_report(db, out, gallery=gallery, labels=labels, limit=limit,
                                workers=workers)
    except (ApfnavError, OSError) as exc:
        raise fail(exc) from None
    typer.echo(rep.markdown, nl=False)
    manifest = finish_out_dir(out, rep.files, "apfnav barn-report", {
        "db": db, "gallery": gallery, "controllers": labels, "limit": limit})
    typer.echo(f"wrote {len(rep.files)} files to {out} (listed in {manifest.name})", err=True)


def register(app: typer.Typer) -> None:
    """Add the ``barn`` and ``barn-report`` commands to ``app``."""
    app.command("barn")(barn)
    app.command("barn-report")(barn_report)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m apfnav.cli.barn``); the exit status."""
    return run_standalone(register, "apfnav on the BARN benchmark.", argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
