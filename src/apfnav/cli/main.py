"""The ``apfnav`` command (the ``cli`` extra: typer, rich, pyarrow, matplotlib).

::

    apfnav scenarios                         built-in scenarios
    apfnav validate FILE...                  check scenario files (exit 2 on a problem)
    apfnav run SCENARIO [--controller ...] [--seed N] [--out DIR] [--json]
    apfnav compare SCENARIO [--controllers a,b] [--out DIR]
    apfnav field SCENARIO [--out FILE]       the potential field (Figure 1)
    apfnav view SCENARIO [--controllers a,b] [--out FILE.html]   the run in the browser
    apfnav reproduce [--out DIR]             the paper's simulations, figures, verdicts

Conventions: results go to stdout, messages and progress to stderr; a user mistake
(unknown scenario, missing file, bad option value) prints one line per problem on
stderr, ``error: <file, option or argument>: <what was expected, what was got>`` (see
:mod:`apfnav.cli.common`), and exits with code 2, never a traceback (an internal error
exits with 1, its traceback shown only with ``APFNAV_DEBUG=1``); Ctrl-C exits with 130
and leaves no half-written file (every file is written to a temporary name and
renamed). Heavy modules (the simulator, matplotlib) are imported inside the commands,
so ``apfnav --help`` is fast.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from apfnav import __version__
from apfnav.cli.common import (
    EXIT_USAGE,
    PREFIX,
    check_out_dir,
    check_out_file,
    finish_out_dir,
    print_feasibility,
    run_command,
)
from apfnav.control.limits import MAX_SEED
from apfnav.sim.metrics import METRIC_KEYS

__all__ = ["app", "main"]

JSON_KEYS = ("scenario", "controller", "seed", *METRIC_KEYS)
"""Keys of the object ``apfnav run --json`` prints."""

app = typer.Typer(
    name="apfnav",
    help="Potential-method obstacle avoidance for autonomous robots: simulate the paper's "
         "scenarios, compare controllers, draw the potential field, reproduce the paper.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


# --------------------------------------------------------------------------- helpers


def _stdout():
    from rich.console import Console

    return Console(highlight=False)


def _stderr():
    from rich.console import Console

    return Console(stderr=True, highlight=False)


def _note(message: str) -> None:
    """A message for the user (stderr, so stdout stays machine-readable)."""
    print(message, file=sys.stderr)


def _controllers() -> tuple[str, ...]:
    from apfnav.sim.controllers import names

    return names()


def _user_modules_importable() -> None:
    """A user's ``package.module:factory`` is imported from the Python path; the current
    directory is searched last (as ``python -m`` would), so a module beside the user's
    files works from the console script too."""
    import os

    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)


def _check_controller(name: str, option: str = "--controller", dimension: int | None = None
                      ) -> str:
    """``name`` if it is a registered controller or a ``package.module:factory`` that
    imports (and runs in ``dimension``, when given); else a usage error."""
    from apfnav.errors import ConfigError
    from apfnav.sim.controllers import resolve

    if ":" not in name and name not in _controllers():
        raise typer.BadParameter(
            f"expected one of {', '.join(_controllers())} or package.module:factory, "
            f"got {name!r}", param_hint=f"'{option}'")
    try:
        entry = resolve(name)
    except ConfigError as exc:
        raise typer.BadParameter(str(exc).removeprefix("controller: "),
                                 param_hint=f"'{option}'") from None
    if dimension is not None and not entry.supports(dimension):
        need = " or ".join(f"{d}D" for d in entry.dimensions)
        raise typer.BadParameter(
            f"{name!r} needs a {need} scenario, got a {dimension}D one",
            param_hint=f"'{option}'")
    return name


def _default_reference(dimension: int) -> str:
    """The registered reference of highest rank that runs in ``dimension`` (sequential in
    3D, plain in 2D)."""
    from apfnav.sim.controllers import get, reference_order

    return next(n for n in reference_order() if get(n).supports(dimension))


def _load(scenario: str):
    from apfnav.scenarios import load_scenario

    return load_scenario(scenario)


def _esc(text: Any) -> str:
    """``text`` with rich markup characters escaped (names and paths are user data)."""
    from rich.markup import escape

    return escape(str(text))


def _fmt(value: Any, unit: str = "", digits: int = 2) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}{unit}"
    return f"{value}{unit}"


def _metrics_object(result: Any) -> dict[str, Any]:
    from apfnav.io import to_jsonable

    m = result.metrics
    obj = {"scenario": result.scenario.name, "controller": result.controller,
           "seed": int(result.seed)}
    for key in JSON_KEYS[3:]:
        obj[key] = m.get(key)
    return to_jsonable(obj)


def _print_summary(result: Any) -> None:
    from rich.table import Table

    m = result.metrics
    t = Table(title=_esc(f"{result.scenario.name}: {result.controller} (seed {result.seed})"),
              show_header=True)
    t.add_column("metric", no_wrap=True)
    t.add_column("value", justify="right", no_wrap=True)
    t.add_row("outcome", _esc(result.outcome))
    t.add_row("success", _fmt(m["success"]))
    t.add_row("collided", _fmt(m["collided"]))
    t.add_row("time \\[s]", _fmt(m["time_s"], digits=1))
    t.add_row("path length \\[m]", _fmt(m["path_length_m"], digits=1))
    t.add_row("energy index", _fmt(m["energy_index"]))
    t.add_row("min clearance \\[m]", _fmt(m["min_clearance_m"]))
    t.add_row("escapes", _fmt(m["escapes"]))
    t.add_row("wall time \\[s]", _fmt(result.wall_s))
    _stdout().print(t)


def _write_run(result: Any, out: Path, dpi: float) -> list[Path]:
    from apfnav.experiments.reproduce import result_row
    from apfnav.io import write_csv, write_json, write_parquet

    cols = result.trajectory.columns()
    files = [write_csv(out / "trajectory.csv", cols),
             write_parquet(out / "trajectory.parquet", cols)]
    meta = _metrics_object(result)
    meta.update({k: v for k, v in result_row(result).items() if k not in meta})
    meta["wall_s"] = round(float(result.wall_s), 4)
    meta["scenario_hash"] = result.scenario.scenario_hash()
    files.append(write_json(out / "metrics.json", meta))
    result.plot(out / "path.png", dpi=dpi)
    files.append(out / "path.png")
    if result.scenario.dimension == 3:
        from apfnav.plots.view3d import plot_paths_3d

        plot_paths_3d([result], out / "path3d.png", dpi=dpi)
        files.append(out / "path3d.png")
    return files


def _check_html(path: Path, option: str) -> None:
    """Before any simulation: plotly importable (else one line naming the ``view``
    extra) and ``path`` writable."""
    from apfnav.plots.html import require_plotly

    require_plotly()
    check_out_file(path, option)


def _write_html(results: list[Any], path: Path) -> None:
    """The browser view of ``results`` (simulated with ``record=True``) to ``path``."""
    from apfnav.plots.html import write_html

    write_html(results, path)
    _note(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB; open it in a browser)")


HTML_HELP = ("Also write the run as one self-contained interactive HTML page (3D view, "
             "time slider; opens offline; needs the view extra).")


def _version(value: bool) -> None:
    if value:
        print(f"apfnav {__version__}")
        raise typer.Exit(0)


# --------------------------------------------------------------------------- commands


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """Potential-method obstacle avoidance (apfnav)."""
    _user_modules_importable()


@app.command("scenarios")
def scenarios_cmd() -> None:
    """List the built-in scenarios with a one-line description."""
    from rich.table import Table

    from apfnav.scenarios import builtin_scenarios

    t = Table(show_header=True, box=None)
    t.add_column("name", style="bold", no_wrap=True)
    t.add_column("description")
    for name, desc in builtin_scenarios().items():
        t.add_row(_esc(name), _esc(desc))
    _stdout().print(t)


@app.command("validate")
def validate_cmd(
    files: Annotated[list[Path], typer.Argument(help="Scenario TOML files to check.")],
) -> None:
    """Check scenario files: one line per problem (file: field: message) on stderr.

    Exit code 0 if every file is valid, 2 otherwise.
    """
    from apfnav.scenarios import validate_files

    bad = 0
    for path, problems in validate_files([str(f) for f in files]):
        if not problems:
            print(f"{path}: ok")
            continue
        bad += 1
        for field, message in problems:
            _note(f"{PREFIX}{path}: {field}: {message}" if field
                  else f"{PREFIX}{path}: {message}")
    if bad:
        raise typer.Exit(EXIT_USAGE)


@app.command("run")
def run_cmd(
    scenario: Annotated[str, typer.Argument(help="Built-in scenario name or TOML file.")],
    controller: Annotated[str, typer.Option(
        "--controller", "-c", help="potential, sequential (3D only), plain, another "
        "registered controller, or a user's package.module:factory.")] = "potential",
    seed: Annotated[int, typer.Option(
        min=0, max=MAX_SEED, help="Seed of the sensor's randomness.")] = 0,
    out: Annotated[Path | None, typer.Option(
        help="Write trajectory.csv, trajectory.parquet, metrics.json, path.png (and "
             "path3d.png for a 3D scenario) here.")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print the metrics as one JSON object (and nothing else) on stdout.",
    )] = False,
    dpi: Annotated[float, typer.Option(min=10, max=600, help="Figure resolution.")] = 150,
    html: Annotated[Path | None, typer.Option("--html", help=HTML_HELP)] = None,
    record_every: Annotated[int, typer.Option(
        "--record-every", min=1, max=10**9,
        help="Keep one trajectory row every N control steps, plus the first, the last and "
             "every mode change (for long runs; the metrics use every step).")] = 1,
) -> None:
    """Simulate one scenario with one controller and print its metrics."""
    from apfnav.sim.simulate import simulate

    _check_controller(controller)
    sc = _load(scenario)
    print_feasibility([sc])  # the design's warnings, before any run
    _check_controller(controller, dimension=sc.dimension)
    if out is not None:
        check_out_dir(out)
    if html is not None:
        _check_html(html, "--html")
    result = simulate(sc, controller, seed, record=html is not None,
                      record_every=record_every)
    if html is not None:
        _write_html([result], html)
    if out is not None:
        files = _write_run(result, out, dpi)
        for f in files:
            _note(f"wrote {f}")
        finish_out_dir(out, files, "apfnav run", {
            "scenario": scenario, "controller": controller, "seed": seed, "dpi": dpi,
            "record_every": record_every}, echo=True)
    if as_json:
        sys.stdout.write(json.dumps(_metrics_object(result)) + "\n")
    else:
        _print_summary(result)


def _compare_table(results: list[Any]):
    from rich.table import Table

    t = Table(title=_esc(f"{results[0].scenario.name}: controllers compared"),
              show_header=True)
    for col, just in (("controller", "left"), ("outcome", "left"), ("time \\[s]", "right"),
                      ("energy index", "right"), ("path \\[m]", "right"),
                      ("clearance \\[m]", "right"), ("escapes", "right")):
        t.add_column(col, justify=just, no_wrap=just == "left")
    for r in results:
        m = r.metrics
        t.add_row(_esc(r.controller), _esc(r.outcome), _fmt(m["time_s"], digits=1),
                  _fmt(m["energy_index"]), _fmt(m["path_length_m"], digits=1),
                  _fmt(m["min_clearance_m"]), _fmt(m["escapes"]))
    return t


@app.command("compare")
def compare_cmd(
    scenario: Annotated[str, typer.Argument(help="Built-in scenario name or TOML file.")],
    controllers: Annotated[str | None, typer.Option(
        help="Comma-separated controllers: registered names or package.module:factory "
             "(default: potential,sequential in 3D, potential,plain in 2D).")] = None,
    seed: Annotated[int, typer.Option(
        min=0, max=MAX_SEED, help="Seed of the sensor's randomness.")] = 0,
    out: Annotated[Path | None, typer.Option(
        help="Write compare.png (paths), time.png, energy.png and compare.csv here.")] = None,
    dpi: Annotated[float, typer.Option(min=10, max=600, help="Figure resolution.")] = 150,
    html: Annotated[Path | None, typer.Option("--html", help=HTML_HELP)] = None,
) -> None:
    """Run several controllers on one scenario and compare them."""
    from apfnav.sim.simulate import simulate

    sc = _load(scenario)
    print_feasibility([sc])  # the design's warnings, before any run
    if controllers is None:
        names = ["potential", _default_reference(sc.dimension)]
    else:
        names = [c.strip() for c in controllers.split(",") if c.strip()]
        if not names:
            raise typer.BadParameter("expected at least one controller name",
                                     param_hint="'--controllers'")
        for n in names:
            _check_controller(n, "--controllers", sc.dimension)
        if len(set(names)) != len(names):
            raise typer.BadParameter(f"controller listed twice in {controllers!r}",
                                     param_hint="'--controllers'")
    if out is not None:
        check_out_dir(out)
    if html is not None:
        _check_html(html, "--html")
    results = [simulate(sc, n, seed, record=html is not None) for n in names]
    _stdout().print(_compare_table(results))
    if html is not None:
        _write_html(results, html)
    if out is not None:
        from apfnav.experiments.reproduce import ROW_KEYS, result_row
        from apfnav.io import write_rows_csv
        from apfnav.plots.bars import plot_bars
        from apfnav.plots.paths import plot_paths

        rows = [result_row(r) for r in results]
        plot_paths(results, out / "compare.png", dpi=dpi)
        plot_bars(rows, "time_s", out / "time.png", dpi=dpi,
                  title=f"{sc.name}: time required to reach the goal")
        plot_bars(rows, "energy_index", out / "energy.png", dpi=dpi,
                  title=f"{sc.name}: energy index (actuator travel)")
        files = [out / "compare.png", out / "time.png", out / "energy.png",
                 write_rows_csv(out / "compare.csv", rows, ROW_KEYS)]
        for f in files:
            _note(f"wrote {f}")
        finish_out_dir(out, files, "apfnav compare", {
            "scenario": scenario, "controllers": names, "seed": seed, "dpi": dpi},
            echo=True)


@app.command("field")
def field_cmd(
    scenario: Annotated[str, typer.Argument(help="Built-in scenario name or TOML file.")],
    out: Annotated[Path | None, typer.Option(
        help="Output image (default: <scenario>-field.png).")] = None,
    z: Annotated[float | None, typer.Option(
        "--z",
        help="Height of the horizontal slice of a 3D scenario, m (default: start z); "
             "finite, within the scenario's heights (start, goal, obstacles) widened by "
             "the sensor range. Not for a 2D scenario.",
    )] = None,
    seed: Annotated[int, typer.Option(min=0, max=MAX_SEED, help="Seed of the path's run.")] = 0,
    dpi: Annotated[float, typer.Option(min=10, max=600, help="Figure resolution.")] = 150,
) -> None:
    """Draw the potential field with -grad P arrows and a potential-method path (Fig. 1)."""
    from apfnav.errors import InputError
    from apfnav.plots.field import check_slice_z, plot_field

    sc = _load(scenario)
    z = check_slice_z(sc, z, "--z")  # before the simulation
    path = out if out is not None else Path(f"{sc.name}-field.png")
    check_out_file(path)
    try:
        plot_field(sc, path, z=z, seed=seed, dpi=dpi)
    except InputError as exc:  # the slice is solid: name the option as typed
        text = str(exc)
        raise InputError(f"--{text}" if text.startswith("z: ") else text) from None
    _note(f"wrote {path}")


@app.command("view")
def view_cmd(
    scenario: Annotated[str, typer.Argument(help="Built-in scenario name or TOML file.")],
    controllers: Annotated[str, typer.Option(
        help="Comma-separated controllers: registered names or package.module:factory.",
    )] = "potential",
    seed: Annotated[int, typer.Option(
        min=0, max=MAX_SEED, help="Seed of the sensor's randomness.")] = 0,
    out: Annotated[Path | None, typer.Option(
        help="Output page (default: <scenario>.html).")] = None,
) -> None:
    r"""Simulate and write one self-contained HTML page to explore the runs in a browser.

    The world in 3D (2D worlds flat), each controller's path and a time slider.

    At each time: the beams, the detections, the stored coordinates, the direction.

    The metrics beside. Opens offline. Needs the view extra: pip install "apfnav\[view]".
    """
    from apfnav.sim.simulate import simulate

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    if not names:
        raise typer.BadParameter("expected at least one controller name",
                                 param_hint="'--controllers'")
    if len(set(names)) != len(names):
        raise typer.BadParameter(f"controller listed twice in {controllers!r}",
                                 param_hint="'--controllers'")
    for n in names:
        _check_controller(n, "--controllers")
    sc = _load(scenario)
    print_feasibility([sc])  # the design's warnings, before any run
    for n in names:
        _check_controller(n, "--controllers", sc.dimension)
    path = out if out is not None else Path(f"{sc.name}.html")
    _check_html(path, "--out")
    results = [simulate(sc, n, seed, record=True) for n in names]
    _stdout().print(_compare_table(results))
    _write_html(results, path)


@app.command("reproduce")
def reproduce_cmd(
    out: Annotated[Path, typer.Option(help="Output directory.")] = Path("apfnav-results"),
    seed: Annotated[int, typer.Option(min=0, max=MAX_SEED, help="Seed of the simulations.")] = 0,
    dpi: Annotated[float, typer.Option(min=10, max=600, help="Figure resolution.")] = 150,
) -> None:
    """Run the paper's three simulations; write Figures 1, 4-8, results.csv and results.md."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from apfnav.plots.reproduce import reproduce

    check_out_dir(out)
    with Progress(TextColumn("{task.description:<40}"), BarColumn(),
                  TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                  console=_stderr()) as prog:
        task = prog.add_task("starting", total=None)

        def progress(done: int, total: int, label: str) -> None:
            prog.update(task, completed=done, total=total, description=label)

        report = reproduce(out, progress, seed=seed, dpi=dpi)
    manifest = finish_out_dir(out, report.files, "apfnav reproduce", {"seed": seed, "dpi": dpi})
    t = Table(title="The paper's claims", show_header=True)
    t.add_column("claim")
    t.add_column("verdict")
    for c in report.claims:
        t.add_row(f"({c.key}) {c.title}",
                  "[green]reproduced[/]" if c.reproduced else "[red]NOT reproduced[/]")
    _stdout().print(t)
    _note(f"wrote {len(report.files)} files to {report.out_dir} in {report.wall_s:.1f} s "
          f"(see {report.out_dir / 'results.md'}; listed in {manifest.name})")


# --------------------------------------------------------------------------- entry point


def _register_extensions() -> None:
    """Add the experiment commands (``batch``, ``report``, ``barn``) kept in their packages."""
    from apfnav.cli.batch import register as register_batch

    register_batch(app)
    from apfnav.cli.identify import register as register_identify

    register_identify(app)
    from apfnav.cli.design import register as register_design

    register_design(app)
    from apfnav.cli.tune import register as register_tune

    register_tune(app)
    try:
        from apfnav.cli.barn import register as register_barn
    except ImportError:  # pragma: no cover - the benchmark package is optional
        return
    register_barn(app)


_register_extensions()


def main(argv: list[str] | None = None) -> int:
    """Run the ``apfnav`` command with ``argv`` (default: ``sys.argv[1:]``); the exit code."""
    return run_command(typer.main.get_command(app), argv, "apfnav")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
