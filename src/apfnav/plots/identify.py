"""The trial report of a vehicle identification: turning circle, zig-zag, pitch steps.

:func:`plot_trials` draws a :class:`~apfnav.sim.identify.TrialFit` (what
:func:`~apfnav.sim.identify.fit_trials` returns) with the fitted values written on each
panel; it only reads the fit and its cleaned log, it never refits.

Panels: (a) the turning circle's track with the steady radius; (b) the yaw rate at the
start of the turn beside the fitted first-order step response (dead time, T, heading
lag); (c) the zig-zag: heading and set-point about the base heading, with each
overshoot; (d) the pitch steps: pitch and set-point, with the steady pitch and climb rate
(a 2D fit says it has none).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from apfnav.plots import style

__all__ = ["plot_trials"]

_TRACK = "#1f5fa8"
_STEADY = "#d1495b"
_SETPOINT = "#555555"


def plot_trials(fit: Any, path: Any = None, *, title: str | None = None, dpi: float = 150):
    """Draw the trial report of ``fit``; save it to ``path`` (PNG, PDF, SVG by suffix)
    when given. Returns the matplotlib figure."""
    log = fit.log
    t = log["t"]
    prof = fit.profile
    fig = style.new_figure((11.0, 8.0))
    ax = fig.subplots(2, 2)
    # (a) turning circle track
    tf = fit.turn
    a = ax[0, 0]
    end = min(tf.stop + 1, t.shape[0])
    a.plot(log["x"][tf.start:end], log["y"][tf.start:end], color=_TRACK, lw=1.0,
           label="turning circle")
    a.plot(log["x"][tf.steady_start:end], log["y"][tf.steady_start:end], color=_STEADY,
           lw=1.6, label="steady part")
    a.plot(log["x"][tf.start], log["y"][tf.start], "o", color="k", ms=4, label="start")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    radius = ("turns on the spot" if prof.can_turn_on_spot
              else f"steady radius {tf.radius:.2f} m")
    if not prof.can_turn_on_spot and math.isfinite(tf.circle_radius):
        radius += f" (circle fit {tf.circle_radius:.2f} m)"
    a.set_title(f"(a) turning circle: {radius}", fontsize=10)
    a.legend(fontsize=8, loc="best")
    # (b) yaw-rate rise at the start of the turn
    b = ax[0, 1]
    stop = min(tf.fit_stop, t.shape[0] - 1)
    tt = t[tf.start:stop + 1]
    rate = np.diff(log["yaw"][tf.start:stop + 1]) / np.diff(tt)
    mid = 0.5 * (tt[1:] + tt[:-1]) - tt[0]
    b.plot(mid, np.degrees(rate), ".", color=_TRACK, ms=3, label="measured")
    fine = np.linspace(0.0, float(tt[-1] - tt[0]), 400)
    b.plot(fine, np.degrees(tf.step_rate(fine)), color=_STEADY, lw=1.4,
           label="first order + dead time")
    b.set_xlabel("time since the set-point was put ahead [s]")
    b.set_ylabel("yaw rate [deg/s]")
    nm = fit.nomoto
    text = (f"d = {tf.dead_time:.2f} s, T = {tf.time_constant:.2f} s, lag d+T = {tf.lag:.2f} s"
            f"\nR = {math.degrees(tf.rate):.2f} deg/s")
    if nm.check_error is not None:
        text += (f"\ncheck on zig-zag: T = {nm.check_time_constant:.2f} s, "
                 f"error {100 * nm.check_error:.0f} % of R")
    if nm.gain is not None:
        text += f"\nK = {nm.gain:.3f} 1/s per rad (rudder)"
    b.text(0.98, 0.04, text, transform=b.transAxes, ha="right", va="bottom", fontsize=8,
           bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"})
    b.set_title("(b) heading step response (turning circle)", fontsize=10)
    b.legend(fontsize=8, loc="upper right")
    # (c) zig-zag
    c = ax[1, 0]
    zz = fit.zigzags[0]
    lo = zz.start
    hi = min(zz.stop + (zz.stop - zz.start) // 4, t.shape[0])
    c.plot(t[lo:hi], np.degrees(log["yaw"][lo:hi] - zz.base), color=_TRACK, lw=1.2,
           label="heading")
    c.plot(t[lo:hi], np.degrees(log["yaw_cmd"][lo:hi] - zz.base), color=_SETPOINT, lw=1.0,
           ls="--", label="set-point")
    for (s0, _, value), over in zip(zz.holds, zz.overshoots, strict=True):
        sgn = 1.0 if value > zz.base else -1.0
        c.annotate(f"{math.degrees(over):.2f}", (t[s0], math.degrees(value - zz.base)),
                   textcoords="offset points", xytext=(4, 6 * sgn), fontsize=7)
    c.set_xlabel("t [s]")
    c.set_ylabel("heading - base [deg]")
    c.set_title(f"(c) zig-zag +-{math.degrees(zz.amplitude):.0f} deg: overshoot "
                f"{math.degrees(prof.overshoot):.2f} deg (max)", fontsize=10)
    c.legend(fontsize=8, loc="best")
    # (d) pitch steps
    d = ax[1, 1]
    if fit.pitch_steps:
        lo = max(0, fit.pitch_steps[0].start - 100)
        hi = min(t.shape[0], fit.pitch_steps[-1].stop + 200)
        d.plot(t[lo:hi], np.degrees(log["pitch"][lo:hi]), color=_TRACK, lw=1.2, label="pitch")
        d.plot(t[lo:hi], np.degrees(log["pitch_cmd"][lo:hi]), color=_SETPOINT, ls="--",
               lw=1.0, label="set-point")
        for p in fit.pitch_steps:
            d.annotate(f"{math.degrees(p.pitch):.1f} deg\n{p.climb_rate:+.2f} m/s",
                       (t[p.stop - 1], math.degrees(p.pitch)), textcoords="offset points",
                       xytext=(-60, -22 if p.pitch > 0 else 8), fontsize=7)
        d.set_xlabel("t [s]")
        d.set_ylabel("pitch [deg]")
        bound = "" if any(p.limited for p in fit.pitch_steps) else " (lower bounds)"
        d.set_title(f"(d) pitch steps: max pitch {math.degrees(prof.max_pitch):.1f} deg, "
                    f"climb {prof.max_climb_rate:.2f} m/s{bound}", fontsize=10)
        d.legend(fontsize=8, loc="best")
    else:
        d.axis("off")
        d.text(0.5, 0.5, "2D: no pitch steps", ha="center", va="center", fontsize=11)
    fig.suptitle(title or f"Manoeuvring trials ({fit.source})", fontsize=12)
    return style.finish(fig, path, dpi)
