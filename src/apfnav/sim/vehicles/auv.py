"""A torpedo AUV of the REMUS 100 class with 6-DOF dynamics.

Two published models share this class, chosen by ``params=``:

* :data:`~apfnav.sim.vehicles.REMUS100_MSS` (default, a
  :class:`~apfnav.sim.vehicles.FossenAUVParams`): Fossen's (2021) cylinder-shaped AUV as
  the MSS ``remus100`` model implements it (spheroid hull, linear and strip-theory
  damping, no Munk moments); steady turn of 20.8 m at 15 deg rudder and 1.5 m/s; see
  :mod:`apfnav.sim.vehicles.remus100_mss`;
* :data:`~apfnav.sim.vehicles.REMUS100` (an :class:`~apfnav.sim.vehicles.AUVParams`):
  Prestero's (2001) non-linear 6-DOF model (Fossen's vectorial form
  ``M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau`` with the added-mass Coriolis terms
  folded into the tabulated cross-terms); steady turn of 4.0 m.

Both are integrated with RK4 in plain Python floats (a 6x6 problem is several times
faster in floats than in numpy). Internally everything is in the NED convention (x
north, y east, z down; body x forward, y starboard, z down; yaw clockwise seen from
above). The public surface is in the apfnav world frame (x, y horizontal, z up; yaw
counter-clockwise from +x; pitch nose up). The mapping is the rotation by pi about the
x axis:

    world (x, y, z) = NED (x, -y, -z)
    roll_world = phi,  pitch_world = theta,  yaw_world = -psi

so a positive NED pitch (bow up) is a positive world pitch and the body x axis points
along (cos(pitch) cos(yaw), cos(pitch) sin(yaw), sin(pitch)) in the world frame.
"""

from __future__ import annotations

import math

import numpy as np

from apfnav.control import jit as _cjit
from apfnav.control.limits import MAX_SPEED, MAX_VEHICLE_RADIUS, MIN_LENGTH, MIN_SPEED
from apfnav.errors import ConfigError, InputError
from apfnav.sim.autopilot import (
    MAX_RESPONSE,
    MIN_RESPONSE,
    HeadingDepthAutopilot,
    course_direction,
    response_gains,
)
from apfnav.sim.checks import finite_number
from apfnav.sim.state import VehicleState, new_state
from apfnav.sim.vehicles._codegen import sum_source
from apfnav.sim.vehicles._common import (
    CompiledAdvance,
    as_angle,
    as_direction,
    as_dt,
    as_position,
    as_speed,
    make_state,
    unit_tuple,
    wrap_angle,
)
from apfnav.sim.vehicles.remus100 import AUVParams
from apfnav.sim.vehicles.remus100_mss import REMUS100_MSS, FossenAUVParams, mss_model_parts

__all__ = ["AUV", "AUVModelParams", "AUTOPILOT_CONSTANTS"]

AUTOPILOT_CONSTANTS = (
    "kp_heading", "kd_heading", "ki_heading", "kp_pitch", "kd_pitch", "ki_pitch", "kp_path",
    "ki_path", "max_pitch", "fin_max", "kp_speed", "ki_speed", "drag_coefficient",
    "thrust_min", "thrust_max", "heading_rate_max", "path_rate_max", "setpoint_tau",
    "_i_fin_max", "_i_path_max",
)  # fmt: skip
"""The :class:`HeadingDepthAutopilot` attributes the compiled step
(:func:`apfnav.sim.jit_vehicle.auv_step`) reads, in its order."""

_sin = math.sin
_cos = math.cos


def _mass_matrix(P: AUVParams) -> np.ndarray:
    """Rigid-body plus added-mass inertia matrix (Prestero's acceleration terms)."""
    m = P.mass
    xg, yg, zg = P.xg, P.yg, P.zg
    return np.array(
        [
            [m - P.X_udot, 0.0, 0.0, 0.0, m * zg, -m * yg],
            [0.0, m - P.Y_vdot, 0.0, -m * zg, 0.0, m * xg - P.Y_rdot],
            [0.0, 0.0, m - P.Z_wdot, m * yg, -m * xg - P.Z_qdot, 0.0],
            [0.0, -m * zg, m * yg, P.Ixx - P.K_pdot, 0.0, 0.0],
            [m * zg, 0.0, -m * xg - P.M_wdot, 0.0, P.Iyy - P.M_qdot, 0.0],
            [-m * yg, m * xg - P.N_vdot, 0.0, 0.0, 0.0, P.Izz - P.N_rdot],
        ]
    )


def _force_terms(P: AUVParams) -> dict[str, list[tuple[float, str]]]:
    """Prestero's 6-DOF force and moment terms, NED body frame, as (coefficient, factor).

    Everything that does not multiply an acceleration is here (the acceleration terms
    are in :func:`_mass_matrix`): restoring forces, the rigid-body Coriolis/centripetal
    terms moved to the right-hand side, Prestero's hydrodynamic damping, lift and
    added-mass cross-terms, fin forces and propeller thrust/torque. Factors use
    ``uu = u*u``, ``au = |u|`` (and so on), ``sth = sin(theta)``,
    ``cs = cos(theta) sin(phi)``, ``cc = cos(theta) cos(phi)``.
    """
    m = P.mass
    W, B = P.weight, P.buoyancy
    Ixx, Iyy, Izz = P.Ixx, P.Iyy, P.Izz
    WmB = W - B
    # restoring moments: r_g x (W k) - r_b x (B k), k = (-sth, cs, cc) the body-frame
    # direction of gravity
    gx = P.xg * W - P.xb * B
    gy = P.yg * W - P.yb * B
    gz = P.zg * W - P.zb * B
    mxg, myg, mzg = m * P.xg, m * P.yg, m * P.zg
    return {
        "X": [
            (-WmB, "sth"),
            (P.X_uu, "u*au"),
            (P.X_wq - m, "w*q"),
            (P.X_qq + mxg, "q*q"),
            (P.X_vr + m, "v*r"),
            (P.X_rr + mxg, "r*r"),
            (-myg, "p*q"),
            (-mzg, "p*r"),
            (1.0, "T"),
        ],
        "Y": [
            (WmB, "cs"),
            (P.Y_vv, "v*av"),
            (P.Y_rr, "r*ar"),
            (P.Y_uv, "u*v"),
            (P.Y_wp + m, "w*p"),
            (P.Y_ur - m, "u*r"),
            (P.Y_pq - mxg, "p*q"),
            (-mzg, "q*r"),
            (myg, "(r*r + p*p)"),
            (P.Y_uudr, "uu*dr"),
        ],
        "Z": [
            (WmB, "cc"),
            (P.Z_ww, "w*aw"),
            (P.Z_qq, "q*aq"),
            (P.Z_uw, "u*w"),
            (P.Z_uq + m, "u*q"),
            (P.Z_vp - m, "v*p"),
            (P.Z_rp - mxg, "r*p"),
            (mzg, "(p*p + q*q)"),
            (-myg, "r*q"),
            (P.Z_uuds, "uu*ds"),
        ],
        "K": [
            (gy, "cc"),
            (-gz, "cs"),
            (P.K_pp, "p*ap"),
            (-(Izz - Iyy), "q*r"),
            (myg, "(u*q - v*p)"),
            (mzg, "(u*r - w*p)"),
            (P.K_prop / P.X_prop, "T"),  # propeller torque scales with thrust
        ],
        "M": [
            (-gz, "sth"),
            (-gx, "cc"),
            (P.M_ww, "w*aw"),
            (P.M_qq, "q*aq"),
            (P.M_rp - (Ixx - Izz), "r*p"),
            (P.M_uq - mxg, "u*q"),
            (P.M_uw, "u*w"),
            (P.M_vp + mxg, "v*p"),
            (mzg, "(v*r - w*q)"),
            (P.M_uuds, "uu*ds"),
        ],
        "N": [
            (gx, "cs"),
            (gy, "sth"),
            (P.N_vv, "v*av"),
            (P.N_rr, "r*ar"),
            (P.N_uv, "u*v"),
            (P.N_pq - (Iyy - Ixx), "p*q"),
            (P.N_wp + mxg, "w*p"),
            (P.N_ur - mxg, "u*r"),
            (myg, "(w*q - v*r)"),
            (P.N_uudr, "uu*dr"),
        ],
    }


AUVModelParams = AUVParams | FossenAUVParams


def _prestero_parts(P: AUVParams) -> tuple[np.ndarray, list[str], dict[str, str]]:
    """Mass matrix, precomputed lines and force expressions of Prestero's model."""
    forces = {k: sum_source(t) for k, t in _force_terms(P).items()}
    body = "\n".join(forces.values())
    pre = []
    if "uu" in body:
        pre.append("    uu = u*u")
    for name in "uvwpqr":
        if f"a{name}" in body:
            pre.append(f"    a{name} = abs({name})")
    return _mass_matrix(P), pre, forces


def rhs_source(P: AUVModelParams, current_ned: tuple[float, float, float] = (0.0, 0.0, 0.0),
               current_args: bool = False) -> str:
    """Python source of the right-hand side, with the coefficients folded in as literals.

    Zero terms (e.g. every ``yg`` term of a symmetric vehicle, half of ``M^-1``) are
    dropped, which halves the cost of an evaluation; see :func:`make_rhs`. ``P`` is an
    :class:`AUVParams` (Prestero's equations) or a :class:`FossenAUVParams` (the MSS
    model); the kinematics and the current are the same for both. With ``current_args``
    the NED current is not folded in but taken as three more arguments ``cn, ce, cd``
    (m/s; the compiled step of :mod:`apfnav.sim.jit_vehicle`, one compilation for every
    current; ``current_ned`` is then ignored).
    """
    current = () if current_args else tuple(repr(float(c)) for c in current_ned)
    key = (type(P), repr(P), current, bool(current_args))
    cached = _SOURCES.get(key)  # repr: every field, -0.0 apart from 0.0
    if cached is None:
        cached = _SOURCES[key] = _rhs_source(P, current_ned, current_args)
        if len(_SOURCES) > _CACHE_SIZE:
            del _SOURCES[next(iter(_SOURCES))]
    return cached


_CACHE_SIZE = 64
"""Sources and functions :func:`rhs_source` and :func:`make_rhs` keep (beyond it the
oldest entry is dropped)."""
_SOURCES: dict[tuple, str] = {}
_RHS: dict[str, object] = {}


def _rhs_source(P: AUVModelParams, current_ned: tuple[float, float, float],
                current_args: bool) -> str:
    """:func:`rhs_source`, uncached."""
    if isinstance(P, FossenAUVParams):
        M, pre, forces = mss_model_parts(P)
    else:
        M, pre, forces = _prestero_parts(P)
    minv = np.linalg.inv(M).tolist()
    cn, ce, cd = (float(c) for c in current_ned)
    extra = ", cn, ce, cd" if current_args else ""
    lines = [f"def rhs(u, v, w, p, q, r, phi, theta, psi, dr, ds, T{extra}):"]
    lines += [
        "    sph = _sin(phi)",
        "    cph = _cos(phi)",
        "    sth = _sin(theta)",
        "    cth = _cos(theta)",
        "    sps = _sin(psi)",
        "    cps = _cos(psi)",
        "    cs = cth*sph",
        "    cc = cth*cph",
        *pre,
    ]
    for name, expr in forces.items():
        lines.append(f"    F{name} = {expr}")
    names = ("FX", "FY", "FZ", "FK", "FM", "FN")
    acc = []
    for row in minv:
        acc.append(sum_source([(c, f) for c, f in zip(row, names, strict=True)]))
    cur = ([" + cn", " + ce", " + cd"] if current_args
           else [f" + {c!r}" if c != 0.0 else "" for c in (cn, ce, cd)])
    lines += [
        "    qs_rc = q*sph + r*cph",
        "    return (",
        *(f"        {a}," for a in acc),
        f"        cps*cth*u + (cps*sth*sph - sps*cph)*v + (sps*sph + cps*cph*sth)*w{cur[0]},",
        f"        sps*cth*u + (cps*cph + sph*sth*sps)*v + (sth*sps*cph - cps*sph)*w{cur[1]},",
        f"        -sth*u + cs*v + cc*w{cur[2]},",
        "        p + qs_rc*sth/cth,",
        "        q*cph - r*sph,",
        "        qs_rc/cth,",
        "    )",
    ]
    return "\n".join(lines) + "\n"


def make_rhs(P: AUVModelParams, current_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)):
    """Build ``rhs(u, v, w, p, q, r, phi, theta, psi, dr, ds, T) -> 12 derivatives``.

    State: velocities relative to the water in the body frame (u, v, w, p, q, r) and the
    NED Euler angles; the derivatives are those of (u, v, w, p, q, r), of the NED position
    (including the constant, irrotational current ``current_ned``: for such a current the
    relative-velocity dynamics are those of still water, Fossen 2011 sec. 10.3) and of the
    Euler angles. Inputs: rudder ``dr``, stern plane ``ds`` (rad, Prestero's signs) and
    thrust ``T`` (N). ``nu_dot = M^-1 F(nu, eta, delta, T)`` with M and F from
    :func:`_mass_matrix` and :func:`_force_terms` (Prestero) or
    :func:`~apfnav.sim.vehicles.remus100_mss.mss_model_parts` (MSS), generated as
    straight-line float code by :func:`rhs_source` (deterministic: the same parameters
    give the same source and the same floating-point operations).
    """
    namespace = {
        "_sin": math.sin,
        "_cos": math.cos,
        "_sqrt": math.sqrt,
        "_exp": math.exp,
        "_atan2": math.atan2,
    }
    source = rhs_source(P, current_ned)
    rhs = _RHS.get(source)  # a pure function of its arguments: shared by equal sources
    if rhs is None:
        exec(compile(source, "<apfnav AUV rhs>", "exec"), namespace)
        rhs = _RHS[source] = namespace["rhs"]
        if len(_RHS) > _CACHE_SIZE:
            del _RHS[next(iter(_RHS))]
    return rhs

# Limits of the parameters (speed, radius and current: apfnav.control.limits; fin_max
# <= 45 deg and max_substep <= 0.1 s are checked where they are set).
MIN_FIN = 1e-4
"""Smallest fin deflection limit (rad) and fin slew rate (rad/s)."""
MAX_FIN_RATE = 100.0
"""Largest fin slew rate, rad/s."""
MAX_TAU = 1e3
"""Longest thrust time constant, s."""
MIN_SUBSTEP = 1e-4
"""Shortest integration substep, s (a step of dt takes dt / max_substep substeps)."""


class AUV(CompiledAdvance):
    """REMUS 100 class torpedo AUV: 6-DOF dynamics, fins, propeller and an autopilot.

    Args:
        params: vehicle model and parameters: :data:`REMUS100_MSS` (default; Fossen 2021
            as in the MSS ``remus100`` model, 20.8 m turn at full rudder) or
            :data:`REMUS100` (Prestero 2001, 4.0 m turn), or a modified copy of either
            (``dataclasses.replace``).
        speed: nominal cruise speed through the water, m/s (``step(speed=None)``).
        radius: collision radius, m.
        current: constant ocean current, world frame (x, y, z up), m/s. The vehicle moves
            relative to the water; positions and ``velocity`` are over ground.
        fin_max: rudder and stern-plane saturation, rad (default 15 deg).
        fin_rate: fin slew-rate limit, rad/s (default 25 deg/s).
        thrust_tau: first-order time constant of the thrust response, s (default 0.5 s).
        min_speed: lowest speed a command is clipped to, m/s (default 1.2 m/s: below it
            the 15 deg stern planes cannot carry the 7 N net buoyancy of Prestero's
            REMUS 100 and depth control is lost; the neutrally buoyant MSS model can go
            slower; see ``docs/vehicles.md``).
        max_substep: longest integration substep, s; ``step(dt)`` uses
            ``ceil(dt / max_substep)`` equal RK4 substeps, each with one autopilot update.
        autopilot: a :class:`HeadingDepthAutopilot` (default one is built from ``params``
            and ``fin_max``). It is owned by the vehicle and reset with it.
        course_compensation: steer the course over ground (default False: the heading).
            When True and the current has a horizontal part, every commanded direction
            is taken as the wanted course over ground and the autopilot's heading
            set-point gets the crab angle that cancels the current across it
            (:func:`~apfnav.sim.autopilot.course_direction`, with the horizontal speed
            through the water ``u cos(pitch)`` at the start of each substep), as integral
            line-of-sight guidance converges to. In still water it changes nothing.
        autopilot_speed: response factor of the default autopilot, in [0.5, 2]
            (dimensionless; :func:`~apfnav.sim.autopilot.response_gains`: its heading and
            pitch loops respond this many times as fast; 1, the default, is the tuned
            autopilot exactly). Only without an ``autopilot``.

    Actuators ``("rudder", "elevator", "thrust")``: fin angles in rad (rudder > 0 turns to
    port, i.e. yaw increases; elevator > 0 pitches the nose down, Prestero's signs) and
    thrust in N (net, along the body x axis); energy weights
    ``(1, 1, 1 / (thrust_max - thrust_min))``.
    """

    dimension = 3
    actuator_names = ("rudder", "elevator", "thrust")

    def __init__(
        self,
        params: AUVModelParams = REMUS100_MSS,
        speed: float = 1.5,
        radius: float = 0.5,
        current=(0.0, 0.0, 0.0),
        fin_max: float = math.radians(15.0),
        fin_rate: float = math.radians(25.0),
        thrust_tau: float = 0.5,
        min_speed: float = 1.2,
        max_substep: float = 0.05,
        autopilot: HeadingDepthAutopilot | None = None,
        course_compensation: bool = False,
        autopilot_speed: float = 1.0,
    ) -> None:
        if not isinstance(params, (AUVParams, FossenAUVParams)):
            raise ConfigError(
                "params must be an AUVParams or a FossenAUVParams (e.g. REMUS100_MSS, "
                f"REMUS100), got {type(params).__name__}"
            )
        self.params = params
        self._max_speed = top = params.max_speed
        self.min_speed = finite_number(min_speed, "min_speed", low=0, high=MAX_SPEED,
                                       unit=" m/s")
        if self.min_speed >= top:
            raise ConfigError(
                f"min_speed must be < the top speed {top:.3f} m/s of "
                f"{params.name}, got {min_speed!r}"
            )
        self.speed = finite_number(speed, "speed", low=MIN_SPEED, high=MAX_SPEED, unit=" m/s")
        if not (self.min_speed <= self.speed <= top):
            raise ConfigError(
                f"speed must be within [min_speed, top speed] = [{self.min_speed:.3f}, "
                f"{top:.3f}] m/s for {params.name}, got {speed!r}"
            )
        self.radius = finite_number(radius, "radius", low=MIN_LENGTH, high=MAX_VEHICLE_RADIUS,
                                    unit=" m")
        try:
            cur = np.asarray(current, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"current must be a 3-vector in m/s, got {current!r}") from exc
        if cur.shape != (3,) or not np.all(np.isfinite(cur)):
            raise ConfigError(f"current must be a finite 3-vector in m/s, got {current!r}")
        if np.any(np.abs(cur) > MAX_SPEED):
            raise ConfigError(f"current must have components in [-{MAX_SPEED:g}, "
                              f"{MAX_SPEED:g}] m/s, got {current!r}")
        self.current = cur.copy()
        self.current.setflags(write=False)
        self.fin_max = finite_number(fin_max, "fin_max", low=MIN_FIN, unit=" rad")
        if self.fin_max > math.radians(45.0):
            raise ConfigError(f"fin_max must be <= 45 deg (0.785 rad), got {fin_max!r}")
        self.fin_rate = finite_number(fin_rate, "fin_rate", low=MIN_FIN, high=MAX_FIN_RATE,
                                      unit=" rad/s")
        self.thrust_tau = finite_number(thrust_tau, "thrust_tau", low=0, high=MAX_TAU, unit=" s")
        self.max_substep = finite_number(max_substep, "max_substep", low=MIN_SUBSTEP,
                                         unit=" s")
        if self.max_substep > 0.1:
            raise ConfigError(
                f"max_substep must be <= 0.1 s for RK4 stability, got {max_substep!r}"
            )
        k = finite_number(autopilot_speed, "autopilot_speed", low=MIN_RESPONSE,
                          high=MAX_RESPONSE)
        gains = {} if k == 1.0 else response_gains(k)
        if autopilot is None:
            autopilot = HeadingDepthAutopilot(
                **gains,
                # the heading reference may slew a quarter faster than the vehicle can turn
                heading_rate_max=1.25 * self.speed / params.turn_radius,
                fin_max=self.fin_max,
                drag_coefficient=params.drag_coefficient,
                thrust_min=params.thrust_min,
                thrust_max=params.thrust_max,
            )
        elif gains:
            raise ConfigError("autopilot_speed: only for the default autopilot (give the "
                              "autopilot its own gains instead)")
        elif not isinstance(autopilot, HeadingDepthAutopilot):
            raise ConfigError(
                f"autopilot must be a HeadingDepthAutopilot or None, got {type(autopilot).__name__}"
            )
        self.autopilot = autopilot
        if not isinstance(course_compensation, bool):
            raise ConfigError(f"course_compensation must be true or false, got "
                              f"{course_compensation!r}")
        self.energy_weights = np.array([1.0, 1.0, 1.0 / (params.thrust_max - params.thrust_min)])
        self.energy_weights.setflags(write=False)
        cx, cy, cz = cur.tolist()
        self._cur_world = (cx, cy, cz)
        #: compensate the crab angle: only with a horizontal current (bit-identical runs
        #: in still water or a vertical current)
        self.course_compensation = course_compensation
        self._crab = course_compensation and (cx != 0.0 or cy != 0.0)
        self._rhs = make_rhs(params, (cx, -cy, -cz))
        # the compiled step (apfnav.sim.jit_vehicle) for the default autopilot's class,
        # unless a subclass changes the dynamics or the state
        self._jit = None
        cls = type(self)
        if (type(autopilot) is HeadingDepthAutopilot and _cjit.enabled()
                and (cls._actuate, cls._integrate, cls._make_state)
                == (AUV._actuate, AUV._integrate, AUV._make_state)):
            from apfnav.sim.jit_vehicle import AUV_BUFFER, auv_kernel, load

            self._jit = load(auv_kernel, rhs_source(params, current_args=True))
            self._jbuf = np.zeros(AUV_BUFFER)
        self._state: VehicleState | None = None
        self.reset(np.zeros(3))

    # ------------------------------------------------------------------ public API
    @property
    def state(self) -> VehicleState:
        """The current state (frozen; a new object after every step)."""
        return self._state

    @property
    def reaction_distance(self) -> float:
        """Distance the vehicle needs to turn away from an obstacle ahead, m: its turn
        radius at full rudder (a fact of its dynamics the avoidance controller uses)."""
        return float(self.params.turn_radius)

    @property
    def reaction_time(self) -> float:
        """Time of a quarter turn at full rudder and cruise speed, s."""
        return 0.5 * math.pi * float(self.params.turn_radius) / self.speed

    @property
    def max_speed(self) -> float:
        """Straight-line speed at full thrust, m/s (commanded speeds are clipped to it)."""
        return self._max_speed

    def reset(self, position, yaw: float = 0.0, pitch: float = 0.0) -> VehicleState:
        """Place the vehicle at ``position`` (world, m), in steady straight flight at
        the cruise speed, with the given yaw and pitch (rad), fins centred, t = 0."""
        pos = as_position(position, 3)
        yaw = as_angle(yaw, "yaw")
        pitch = as_angle(pitch, "pitch")
        if abs(pitch) >= 0.5 * math.pi - 1e-3:
            raise InputError(f"pitch must be within (-pi/2, pi/2) rad, got {pitch!r}")
        # internal NED state: u v w p q r  x_n y_e z_d  phi theta psi
        self._s = (self.speed, 0.0, 0.0, 0.0, 0.0, 0.0, pos[0], -pos[1], -pos[2], 0.0, pitch, -yaw)
        self._t = 0.0
        self._dr = 0.0
        self._ds = 0.0
        self._thrust = min(self.params.thrust_for_speed(self.speed), self.params.thrust_max)
        self.autopilot.reset()
        self._jwhere = "python"
        if self._jit is not None:
            # constants read at every reset (the reference code reads them at every step)
            ap = self.autopilot
            self._japc = np.array([float(getattr(ap, k)) for k in AUTOPILOT_CONSTANTS])
            P = self.params
            self._jvc = np.array([self.fin_max, self.fin_rate, P.thrust_min, P.thrust_max,
                                  self.thrust_tau, *self._cur_world, float(self._crab)],
                                 dtype=float)
        self._state = self._make_state()
        return self._state

    def _step_compiled(self, d: tuple[float, ...], u_cmd: float, h: float, n: int,
                       h_total: float, steps: int) -> list[VehicleState]:
        """``steps`` :meth:`step` calls in one call of the compiled kernel. The state
        (with the actuators and the autopilot's references and integrators) then lives in
        its buffer; the
        Python attributes are loaded into it after a :meth:`reset` or a
        :meth:`step_actuators` and written back (:meth:`_sync`) before one."""
        b = self._jbuf
        if self._jwhere == "python":  # reset() or step_actuators() since the last call
            ap = self.autopilot
            nan = math.nan
            b[:] = (*self._s, self._dr, self._ds, self._thrust,
                    nan if ap._psi_hold is None else ap._psi_hold,
                    nan if ap._psi_ref is None else ap._psi_ref,
                    nan if ap._gamma_ref is None else ap._gamma_ref,
                    ap._i_psi, ap._i_path, ap._i_theta, ap._i_speed)
        out = np.empty((steps, 13))
        self._jit(b, self._japc, self._jvc, d[0], d[1], d[2], u_cmd, h, n, out)
        self._jwhere = "buffer"
        states = []
        t = self._t
        speeds = out[:, 9].tolist()
        for i in range(steps):
            o = out[i]
            t = t + h_total
            states.append(new_state(t, o[0:3], o[3:6], o[6:9], speeds[i], o[10:13]))
        self._t = t
        self._state = states[-1]
        return states

    def _advance_compiled(self, direction, dt: float, speed: float | None,
                          steps: int) -> list[VehicleState]:
        """:meth:`advance` with the compiled kernel (``steps`` already checked)."""
        d = as_direction(direction, 3)
        h_total = as_dt(dt)
        u_cmd = as_speed(speed, self.speed, self._max_speed)
        if u_cmd < self.min_speed:
            u_cmd = self.min_speed
        n = max(1, math.ceil(h_total / self.max_substep - 1e-9))
        return self._step_compiled(d, u_cmd, h_total / n, n, h_total, steps)

    def _compiled_advancer(self, dt: float):
        """:meth:`advancer`: the substeps of ``dt`` once, then per call the unit
        direction and the speed's clipping of :meth:`_advance_compiled`."""
        n = max(1, math.ceil(dt / self.max_substep - 1e-9))
        h = dt / n
        top, low = self._max_speed, self.min_speed
        compiled = self._step_compiled

        def run(direction: np.ndarray, speed: float, steps: int) -> list[VehicleState]:
            d = unit_tuple(direction, 3)
            if (d is None or type(speed) is not float or not 0.0 <= speed < math.inf
                    or type(steps) is not int or steps < 1):
                return self.advance(direction, dt, speed, steps)
            u_cmd = speed if speed < top else top
            return compiled(d, u_cmd if u_cmd >= low else low, h, n, dt, steps)

        return run

    def _sync(self) -> None:
        """Write the compiled step's buffer back into the Python attributes (the state,
        the actuators, the autopilot's references and integrators)."""
        if self._jit is None or self._jwhere != "buffer":
            return
        vals = self._jbuf.tolist()
        self._s = tuple(vals[:12])
        self._dr, self._ds, self._thrust = vals[12], vals[13], vals[14]
        ap = self.autopilot
        (ap._psi_hold, ap._psi_ref, ap._gamma_ref, ap._i_psi, ap._i_path, ap._i_theta,
         ap._i_speed) = (None if math.isnan(x) else x for x in vals[15:])
        self._jwhere = "python"

    def step(self, direction, dt: float, speed: float | None = None) -> VehicleState:
        """Fly towards the world-frame ``direction`` for ``dt`` s at the commanded ``speed``
        (m/s through the water; None = the cruise ``speed``; clipped to
        ``[min_speed, max_speed]``)."""
        d = as_direction(direction, 3)
        h_total = as_dt(dt)
        u_cmd = as_speed(speed, self.speed, self._max_speed)
        if u_cmd < self.min_speed:
            u_cmd = self.min_speed
        n = max(1, math.ceil(h_total / self.max_substep - 1e-9))
        h = h_total / n
        t_end = self._t + h_total
        if self._jit is not None:
            return self._step_compiled(d, u_cmd, h, n, h_total, 1)[0]
        ap = self.autopilot.update
        cx, cy, cz = self._cur_world
        for _ in range(n):
            u, v, w, p, q, r, _xn, _ye, _zd, phi, theta, psi = self._s
            sph = _sin(phi)
            cph = _cos(phi)
            sth = _sin(theta)
            cth = _cos(theta)
            sps = _sin(psi)
            cps = _cos(psi)
            # world-frame velocity over ground (x = north, y = -east, z = -down)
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
            dc = course_direction(d, cx, cy, u * cth) if self._crab else d
            # world conventions: yaw = -psi, yaw rate = -psi_dot, pitch = theta
            rc, sc, tc = ap(dc, u_cmd, -psi, theta, -qs_rc / cth, q * cph - r * sph, gamma, u, h)
            self._actuate(rc, sc, tc, h)
            self._integrate(h)
        self._t = t_end
        self._state = self._make_state()
        return self._state

    def step_actuators(
        self, rudder: float, elevator: float, thrust: float, dt: float
    ) -> VehicleState:
        """Advance ``dt`` s with direct actuator commands, bypassing the autopilot.

        The commands are still saturated (``fin_max``, thrust limits) and the actuators
        still obey the fin rate limit and the thrust lag. For open-loop manoeuvres
        (turning circles, zig-zags) and system identification.
        """
        h_total = as_dt(dt)
        self._sync()
        cmds = []
        for name, value in (("rudder", rudder), ("elevator", elevator), ("thrust", thrust)):
            x = as_angle(value, name)  # finite float check
            cmds.append(x)
        n = max(1, math.ceil(h_total / self.max_substep - 1e-9))
        h = h_total / n
        t_end = self._t + h_total
        for _ in range(n):
            self._actuate(cmds[0], cmds[1], cmds[2], h)
            self._integrate(h)
        self._t = t_end
        self._state = self._make_state()
        return self._state

    # ------------------------------------------------------------------ internals
    def _actuate(self, rc: float, sc: float, tc: float, h: float) -> None:
        """Saturate, rate-limit (fins) and lag (thrust) the commands over one substep."""
        fmax = self.fin_max
        step = self.fin_rate * h
        rc = fmax if rc > fmax else -fmax if rc < -fmax else rc
        sc = fmax if sc > fmax else -fmax if sc < -fmax else sc
        d = rc - self._dr
        self._dr += step if d > step else -step if d < -step else d
        d = sc - self._ds
        self._ds += step if d > step else -step if d < -step else d
        P = self.params
        tc = P.thrust_max if tc > P.thrust_max else P.thrust_min if tc < P.thrust_min else tc
        if self.thrust_tau > 0.0:
            self._thrust += (tc - self._thrust) * (1.0 - math.exp(-h / self.thrust_tau))
        else:
            self._thrust = tc

    def _integrate(self, h: float) -> None:
        """One RK4 step of length ``h`` with the actuators held (unrolled for speed)."""
        f = self._rhs
        dr, ds, T = self._dr, self._ds, self._thrust
        u, v, w, p, q, r, x, y, z, ph, th, ps = self._s
        hh = 0.5 * h
        a1, b1, c1, d1, e1, f1, g1, h1, i1, j1, k1, l1 = f(u, v, w, p, q, r, ph, th, ps, dr, ds, T)
        a2, b2, c2, d2, e2, f2, g2, h2, i2, j2, k2, l2 = f(
            u + hh * a1, v + hh * b1, w + hh * c1, p + hh * d1, q + hh * e1, r + hh * f1,
            ph + hh * j1, th + hh * k1, ps + hh * l1, dr, ds, T,
        )  # fmt: skip
        a3, b3, c3, d3, e3, f3, g3, h3, i3, j3, k3, l3 = f(
            u + hh * a2, v + hh * b2, w + hh * c2, p + hh * d2, q + hh * e2, r + hh * f2,
            ph + hh * j2, th + hh * k2, ps + hh * l2, dr, ds, T,
        )  # fmt: skip
        a4, b4, c4, d4, e4, f4, g4, h4, i4, j4, k4, l4 = f(
            u + h * a3, v + h * b3, w + h * c3, p + h * d3, q + h * e3, r + h * f3,
            ph + h * j3, th + h * k3, ps + h * l3, dr, ds, T,
        )  # fmt: skip
        h6 = h / 6.0
        self._s = (
            u + h6 * (a1 + 2.0 * (a2 + a3) + a4),
            v + h6 * (b1 + 2.0 * (b2 + b3) + b4),
            w + h6 * (c1 + 2.0 * (c2 + c3) + c4),
            p + h6 * (d1 + 2.0 * (d2 + d3) + d4),
            q + h6 * (e1 + 2.0 * (e2 + e3) + e4),
            r + h6 * (f1 + 2.0 * (f2 + f3) + f4),
            x + h6 * (g1 + 2.0 * (g2 + g3) + g4),
            y + h6 * (h1 + 2.0 * (h2 + h3) + h4),
            z + h6 * (i1 + 2.0 * (i2 + i3) + i4),
            ph + h6 * (j1 + 2.0 * (j2 + j3) + j4),
            th + h6 * (k1 + 2.0 * (k2 + k3) + k4),
            ps + h6 * (l1 + 2.0 * (l2 + l3) + l4),
        )

    def _make_state(self) -> VehicleState:
        u, v, w, p, q, r, xn, ye, zd, phi, theta, psi = self._s
        sph, cph = _sin(phi), _cos(phi)
        sth, cth = _sin(theta), _cos(theta)
        sps, cps = _sin(psi), _cos(psi)
        cx, cy, cz = self._cur_world
        vn = cps * cth * u + (cps * sth * sph - sps * cph) * v + (sps * sph + cps * cph * sth) * w
        ve = sps * cth * u + (cps * cph + sph * sth * sps) * v + (sth * sps * cph - cps * sph) * w
        vd = -sth * u + cth * sph * v + cth * cph * w
        return make_state(
            self._t,
            (xn, -ye, -zd),
            (vn + cx, -ve + cy, -vd + cz),
            (wrap_angle(phi), theta, wrap_angle(-psi)),
            u,
            (self._dr, self._ds, self._thrust),
        )

    def __repr__(self) -> str:
        return (
            f"AUV(params={self.params.name!r}, speed={self.speed}, radius={self.radius}, "
            f"current={self.current.tolist()}, fin_max={self.fin_max:.4f}, "
            f"fin_rate={self.fin_rate:.4f}, thrust_tau={self.thrust_tau}"
            + (", course_compensation=True)" if self.course_compensation else ")")
        )
