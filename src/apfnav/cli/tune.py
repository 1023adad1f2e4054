"""The ``apfnav tune`` command: fit the potential controller's parameters on a suite's
training worlds, then prove the set on its held-out worlds (``docs/tune.md``).

::

    apfnav tune forest-3d-beams --trials 100 --train 0:20 --holdout 20:60 --workers 2
    apfnav tune my-suite.toml --trials 40 --space space.toml --study tune.sqlite --out tune
    apfnav tune clutter-2d --trials 30 --train 0:30 --multi --dask 10.0.0.5:8786

Running it again with the same ``--study`` and a larger ``--trials`` continues the study;
after Ctrl-C (exit 130), SIGTERM (143) or SIGKILL the same command resumes it (the trial
in flight is run again, with the same parameters). ``register(app)`` adds the command to
the main ``apfnav`` app; ``python -m apfnav.cli.tune`` runs it stand-alone. A user error
prints one ``error: ...`` line and exits with status 2.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from apfnav.cli.common import (
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    MAX_WORKERS,
    check_out_dir,
    check_range,
    finish_out_dir,
)
from apfnav.control.limits import MAX_SEED
from apfnav.errors import ApfnavError

__all__ = ["MAX_TRIALS", "main", "register", "tune_cmd"]

MAX_TRIALS = 100_000
"""Most trials a study may be asked for."""

_HELP = (
    "Tune the potential controller on a suite's training worlds (Optuna), then compare the "
    "best set with the designed default and the paper's literal logic on the held-out "
    "worlds.\n\n"
    "The default objective is one scalar J (success first, then collisions, the worst "
    "outcome, never traded for speed, then time and energy index), searched with TPE "
    "and median pruning across chunks of worlds. --multi searches success, time and energy "
    "with NSGA-II instead (Optuna does not prune multi-objective studies: every trial runs "
    "all its worlds). The same seed and trials give the same study with one process; "
    "after Ctrl-C or a kill, the same command resumes it."
)


def tune_cmd(
    suite: Annotated[str, typer.Argument(help="A shipped suite name or a suite file (its "
                                              "\\[tune] table may state the split).")],
    trials: Annotated[int, typer.Option("--trials", "-n", help="Trials the study should "
                                        "hold (complete + pruned); more continues it.")],
    space: Annotated[Path | None, typer.Option("--space", help="Search space (TOML); "
                     "default: the design method's free constants that bear on the "
                     "suite's vehicles.")] = None,
    study: Annotated[Path, typer.Option("--study", help="Study file (Optuna SQLite; "
                     "created, or continued).")] = Path("tune-study.sqlite"),
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created).")
                   ] = Path("tune"),
    multi: Annotated[bool, typer.Option("--multi", help="NSGA-II over success, time and "
                     "energy (no pruning: Optuna does not prune multi-objective "
                     "studies).")] = False,
    train: Annotated[str | None, typer.Option("--train", help="Training world indices "
                     "A:B (index within each generator block; default: the suite's "
                     "\\[tune] table).")] = None,
    holdout: Annotated[str | None, typer.Option("--holdout", help="Held-out world indices "
                       "C:D (default: the suite's, else every world not in training).")
                       ] = None,
    workers: Annotated[int | None, typer.Option("--workers", "-w", help="Worker processes "
                       "for the runs (default: CPU count; 0: in this process).")] = None,
    dask: Annotated[str | None, typer.Option("--dask", help="'local' or a Dask scheduler "
                    "address: the cluster runs each trial's worlds, this process keeps "
                    "the study.")] = None,
    seed: Annotated[int, typer.Option("--seed", help="The study's seed.")] = 0,
    chunks: Annotated[int, typer.Option("--chunks", help="Chunks of training worlds per "
                      "trial (pruning steps).")] = 4,
    no_holdout: Annotated[bool, typer.Option("--no-holdout", help="Skip the held-out "
                          "evaluation (the report has no table).")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No line per trial.")] = False,
) -> None:
    """Tune the potential controller on training worlds; report it on held-out worlds."""
    from apfnav.cli.batch import fail

    try:
        check_range("--trials", trials, 1, MAX_TRIALS, "an integer")
        check_range("--seed", seed, 0, MAX_SEED, "an integer")
        check_range("--chunks", chunks, 1, 1000, "an integer")
        if workers is not None:
            check_range("--workers", workers, 0, MAX_WORKERS, "an integer")
        if workers is not None and dask is not None:
            raise ApfnavError("--dask: give either --workers (a local process pool) or "
                              "--dask (a cluster), not both")
        from apfnav.experiments.tune.run import tune
        from apfnav.experiments.tune.study import trial_line

        def start(info: dict) -> None:
            check_out_dir(out)
            if not quiet:
                names = ", ".join(info["space"].names)
                typer.echo(f"tuning {names} on {info['train']} training worlds "
                           f"({info['split']}; {info['holdout']} held-out worlds); "
                           f"study {study}", err=True)

        def line(t: object) -> None:
            if not quiet:
                typer.echo(trial_line(t, multi), err=True)

        res = tune(suite, trials=trials, study=study, out=out, space=space, multi=multi,
                   workers=workers, dask=dask, train=train, holdout=holdout, seed=seed,
                   chunks=chunks, evaluate_held_out=not no_holdout, on_trial=line,
                   before_work=start)
    except ApfnavError as exc:
        raise fail(exc) from None
    except KeyboardInterrupt as exc:
        from apfnav.experiments.batch.runner import BatchInterrupted

        term = isinstance(exc, BatchInterrupted)
        typer.echo(f"interrupted{f' ({exc})' if term else ''}: the trials told are in "
                   f"{study}; run the same command again to resume", err=True)
        raise typer.Exit(EXIT_TERMINATED if term else EXIT_INTERRUPTED) from None
    s = res.summary
    typer.echo(f"{s.ran} trial{'' if s.ran == 1 else 's'} run ({s.pruned} pruned), "
               f"{s.finished} in {study}; "
               f"{s.runs} runs in {s.wall_s:.1f} s"
               + (f"; re-ran interrupted trial(s) {s.recovered}" if s.recovered else ""),
               err=True)
    if res.holdout:
        from apfnav.experiments.tune.report import HEADS

        widths = [max(len(h), *(len(r.cells()[i]) for r in res.holdout))
                  for i, h in enumerate(HEADS)]
        typer.echo("  ".join(h.ljust(w) for h, w in zip(HEADS, widths, strict=True)))
        for r in res.holdout:
            typer.echo("  ".join(c.ljust(w) for c, w in zip(r.cells(), widths,
                                                             strict=True)))
    manifest = finish_out_dir(out, res.files, "apfnav tune",
                              {"suite": suite, "trials": trials, "study": study,
                               "space": space, "multi": multi, "train": train,
                               "holdout": holdout, "seed": seed, "chunks": chunks})
    typer.echo(f"wrote {len(res.files)} files to {out} (listed in {manifest.name})",
               err=True)


def register(app: typer.Typer) -> None:
    """Add the ``tune`` command to ``app``."""
    app.command("tune", help=_HELP, short_help="Fit the potential controller's parameters "
                "on a suite's training worlds (Optuna); prove them on held-out worlds."
                )(tune_cmd)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m apfnav.cli.tune``); returns the exit status."""
    from apfnav.cli.batch import run_standalone

    return run_standalone(register, "apfnav tune.", argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
