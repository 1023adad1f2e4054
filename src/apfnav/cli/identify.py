"""The ``apfnav identify`` command: a vehicle profile from manoeuvring trials.

::

    apfnav identify --vehicle auv [--out DIR]                  fly the trials in the simulator
    apfnav identify --log trials.csv --hull-radius 0.5 [--out DIR]    fit a recorded log

writes into DIR (default ``apfnav-identify``):

* ``profile.toml``: the :class:`~apfnav.control.profiles.VehicleProfile` (``[profile]``,
  SI units, angles in degrees in keys ending ``_deg``) and what the fit found
  (``[identification]``: both turning radii, the step response, the Nomoto check on the
  zig-zag, every overshoot and pitch step, notes on assumed facts);
* ``trials.png``: the trial report (turning circle, step response, zig-zag, pitch steps
  with the fitted values);
* ``trials.csv`` (``--vehicle`` only): the log flown, in the format ``--log`` reads.

``register(app)`` adds it to the main ``apfnav`` command; ``python -m apfnav.cli.identify``
runs it stand-alone. A user error (both or neither of ``--vehicle`` and ``--log``, an
unknown preset, a log missing a manoeuvre or a column) prints ``error: ...`` and exits
with status 2. See ``docs/identify.md``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from apfnav.cli.common import check_out_dir, check_range, finish_out_dir
from apfnav.control.limits import MAX_SPEED, MIN_LENGTH, MIN_SPEED
from apfnav.errors import ConfigError

__all__ = ["identify_cmd", "main", "profile_toml", "register"]

PROFILE_FILE = "profile.toml"
FIGURE_FILE = "trials.png"
LOG_FILE = "trials.csv"


def _clean(value: Any) -> Any:
    """Plain TOML values: NaN dropped (TOML has nan, but a reader need not guess)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()
                if not (isinstance(v, float) and math.isnan(v))}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def profile_toml(fit: Any, source: str) -> str:
    """The text of ``profile.toml`` for a :class:`~apfnav.sim.identify.TrialFit`."""
    from apfnav.scenarios.toml_writer import dump_toml

    summary = fit.summary()
    summary["source"] = source
    body = dump_toml(_clean({"profile": fit.profile.to_dict(), "identification": summary}))
    head = ("# Vehicle profile from manoeuvring trials (apfnav identify).\n"
            "# [profile]: SI units (m, s, m/s, 1/s per rad), angles in degrees (*_deg);\n"
            "# read it back with apfnav.VehicleProfile.from_dict(toml['profile']).\n"
            "# [identification]: what the fit found (docs/identify.md).\n\n")
    return head + body


def _speed_range(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"--speed-range: expected LOWEST,HIGHEST in m/s (e.g. 1.2,2.5), "
                          f"got {text!r}") from None
    if not (0.0 <= lo <= hi <= MAX_SPEED and hi >= MIN_SPEED
            and (lo == 0.0 or lo >= MIN_SPEED)):
        raise ConfigError(f"--speed-range: expected 0 <= LOWEST <= HIGHEST <= {MAX_SPEED:g} "
                          f"m/s, HIGHEST >= {MIN_SPEED:g} and LOWEST 0 or >= {MIN_SPEED:g}, "
                          f"got {text!r}")
    return lo, hi


def identify_cmd(
    vehicle: Annotated[
        str | None,
        typer.Option("--vehicle", help="Fly the trials in the simulator on this vehicle "
                                       "preset: point, point-3d, unicycle, auv (REMUS 100, "
                                       "MSS model), auv-prestero."),
    ] = None,
    log: Annotated[
        Path | None,
        typer.Option("--log", help="Fit a recorded trial log (CSV: t, x, y, z, yaw, pitch, "
                                   "yaw_cmd, pitch_cmd [, rudder]; see docs/identify.md)."),
    ] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created).")
                   ] = Path("apfnav-identify"),
    hull_radius: Annotated[
        float | None,
        typer.Option("--hull-radius", help="Hull radius, m (required with --log; default "
                                           "the preset's)."),
    ] = None,
    speed_range: Annotated[
        str | None,
        typer.Option("--speed-range", help="LOWEST,HIGHEST speed in m/s (default: the "
                                           "preset's; from the log: its one speed)."),
    ] = None,
    dimension: Annotated[
        int | None,
        typer.Option("--dimension", help="2 or 3 (default: from the log: 3 with pitch "
                                         "steps)."),
    ] = None,
    dpi: Annotated[float, typer.Option(min=10, max=600, help="Figure resolution.")] = 150,
) -> None:
    """Identify a vehicle profile (turning radius, heading lag, Nomoto T, overshoot, climb)
    from a turning circle, a zig-zag and pitch steps: flown in the simulator or from a log."""
    from apfnav.control.profiles import MAX_HULL
    from apfnav.sim import identify as ident

    if (vehicle is None) == (log is None):
        raise ConfigError("--vehicle: give either --vehicle PRESET or --log FILE"
                          + (", not both" if vehicle is not None else ""))
    if vehicle is not None and vehicle not in ident.VEHICLE_PRESETS:
        raise typer.BadParameter(
            f"expected one of {', '.join(ident.VEHICLE_PRESETS)}, got {vehicle!r}",
            param_hint="'--vehicle'")
    if log is not None:
        if not log.is_file():
            raise ConfigError(f"--log: {log}: no such file")
        if hull_radius is None:
            raise ConfigError("--hull-radius: required with --log (a log cannot show the "
                              "hull's size), in m")
    if hull_radius is not None:
        check_range("--hull-radius", hull_radius, MIN_LENGTH, MAX_HULL, unit="m")
    if dimension is not None and dimension not in (2, 3):
        raise ConfigError(f"--dimension: expected 2 or 3, got {dimension}")
    rng = _speed_range(speed_range)
    model = ident.make_preset(vehicle) if vehicle is not None else None
    if model is not None and dimension is not None and dimension != model.dimension:
        raise ConfigError(f"--dimension: the {vehicle!r} preset is {model.dimension}D, "
                          f"got {dimension}")
    check_out_dir(out)
    files = []
    if model is not None:
        typer.echo(f"flying the trials on {vehicle} ...", err=True)
        table = ident.fly_trials(model)
        if rng is None:
            rng = ident.vehicle_facts(model)["speed_range"]
        if hull_radius is None:
            hull_radius = float(model.radius)
        files.append(ident.write_log(table, out / LOG_FILE))
        source = f"preset {vehicle}"
    else:
        table = log
        source = str(log)
    fit = ident.fit_trials(table, hull_radius=hull_radius, speed_range=rng, dimension=dimension)
    from apfnav.io import write_text
    from apfnav.plots.identify import plot_trials

    files.append(write_text(out / PROFILE_FILE, profile_toml(fit, source)))
    plot_trials(fit, out / FIGURE_FILE, title=f"Manoeuvring trials: {source}", dpi=dpi)
    files.append(out / FIGURE_FILE)
    manifest = finish_out_dir(out, files, "apfnav identify", {
        "vehicle": vehicle, "log": log, "hull_radius": hull_radius,
        "speed_range": speed_range, "dimension": dimension, "dpi": dpi})
    p = fit.profile
    lines = [f"speed {p.speed:.3f} m/s (range {p.speed_range[0]:g} to "
             f"{p.speed_range[1]:.3g} m/s)",
             "turns on the spot" if p.can_turn_on_spot
             else f"turning radius {p.turn_radius:.2f} m",
             f"heading lag {p.heading_lag:.2f} s, Nomoto T {p.nomoto_time_constant:.2f} s"
             + (f", K {p.nomoto_gain:.3f} 1/s per rad" if p.nomoto_gain is not None else ""),
             f"overshoot {math.degrees(p.overshoot):.2f} deg"]
    nm = fit.nomoto
    if nm.check_error is not None:
        lines.append(f"check on the zig-zag: T {nm.check_time_constant:.2f} s, yaw-rate error "
                     f"{100 * nm.check_error:.1f} % of the steady turn rate")
    if p.dimension == 3:
        lines.append(f"max pitch {math.degrees(p.max_pitch):.1f} deg, climb rate "
                     f"{p.max_climb_rate:.2f} m/s")
    for line in lines:
        typer.echo(line)
    for note in fit.notes:
        typer.echo(f"note: {note}", err=True)
    typer.echo(f"wrote {len(files)} files to {out} (listed in {manifest.name})", err=True)


def register(app: typer.Typer) -> None:
    """Add the ``identify`` command to ``app``."""
    app.command("identify")(identify_cmd)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m apfnav.cli.identify``); the exit status."""
    from apfnav.cli.batch import run_standalone

    return run_standalone(register, "apfnav vehicle identification.", argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
