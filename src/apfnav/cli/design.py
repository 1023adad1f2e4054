"""The ``apfnav design`` command: a controller parameter set from the vehicle and sensor.

::

    apfnav design --vehicle auv --sensor paper [--range 30]
    apfnav design --profile apfnav-identify/profile.toml --sensor fls --range 40
    apfnav design --vehicle unicycle --sensor lidar --range 10 --fov 270 --rays 720

prints the ``[controller]`` table (TOML, the file form of a scenario's ``[controller]``),
the reasons table (parameter, value, reason) and the feasibility figures and warnings
(:mod:`apfnav.control.design`, :mod:`apfnav.control.feasibility`). ``--vehicle`` flies
the manoeuvring trials of :func:`apfnav.sim.identify.identify` on a simulator preset;
``--profile`` reads the ``[profile]`` table of the TOML ``apfnav identify`` writes. The
design is not the default anywhere; see ``docs/design.md``.

``register(app)`` adds it to the main ``apfnav`` command; ``python -m apfnav.cli.design``
runs it stand-alone. A user error prints ``error: ...`` and exits with status 2.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from apfnav.cli.common import check_range
from apfnav.control.limits import MAX_SENSOR_RANGE, MIN_LENGTH
from apfnav.errors import ConfigError

__all__ = ["design_cmd", "main", "read_profile", "register", "sensor_from_options"]

SENSORS = ("paper", "fls", "omni", "lidar")
DEFAULT_RANGE = 30.0  # m


def read_profile(path: Path) -> Any:
    """The :class:`~apfnav.control.profiles.VehicleProfile` of a ``profile.toml`` (its
    ``[profile]`` table, or the top level when there is none)."""
    import tomllib

    from apfnav.control.profiles import VehicleProfile

    if not path.is_file():
        raise ConfigError(f"--profile: {path}: no such file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--profile: {path}: not a TOML file ({exc})") from None
    table = data.get("profile", data)
    try:
        return VehicleProfile.from_dict(table)
    except ConfigError as exc:
        raise ConfigError(f"--profile: {path}: {exc}") from None


def sensor_from_options(kind: str, range_m: float | None, fov: float | None,
                        rays: int | None = None) -> Any:
    """The :class:`~apfnav.control.profiles.SensorProfile` of ``--sensor``, ``--range``
    (m, default 30), ``--fov`` (deg, lidar only) and ``--rays`` (lidar only)."""
    from apfnav.control.profiles import SensorProfile

    if kind not in SENSORS:
        raise ConfigError(f"--sensor: expected one of {', '.join(SENSORS)}, got {kind!r}")
    if fov is not None and kind != "lidar":
        raise ConfigError(f"--fov: only --sensor lidar takes a field of view, not {kind!r}")
    if rays is not None and kind != "lidar":
        raise ConfigError(f"--rays: only --sensor lidar takes a ray count, not {kind!r}")
    rng = DEFAULT_RANGE if range_m is None else range_m
    check_range("--range", rng, MIN_LENGTH, MAX_SENSOR_RANGE, unit="m")
    try:
        if kind == "paper":
            return SensorProfile.paper_beams(rng)
        if kind == "fls":
            return SensorProfile.forward_looking(rng)
        if kind == "omni":
            return SensorProfile(range=rng, kind="omni")
        extra = {} if rays is None else {"rays": rays}
        return SensorProfile(range=rng, kind="lidar", fov_deg=fov, **extra)
    except ConfigError as exc:
        text = str(exc)
        option = ("--fov" if "fov_deg" in text else "--rays" if "rays" in text
                  else "--range")
        raise ConfigError(f"{option}: {text.split(': ', 1)[-1]}") from None


def design_cmd(
    sensor: Annotated[
        str,
        typer.Option("--sensor", help="The sensor: paper (the paper's three beams), fls "
                                      "(forward-looking sonar fan), omni (all-round), "
                                      "lidar (planar scan)."),
    ],
    vehicle: Annotated[
        str | None,
        typer.Option("--vehicle", help="Identify this simulator vehicle preset first: "
                                       "point, point-3d, unicycle, auv, auv-prestero."),
    ] = None,
    profile: Annotated[
        Path | None,
        typer.Option("--profile", help="A vehicle profile TOML (the profile.toml that "
                                       "'apfnav identify' writes)."),
    ] = None,
    range_m: Annotated[
        float | None,
        typer.Option("--range", help="Sensor range, m (default 30)."),
    ] = None,
    fov: Annotated[
        float | None,
        typer.Option("--fov", help="Lidar field of view, deg (default 270)."),
    ] = None,
    rays: Annotated[
        int | None,
        typer.Option("--rays", help="Lidar rays over the field of view (default 720)."),
    ] = None,
) -> None:
    """Design controller parameters from a vehicle profile and a sensor (what every
    simulated scenario uses by default): prints the [controller] table, the reasons and
    the warnings."""
    from apfnav.control.design import design

    if (vehicle is None) == (profile is None):
        raise ConfigError("--vehicle: give either --vehicle PRESET or --profile FILE"
                          + (", not both" if vehicle is not None else ""))
    sen = sensor_from_options(sensor, range_m, fov, rays)
    if vehicle is not None:
        from apfnav.sim import identify as ident

        if vehicle not in ident.VEHICLE_PRESETS:
            raise ConfigError(f"--vehicle: expected one of {', '.join(ident.VEHICLE_PRESETS)}, "
                              f"got {vehicle!r}")
        veh = ident.identify(vehicle)[0]
        source = f"vehicle preset {vehicle} (identified in the simulator)"
    else:
        veh = read_profile(profile)
        source = str(profile)
    d = design(veh, sen)
    typer.echo(f"# Designed from {source} and a {sensor} sensor of {sen.range:g} m "
               "(apfnav design; the default of a scenario with this vehicle and sensor).")
    typer.echo(d.toml())
    typer.echo(d.table())
    typer.echo("")
    for line in d.feasibility.lines():
        typer.echo(line)
    for warning in d.warnings:
        typer.echo(f"warning: {warning}")


def register(app: typer.Typer) -> None:
    """Add the ``design`` command to ``app``."""
    app.command("design")(design_cmd)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m apfnav.cli.design``); the exit status."""
    from apfnav.cli.batch import run_standalone

    return run_standalone(register, "apfnav parameter design.", argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
