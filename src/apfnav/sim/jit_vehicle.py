"""Compiled vehicle steps (optional: ``pip install ".[fast]"``): one numba call per
dynamics step of the AUV (every autopilot update, actuator limit and rate, RK4
substep and the new state), the unicycle and the point robot.

A dynamics step of the AUV in plain Python costs about 4 right-hand-side evaluations
per RK4 substep plus the autopilot and the bookkeeping, some 60 us; compiled, the
whole step (all its substeps) is one call. The kernels compute the formulas of the
reference code (:mod:`apfnav.sim.vehicles.auv`, :mod:`apfnav.sim.autopilot`,
:mod:`apfnav.sim.vehicles.unicycle`, :mod:`apfnav.sim.vehicles.point`) in the same
order, with the same libm functions, and numba contracts no multiply-add (no
``fastmath``): the states are bit for bit those of the reference code (checked by
``tests/sim/test_jit_vehicle.py``). The one place the arithmetic may differ is the sign
of a zero: the compiled AUV right-hand side always adds the current (``+ 0.0`` in still
water) where the reference code leaves the term out, which can turn a ``-0.0``
derivative into ``+0.0``; no state differs by it.

Switch: :func:`apfnav.control.jit.enabled` (numba importable and ``APFNAV_JIT`` != 0),
decided when a vehicle is constructed (each keeps its choice). The kernels are compiled
lazily by the first vehicle that uses them, with ``cache=True``: the AUV's right-hand
side depends on its parameter set, so each parameter set gets a generated module,
written once (content-addressed) under :func:`cache_dir`, whose compiled code numba
caches beside it; the current is an argument, so every current shares it. numba is never
imported otherwise. :func:`warm_up` compiles (or loads) the kernels of both REMUS 100
parameter sets, the unicycle and the point robot.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import math
import os
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["cache_dir", "enabled", "load", "auv_kernel", "unicycle_kernel", "point_kernel",
           "warm_up", "AUV_BUFFER", "AUV_OUT", "UNICYCLE_OUT"]

AUV_BUFFER = 22
"""Length of the AUV's state buffer: NED state (u v w p q r x_n y_e z_d phi theta psi),
rudder, stern plane, thrust, then the autopilot's held heading, heading and flight-path
references (NaN: not set since its reset) and its four integrators."""
AUV_OUT = 13
"""Length of a state row: position (3), velocity (3), attitude (3), surge, actuators (3)."""
UNICYCLE_OUT = 10
"""Length of a unicycle state row: position (2), velocity (2), attitude (3), speed,
actuators (2)."""

_state: dict[str, Any] = {}


def enabled() -> bool:
    """True when the compiled vehicle steps are used (the switch of
    :mod:`apfnav.control.jit`)."""
    from apfnav.control import jit

    return jit.enabled()


def cache_dir() -> Path:
    """Directory of the generated kernel modules (numba caches their code beside them):
    ``$APFNAV_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/apfnav/jit`` (``~/.cache``),
    else the temporary directory when that is not writable."""
    env = os.environ.get("APFNAV_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = Path(xdg) / "apfnav" / "jit"
    try:
        base.mkdir(parents=True, exist_ok=True)
        if os.access(base, os.W_OK):
            return base
    except OSError:
        pass
    base = Path(tempfile.gettempdir()) / f"apfnav-jit-{os.getuid() if hasattr(os, 'getuid') else 0}"
    base.mkdir(parents=True, exist_ok=True)
    return base


# -- the kernels, as plain Python: copied into generated modules and compiled there -------
_HELPERS_DOC = "helpers, compiled with the kernels"


def _wrap(a):  # pragma: no cover - compiled
    return (a + 3.141592653589793) % 6.283185307179586 - 3.141592653589793


def _clip(x, lo, hi):  # pragma: no cover - compiled
    return lo if x < lo else hi if x > hi else x


def _course(dx, dy, dz, current_x, current_y, water_speed):  # pragma: no cover - compiled
    h2 = dx * dx + dy * dy
    if h2 < 1e-12 or water_speed <= 0.0 or (current_x == 0.0 and current_y == 0.0):
        return dx, dy, dz
    h = math.sqrt(h2)
    ex, ey = dx / h, dy / h
    c_perp = -ey * current_x + ex * current_y
    smax = math.sin(1.0471975511965976)  # MAX_CRAB, 60 deg
    beta = math.asin(_clip(-c_perp / water_speed, -smax, smax))
    cb, sb = math.cos(beta), math.sin(beta)
    return h * (cb * ex - sb * ey), h * (sb * ex + cb * ey), dz


def _ap_update(b, apc, dx, dy, dz, speed, yaw, pitch, yaw_rate, pitch_rate, path_angle,
               surge, dt):  # pragma: no cover - compiled
    """HeadingDepthAutopilot.update on the buffer ``b`` (entries 15-21) and the constants
    ``apc`` (:data:`apfnav.sim.vehicles.auv.AUTOPILOT_CONSTANTS` order)."""
    kp_heading, kd_heading, ki_heading = apc[0], apc[1], apc[2]
    kp_pitch, kd_pitch, ki_pitch = apc[3], apc[4], apc[5]
    kp_path, ki_path, max_pitch, fin_max = apc[6], apc[7], apc[8], apc[9]
    kp_speed, ki_speed, drag_coefficient = apc[10], apc[11], apc[12]
    thrust_min, thrust_max, heading_rate_max = apc[13], apc[14], apc[15]
    path_rate_max, setpoint_tau, i_fin_max, i_path_max = apc[16], apc[17], apc[18], apc[19]
    # --- heading -> rudder ---
    if dx * dx + dy * dy < 1e-12:
        psi_target = yaw if math.isnan(b[15]) else b[15]
    else:
        psi_target = math.atan2(dy, dx)
    b[15] = psi_target
    if math.isnan(b[16]):
        b[16] = psi_target
    step = heading_rate_max * dt
    gain = dt / (setpoint_tau + dt)
    b[16] = _wrap(b[16] + _clip(gain * _wrap(psi_target - b[16]), -step, step))
    psi_d = b[16]
    e_psi = _wrap(psi_d - yaw)
    rudder_u = kp_heading * e_psi - kd_heading * yaw_rate + b[18]
    rudder = _clip(rudder_u, -fin_max, fin_max)
    if abs(e_psi) < 0.2 and rudder == rudder_u:
        b[18] = _clip(b[18] + ki_heading * e_psi * dt, -i_fin_max, i_fin_max)
    # --- flight path -> pitch setpoint -> elevator ---
    gamma_target = _clip(math.asin(_clip(dz, -1.0, 1.0)), -max_pitch, max_pitch)
    if math.isnan(b[17]):
        b[17] = path_angle
    step = path_rate_max * dt
    b[17] += _clip(gain * (gamma_target - b[17]), -step, step)
    gamma_d = b[17]
    e_gamma = gamma_d - path_angle
    theta_u = gamma_d + kp_path * e_gamma + b[19]
    theta_d = _clip(theta_u, -max_pitch, max_pitch)
    if theta_d == theta_u or (theta_u > max_pitch) != (e_gamma > 0.0):
        b[19] = _clip(b[19] + ki_path * e_gamma * dt, -i_path_max, i_path_max)
    e_theta = theta_d - pitch
    elev_u = -(kp_pitch * e_theta - kd_pitch * pitch_rate + b[20])
    elevator = _clip(elev_u, -fin_max, fin_max)
    if elevator == elev_u:
        b[20] = _clip(b[20] + ki_pitch * e_theta * dt, -i_fin_max, i_fin_max)
    # --- speed -> thrust ---
    e_u = speed - surge
    thrust_u = drag_coefficient * speed * abs(speed) + kp_speed * e_u + b[21]
    thrust = _clip(thrust_u, thrust_min, thrust_max)
    if thrust == thrust_u or (thrust_u > thrust_max) != (e_u > 0.0):
        b[21] = _clip(b[21] + ki_speed * e_u * dt, -thrust_max, thrust_max)
    return rudder, elevator, thrust


def auv_step(b, apc, vc, dx, dy, dz, u_cmd, h, n, out):  # pragma: no cover - compiled
    """``len(out)`` steps of ``n`` substeps of length ``h`` s of
    :meth:`apfnav.sim.vehicles.AUV.step` towards the world-frame unit direction
    ``(dx, dy, dz)`` at the commanded surge ``u_cmd`` (m/s).

    ``b``: (:data:`AUV_BUFFER`,) state, updated in place; ``apc``: autopilot constants;
    ``vc``: vehicle constants (fin_max, fin_rate, thrust_min, thrust_max, thrust_tau,
    world current x y z, crab flag); ``out``: (steps, :data:`AUV_OUT`) the new state
    rows, world frame. ``rhs`` is the parameter set's generated right-hand side.
    """
    fmax, fin_rate, t_min, t_max, tau = vc[0], vc[1], vc[2], vc[3], vc[4]
    cx, cy, cz = vc[5], vc[6], vc[7]
    crab = vc[8] != 0.0
    cn, ce, cd = cx, -cy, -cz
    for j in range(out.shape[0]):
        for _ in range(n):
            u, v, w, p, q, r = b[0], b[1], b[2], b[3], b[4], b[5]
            phi, theta, psi = b[9], b[10], b[11]
            sph = math.sin(phi)
            cph = math.cos(phi)
            sth = math.sin(theta)
            cth = math.cos(theta)
            sps = math.sin(psi)
            cps = math.cos(psi)
            vx = (
                cps * cth * u
                + (cps * sth * sph - sps * cph) * v
                + (sps * sph + cps * cph * sth) * w
                + cx
            )
            vy = cy - (
                sps * cth * u
                + (cps * cph + sph * sth * sps) * v
                + (sth * sps * cph - cps * sph) * w
            )
            vz = cz + sth * u - cth * sph * v - cth * cph * w
            vh2 = vx * vx + vy * vy
            gamma = math.atan2(vz, math.sqrt(vh2)) if vh2 + vz * vz > 1e-8 else theta
            qs_rc = q * sph + r * cph
            if crab:
                ex, ey, ez = _course(dx, dy, dz, cx, cy, u * cth)
            else:
                ex, ey, ez = dx, dy, dz
            rc, sc, tc = _ap_update(b, apc, ex, ey, ez, u_cmd, -psi, theta, -qs_rc / cth,
                                    q * cph - r * sph, gamma, u, h)
            # actuators: saturate, rate-limit (fins), lag (thrust)
            step = fin_rate * h
            rc = fmax if rc > fmax else -fmax if rc < -fmax else rc
            sc = fmax if sc > fmax else -fmax if sc < -fmax else sc
            d = rc - b[12]
            b[12] += step if d > step else -step if d < -step else d
            d = sc - b[13]
            b[13] += step if d > step else -step if d < -step else d
            tc = t_max if tc > t_max else t_min if tc < t_min else tc
            if tau > 0.0:
                b[14] += (tc - b[14]) * (1.0 - math.exp(-h / tau))
            else:
                b[14] = tc
            # one RK4 step with the actuators held
            dr, ds, T = b[12], b[13], b[14]
            x, y, z = b[6], b[7], b[8]
            ph, th, ps = phi, theta, psi
            hh = 0.5 * h
            a1, b1, c1, d1, e1, f1, g1, h1, i1, j1, k1, l1 = rhs(  # noqa: F821 (generated module)
                u, v, w, p, q, r, ph, th, ps, dr, ds, T, cn, ce, cd)
            a2, b2, c2, d2, e2, f2, g2, h2, i2, j2, k2, l2 = rhs(  # noqa: F821 (generated module)
                u + hh * a1, v + hh * b1, w + hh * c1, p + hh * d1, q + hh * e1, r + hh * f1,
                ph + hh * j1, th + hh * k1, ps + hh * l1, dr, ds, T, cn, ce, cd)
            a3, b3, c3, d3, e3, f3, g3, h3, i3, j3, k3, l3 = rhs(  # noqa: F821 (generated module)
                u + hh * a2, v + hh * b2, w + hh * c2, p + hh * d2, q + hh * e2, r + hh * f2,
                ph + hh * j2, th + hh * k2, ps + hh * l2, dr, ds, T, cn, ce, cd)
            a4, b4, c4, d4, e4, f4, g4, h4, i4, j4, k4, l4 = rhs(  # noqa: F821 (generated module)
                u + h * a3, v + h * b3, w + h * c3, p + h * d3, q + h * e3, r + h * f3,
                ph + h * j3, th + h * k3, ps + h * l3, dr, ds, T, cn, ce, cd)
            h6 = h / 6.0
            b[0] = u + h6 * (a1 + 2.0 * (a2 + a3) + a4)
            b[1] = v + h6 * (b1 + 2.0 * (b2 + b3) + b4)
            b[2] = w + h6 * (c1 + 2.0 * (c2 + c3) + c4)
            b[3] = p + h6 * (d1 + 2.0 * (d2 + d3) + d4)
            b[4] = q + h6 * (e1 + 2.0 * (e2 + e3) + e4)
            b[5] = r + h6 * (f1 + 2.0 * (f2 + f3) + f4)
            b[6] = x + h6 * (g1 + 2.0 * (g2 + g3) + g4)
            b[7] = y + h6 * (h1 + 2.0 * (h2 + h3) + h4)
            b[8] = z + h6 * (i1 + 2.0 * (i2 + i3) + i4)
            b[9] = ph + h6 * (j1 + 2.0 * (j2 + j3) + j4)
            b[10] = th + h6 * (k1 + 2.0 * (k2 + k3) + k4)
            b[11] = ps + h6 * (l1 + 2.0 * (l2 + l3) + l4)
        # the new state, world frame
        u, v, w = b[0], b[1], b[2]
        phi, theta, psi = b[9], b[10], b[11]
        sph, cph = math.sin(phi), math.cos(phi)
        sth, cth = math.sin(theta), math.cos(theta)
        sps, cps = math.sin(psi), math.cos(psi)
        vn = cps * cth * u + (cps * sth * sph - sps * cph) * v + (sps * sph + cps * cph * sth) * w
        ve = sps * cth * u + (cps * cph + sph * sth * sps) * v + (sth * sps * cph - cps * sph) * w
        vd = -sth * u + cth * sph * v + cth * cph * w
        out[j, 0] = b[6]
        out[j, 1] = -b[7]
        out[j, 2] = -b[8]
        out[j, 3] = vn + cx
        out[j, 4] = -ve + cy
        out[j, 5] = -vd + cz
        out[j, 6] = _wrap(phi)
        out[j, 7] = theta
        out[j, 8] = _wrap(-psi)
        out[j, 9] = u
        out[j, 10] = b[12]
        out[j, 11] = b[13]
        out[j, 12] = b[14]


def unicycle_step(st, pc, psi_d, v_cmd, h, n, out):  # pragma: no cover - compiled
    """``len(out)`` steps of ``n`` substeps of length ``h`` s of
    :meth:`apfnav.sim.vehicles.Unicycle.step` towards the heading ``psi_d`` (rad) at up to
    ``v_cmd`` m/s: ``st`` (x, y, th, v, w) in place, ``pc`` (turn_rate, heading_gain,
    turn_accel, accel), ``out`` (steps, :data:`UNICYCLE_OUT`) the new state rows."""
    wmax, k, aw, av = pc[0], pc[1], pc[2], pc[3]
    x, y, th, v, w = st[0], st[1], st[2], st[3], st[4]
    for j in range(out.shape[0]):
        for _ in range(n):
            e = _wrap(psi_d - th)
            ae = abs(e)
            w_d = min(wmax, k * ae, math.sqrt(2.0 * aw * ae))
            if e < 0.0:
                w_d = -w_d
            v_d = v_cmd * max(0.0, math.cos(e))
            dw = w_d - w
            lim = aw * h
            w += lim if dw > lim else -lim if dw < -lim else dw
            dv = v_d - v
            lim = av * h
            v += lim if dv > lim else -lim if dv < -lim else dv
            dth = w * h
            if abs(dth) > 1e-9:
                rr = v / w
                x += rr * (math.sin(th + dth) - math.sin(th))
                y -= rr * (math.cos(th + dth) - math.cos(th))
            else:
                x += v * h * math.cos(th + 0.5 * dth)
                y += v * h * math.sin(th + 0.5 * dth)
            th += dth
        c, s = math.cos(th), math.sin(th)
        out[j, 0], out[j, 1] = x, y
        out[j, 2], out[j, 3] = v * c, v * s
        out[j, 4], out[j, 5], out[j, 6] = 0.0, 0.0, _wrap(th)
        out[j, 7] = v
        out[j, 8], out[j, 9] = v, w
    st[0], st[1], st[2], st[3], st[4] = x, y, th, v, w


def point_step(st, dx, dy, dz, sp, h, out):  # pragma: no cover - compiled
    """``len(out)`` steps of :meth:`apfnav.sim.vehicles.PointVehicle.step`: ``st``
    (position (D), heading, elevation) in place, unit direction ``(dx, dy, dz)`` (``dz``
    ignored in 2D), speed ``sp`` m/s, step ``h`` s, ``out`` (steps, 3 D + 3) the new state
    rows: position, velocity, attitude (3), speed, actuators (D - 1)."""
    D = st.shape[0] - 2
    step = sp * h
    for j in range(out.shape[0]):
        st[0] = st[0] + step * dx
        st[1] = st[1] + step * dy
        if D == 3:
            st[2] = st[2] + step * dz
        horiz = dx * dx + dy * dy
        heading = st[D]
        if horiz > 1e-24:
            heading += _wrap(math.atan2(dy, dx) - heading)
            st[D] = heading
        if D == 3:
            st[D + 1] = math.asin(max(-1.0, min(1.0, dz)))
        elev = st[D + 1]
        out[j, 0], out[j, 1] = st[0], st[1]
        out[j, D], out[j, D + 1] = sp * dx, sp * dy
        if D == 3:
            out[j, 2] = st[2]
            out[j, 5] = sp * dz
        out[j, 2 * D], out[j, 2 * D + 1], out[j, 2 * D + 2] = 0.0, elev, _wrap(heading)
        out[j, 2 * D + 3] = sp
        out[j, 2 * D + 4] = heading
        if D == 3:
            out[j, 2 * D + 5] = elev


_HELPERS = (_wrap, _clip, _course, _ap_update)


def _module(name: str, source: str) -> Any:
    """Write ``source`` once as ``<cache_dir>/<name>_<hash>.py`` (content-addressed, so a
    file is never rewritten and numba's cache beside it stays valid) and import it."""
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    mod_name = f"apfnav_jit_{name}_{digest}"
    path = cache_dir() / f"{mod_name}.py"
    if not path.exists():
        tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
        tmp.write_text(source)
        os.replace(tmp, path)  # atomic: parallel workers write the same bytes
    if mod_name in sys.modules:
        return sys.modules[mod_name]
    spec = importlib.util.spec_from_file_location(mod_name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = mod  # numba's disk cache finds the module by name
    spec.loader.exec_module(mod)
    return mod


def _source(entries: tuple[Any, ...], extra: str = "") -> str:
    """A module: numba, the helpers (compiled when called), ``extra`` (e.g. a generated
    ``rhs``) and the entry kernels (compiled with ``cache=True``)."""
    parts = ['"""Generated by apfnav.sim.jit_vehicle; do not edit (rewritten by hash)."""',
             "import math", "", "from numba import njit", "",
             "_sin = math.sin", "_cos = math.cos", "_sqrt = math.sqrt", "_exp = math.exp",
             "_atan2 = math.atan2", ""]
    for f in _HELPERS:
        parts += ["@njit(nogil=True)", inspect.getsource(f)]
    if extra:
        parts += ["@njit(nogil=True)", extra]
    for f in entries:
        parts += ["@njit(cache=True, nogil=True)", inspect.getsource(f)]
    return "\n".join(parts)


def _basic() -> Any:
    if "basic" not in _state:
        _state["basic"] = _module("basic", _source((unicycle_step, point_step)))
    return _state["basic"]


def load(getter: Any, *args: Any) -> Any:
    """``getter(*args)`` (one of the kernel getters below), or None with a
    :class:`RuntimeWarning` when the kernel cannot be built (no source to generate it from,
    no writable cache directory, a compilation error): the vehicle then keeps the Python
    code."""
    try:
        return getter(*args)
    except Exception as exc:  # noqa: BLE001 - any failure falls back to the reference
        key = ("failed", getter.__name__)
        if key not in _state:
            _state[key] = True
            warnings.warn(f"apfnav.sim.jit_vehicle: {getter.__name__} unavailable ({exc}); "
                          "using the Python vehicle code", RuntimeWarning, stacklevel=3)
        return None


def auv_kernel(src: str) -> Any:
    """The compiled :func:`auv_step` of an AUV parameter set, given the source of its
    right-hand side (``apfnav.sim.vehicles.auv.rhs_source(params, current_args=True)``),
    built once per process and parameter set."""
    key = ("auv", src)
    if key not in _state:
        _state[key] = _module("auv", _source((auv_step,), src)).auv_step
    return _state[key]


def unicycle_kernel() -> Any:
    """The compiled :func:`unicycle_step`."""
    return _basic().unicycle_step


def point_kernel() -> Any:
    """The compiled :func:`point_step`."""
    return _basic().point_step


def warm_up(rhs_sources: tuple[str, ...] = ()) -> bool:
    """Compile (or load from the disk cache) the unicycle's and the point robot's kernels
    and the AUV kernel of each right-hand-side source given (one call each on dummy
    arrays); returns :func:`enabled`. :func:`apfnav.sim.vehicles.warm_up` gives it the
    sources of both REMUS 100 parameter sets."""
    if not enabled():
        return False
    u = unicycle_kernel()
    u(np.zeros(5), np.ones(4), 0.5, 1.0, 0.05, 1, np.empty((1, UNICYCLE_OUT)))
    p = point_kernel()
    for dim in (2, 3):
        p(np.zeros(dim + 2), 1.0, 0.0, 0.0, 1.0, 0.05, np.empty((1, 3 * dim + 3)))
    for src in rhs_sources:
        b = np.zeros(AUV_BUFFER)
        b[0] = 1.0
        b[15:18] = np.nan
        auv_kernel(src)(b, np.ones(20), np.ones(9), 1.0, 0.0, 0.0, 1.0, 0.05, 1,
                        np.empty((1, AUV_OUT)))
    return True
