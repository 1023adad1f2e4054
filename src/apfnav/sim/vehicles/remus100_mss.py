"""REMUS 100 after Fossen's MSS model: a spheroid hull with linear and strip-theory damping.

This is the second REMUS 100 parameter set of :class:`~apfnav.sim.vehicles.AUV`, and its
default. It follows the ``remus100`` model of the Marine Systems Simulator (MSS), which
implements the cylinder-shaped AUV of Fossen's handbook:

* [F21] T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
  Wiley, 2021, sec. 8.4.2 (the model MSS cites for its hydrodynamics);
* [MSS] T. I. Fossen and T. Perez, Marine Systems Simulator,
  https://github.com/cybergalactic/MSS, function ``VESSELS/remus100.m``, revision of
  2024-02-13 ("Calibration of the model parameters"), with the library functions it
  calls (``spheroid``, ``imlay61``, ``Dmtrx``, ``forceLiftDrag``, ``coeffLiftDrag``,
  ``crossFlowDrag``, ``Hoerner``);
* [A00] B. Allen, W. S. Vorus and T. Prestero, "Propulsion system performance enhancements
  on REMUS AUVs", OCEANS 2000, pp. 1869-1873, doi:10.1109/OCEANS.2000.882209 (the axial
  drag coefficient and the propeller that MSS calibrates against).

The structure differs from Prestero's (:mod:`apfnav.sim.vehicles.remus100`): the hull is
a prolate spheroid (mass, inertia and Lamb's added mass from L and D); the Munk moments
and the other added-mass lift terms in pitch and yaw are set to zero; yaw and pitch are
damped linearly (a 1 s yaw time constant, a pitch damping ratio 0.8) plus the cross-flow
drag of the hull integrated by strip theory; the hull lift and drag follow a wing
profile in the vertical plane; each fin pair gives a lift ``0.5 rho U^2 A C_L delta``.
This model is what gives the published steady turn of about 21 m at 15 deg of rudder
and 1.5 m/s (apfnav measures 20.8 m).

Everything here is SI and in the NED body frame of Fossen (origin CO at the centre of
buoyancy, x forward, y starboard, z down). Fin signs are the apfnav (Prestero) ones:
``rudder > 0`` turns to port, ``elevator > 0`` pitches the nose down; see
``docs/vehicles.md`` for the mapping to MSS's signs and for every departure from MSS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from apfnav.errors import ConfigError
from apfnav.sim.checks import real_magnitude
from apfnav.sim.vehicles._codegen import sum_source

__all__ = ["REMUS100_MSS", "FossenAUVParams", "mss_model_parts"]

#: Hoerner's 2D cross-flow drag coefficient of a circular section, as MSS ``Hoerner(B, T)``
#: gives it for B = T = D (B/2T = 0.5): linear interpolation of its tabulated curve
#: between (0.493252, 1.21082) and (0.558473, 1.08356) [MSS].
HOERNER_CD_CIRCLE = 1.21082 + (0.5 - 0.493252) * (1.08356 - 1.21082) / (0.558473 - 0.493252)

# Propeller roll torque per unit of net thrust [MSS]: remus100.m applies K_prop / 10 as the
# roll moment and (1 - t) X_prop (t = 0.1) as the thrust, with X_prop and K_prop from the
# linearised Wageningen B3-71.8 curves (D = 0.14 m). In straight flight (thrust = drag ~ U^2)
# the advance number is constant, so the ratio is too: 0.0373 N m / 13.75 N at 1.5 m/s,
# the same at 1.2-2.5 m/s. Computed here from the MSS propeller data.
_RHO = 1026.0
_D_PROP = 0.14
_KT0, _KTMAX, _KQ0, _KQMAX, _JMAX = 0.4566, 0.1798, 0.0700, 0.0312, 0.6632


def _mss_roll_torque_per_thrust() -> float:
    U = 1.5
    drag = 0.5 * _RHO * 0.42 * math.pi * 0.095**2 * U * U  # net thrust to hold U [A00, MSS]
    va_d = 0.944 * U / _D_PROP  # advance speed / D, wake fraction 0.056 [MSS]
    kt1 = (_KTMAX - _KT0) / _JMAX
    # (1 - t) rho D^4 (KT0 n^2 + kt1 (Va/D) n) = drag, solved for n > 0
    c = drag / (0.9 * _RHO * _D_PROP**4)
    n = (-kt1 * va_d + math.sqrt((kt1 * va_d) ** 2 + 4.0 * _KT0 * c)) / (2.0 * _KT0)
    torque = _RHO * _D_PROP**5 * (_KQ0 * n * n + (_KQMAX - _KQ0) / _JMAX * va_d * n) / 10.0
    return torque / drag


@dataclass(frozen=True, slots=True)
class FossenAUVParams:
    """Parameters of Fossen's cylinder-shaped AUV model [F21, MSS] (primary values only).

    The mass, inertia, added mass, damping matrix and force coefficients are derived from
    these exactly as MSS derives them (see the properties and ``docs/vehicles.md``).
    Units: kg, m, N, s, rad.
    """

    name: str = "REMUS 100 (Fossen 2021, MSS remus100)"
    #: steady turn radius at full (15 deg) rudder and 1.5 m/s, m, as this simulator gives it
    #: (checked by tests/sim/test_auv.py); the controller's reaction distance.
    turn_radius: float = 20.8

    # --- hull [MSS remus100.m] ---
    length: float = 1.6  # m, L (the spheroid's major axis: a = L/2)
    diameter: float = 0.19  # m, D (b = D/2)
    rho: float = 1026.0  # kg/m^3, sea water (hydrodynamics and added mass) [MSS]
    rho_hull: float = 1025.0  # kg/m^3, density of the spheroid's mass [MSS spheroid.m]
    gravity: float = 9.81  # m/s^2 (MSS: 9.82, WGS-84 at Trondheim; no effect on W = B)
    zg: float = 0.02  # m, CG below the CB (origin) [MSS]
    r44: float = 0.3  # added roll inertia A44 = r44 * Ix [MSS]
    planform_ratio: float = 0.7  # planform area S = 0.7 L D [MSS]
    Cd_axial: float = 0.42  # axial drag coefficient on the frontal area pi b^2 [A00, MSS]
    oswald: float = 0.7  # Oswald efficiency of the hull as a wing [MSS coeffLiftDrag.m]
    Cd_crossflow: float = HOERNER_CD_CIRCLE  # 2D cross-flow drag coefficient [MSS Hoerner]
    # Span of the strip-theory cross-flow integral, m. MSS crossFlowDrag.m sums 21 strips of
    # width L/20 centred at x = -L/2, ..., L/2: the midpoint rule over 1.05 L. apfnav
    # integrates exactly over that span, which reproduces MSS's forces (set it to
    # ``length`` for the integral over the hull itself: 19.5 m instead of 20.8 m turn).
    crossflow_span: float = 1.6 * 21 / 20

    # --- fins [MSS remus100.m]: two rudder fins and two stern planes at x = -L/2 ---
    rudder_area: float = 2 * 0.00665  # m^2, A_r = 2 S_fin
    stern_area: float = 2 * 0.00665  # m^2, A_s = 2 S_fin
    CL_delta_r: float = 0.5  # rudder lift coefficient, 1/rad
    CL_delta_s: float = 0.7  # stern-plane lift coefficient, 1/rad

    # --- linear damping [MSS remus100.m, Dmtrx.m] ---
    T_surge: float = 20.0  # s
    T_sway: float = 20.0  # s (also heave: T3 = T2)
    zeta_roll: float = 0.3
    zeta_pitch: float = 0.8
    T_yaw: float = 1.0  # s
    damping_decay: float = 3.0  # s/m: surge and sway damping scaled by exp(-3 U_r) [MSS]

    # --- propulsion ---
    roll_torque_per_thrust: float = _mss_roll_torque_per_thrust()  # m, see above [MSS]
    # Thrust limits of the apfnav model: the net thrust is the actuator (MSS commands rpm).
    # 38.2 N balances the axial drag at 2.5 m/s, the top speed MSS quotes (at 1493 rpm on
    # its propeller curve; its 1525 rpm limit would give 41.2 N). No reverse thrust.
    thrust_min: float = 0.0  # N
    thrust_max: float = 38.2  # N

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "name":
                if not isinstance(value, str):
                    raise ConfigError(f"FossenAUVParams.name must be a str, got {value!r}")
                continue
            real_magnitude(value, f"FossenAUVParams.{f.name}")
        for name in (
            "length", "diameter", "rho", "rho_hull", "gravity", "planform_ratio",
            "Cd_axial", "oswald", "crossflow_span", "T_surge", "T_sway", "T_yaw",
        ):  # fmt: skip
            if getattr(self, name) <= 0.0:
                raise ConfigError(
                    f"FossenAUVParams.{name} must be > 0, got {getattr(self, name)!r}"
                )
        for name in (
            "zg", "r44", "Cd_crossflow", "rudder_area", "stern_area", "CL_delta_r",
            "CL_delta_s", "zeta_roll", "zeta_pitch", "damping_decay",
        ):  # fmt: skip
            if getattr(self, name) < 0.0:
                raise ConfigError(
                    f"FossenAUVParams.{name} must be >= 0, got {getattr(self, name)!r}"
                )
        if self.zg == 0.0:
            raise ConfigError("FossenAUVParams.zg must be > 0 (metacentric stability)")
        if self.diameter >= self.length:
            raise ConfigError(
                "FossenAUVParams.diameter must be < length (a prolate spheroid), got "
                f"{self.diameter!r} >= {self.length!r}"
            )
        if not (0.0 <= self.thrust_min < self.thrust_max):
            raise ConfigError(
                "FossenAUVParams.thrust_min/thrust_max must satisfy 0 <= thrust_min < "
                f"thrust_max, got {self.thrust_min!r}, {self.thrust_max!r}"
            )

    # ------------------------------------------------------------ rigid body [MSS spheroid.m]
    @property
    def mass(self) -> float:
        """Mass of the spheroid, ``4/3 pi rho_hull a b^2``, kg (31.0 kg for the REMUS 100)."""
        a, b = 0.5 * self.length, 0.5 * self.diameter
        return 4.0 / 3.0 * math.pi * self.rho_hull * a * b * b

    @property
    def inertia(self) -> tuple[float, float, float]:
        """(Ix, Iy, Iz) of the solid spheroid about its centre, kg m^2."""
        a, b, m = 0.5 * self.length, 0.5 * self.diameter, self.mass
        iy = 0.2 * m * (a * a + b * b)
        return 0.4 * m * b * b, iy, iy

    @property
    def weight(self) -> float:
        """W = m g, N."""
        return self.mass * self.gravity

    @property
    def buoyancy(self) -> float:
        """B = W: the MSS model is neutrally buoyant, N."""
        return self.weight

    # --------------------------------------------------- added mass [MSS imlay61.m, Lamb]
    @property
    def added_mass(self) -> tuple[float, float, float, float, float, float]:
        """Diagonal added mass (A11, A22, A33, A44, A55, A66) of the spheroid, positive.

        Lamb's k-factors k1, k2, k' of a prolate spheroid with eccentricity
        ``e = sqrt(1 - (b/a)^2)`` applied to the displaced mass and inertia at ``rho``;
        ``A44 = r44 Ix`` (a spheroid has none; MSS adds it for the fins and propeller).
        """
        a, b = 0.5 * self.length, 0.5 * self.diameter
        mf = 4.0 / 3.0 * math.pi * self.rho * a * b * b
        ix, iy = 0.4 * mf * b * b, 0.2 * mf * (a * a + b * b)
        e = math.sqrt(1.0 - (b / a) ** 2)
        lg = math.log((1.0 + e) / (1.0 - e))
        alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * lg - e)
        beta0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e**3) * lg
        k1 = alpha0 / (2.0 - alpha0)
        k2 = beta0 / (2.0 - beta0)
        kp = (
            e**4
            * (beta0 - alpha0)
            / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta0 - alpha0)))
        )
        return mf * k1, mf * k2, mf * k2, self.r44 * ix, kp * iy, kp * iy

    def _rigid_body_matrix(self) -> np.ndarray:
        m = self.mass
        ix, iy, iz = self.inertia
        H = _h_matrix(self.zg)
        return H.T @ np.diag([m, m, m, ix, iy, iz]) @ H

    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A about the CO (6x6, constant) [MSS remus100.m]."""
        return self._rigid_body_matrix() + np.diag(self.added_mass)

    # --------------------------------------------------------- damping [MSS Dmtrx.m]
    @property
    def linear_damping(self) -> tuple[float, float, float, float, float, float]:
        """Diagonal linear damping (D11 ... D66), before the exp(-3 U) factor on D11, D22.

        ``M_ii / T`` in surge, sway, heave (T3 = T2) and yaw; ``2 zeta w M_ii`` in roll
        and pitch with ``w = sqrt(W zg / M_ii)``.
        """
        M = self.mass_matrix()
        W = self.weight
        w4 = math.sqrt(W * self.zg / float(M[3, 3]))
        w5 = math.sqrt(W * self.zg / float(M[4, 4]))
        return (
            float(M[0, 0]) / self.T_surge,
            float(M[1, 1]) / self.T_sway,
            float(M[2, 2]) / self.T_sway,
            float(M[3, 3]) * 2.0 * self.zeta_roll * w4,
            float(M[4, 4]) * 2.0 * self.zeta_pitch * w5,
            float(M[5, 5]) / self.T_yaw,
        )

    # ------------------------------------------ hull lift and drag [MSS forceLiftDrag.m]
    @property
    def planform_area(self) -> float:
        """S = planform_ratio L D, m^2."""
        return self.planform_ratio * self.length * self.diameter

    @property
    def lift_slope(self) -> float:
        """Hull lift slope ``CL_alpha = pi AR / (1 + sqrt(1 + (AR/2)^2))``, AR = D^2 / S."""
        ar = self.diameter**2 / self.planform_area
        return math.pi * ar / (1.0 + math.sqrt(1.0 + (0.5 * ar) ** 2))

    @property
    def drag_coefficient(self) -> float:
        """Axial drag ``0.5 rho S CD_0 = 0.5 rho Cd pi b^2`` (kg/m): drag = this * U^2."""
        return 0.5 * self.rho * self.Cd_axial * math.pi * (0.5 * self.diameter) ** 2

    def thrust_for_speed(self, speed: float) -> float:
        """Thrust balancing the drag at ``speed`` in straight, level flight, N.

        Axial drag plus the surge damping ``D11 exp(-3 U) U`` (0.2 % of it at 1.5 m/s).
        """
        d11 = (self.mass + self.added_mass[0]) / self.T_surge  # = linear_damping[0]
        return (
            self.drag_coefficient * speed * abs(speed)
            + d11 * math.exp(-self.damping_decay * abs(speed)) * speed
        )

    @property
    def max_speed(self) -> float:
        """Straight-line speed at ``thrust_max``, m/s (2.50 m/s for the REMUS 100)."""
        lo, hi = 0.0, math.sqrt(self.thrust_max / self.drag_coefficient) + 1.0
        for _ in range(80):  # bisection: thrust_for_speed is increasing for U >= 0
            mid = 0.5 * (lo + hi)
            if self.thrust_for_speed(mid) < self.thrust_max:
                lo = mid
            else:
                hi = mid
        return lo


def _skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _h_matrix(zg: float) -> np.ndarray:
    """Fossen's transformation H(r_g) from the CG to the CO, r_g = (0, 0, zg)."""
    H = np.eye(6)
    H[:3, 3:] = _skew([0.0, 0.0, zg]).T
    return H


_NU = ("u", "v", "w", "p", "q", "r")

# CA entries MSS sets to zero (1-based (row, col) of remus100.m): the Munk moments in pitch
# and yaw and their counterparts, "CA-terms in roll, pitch and yaw can destabilize the
# model if quadratic rotational damping is missing" [MSS].
_CA_ZEROED = ((5, 3), (3, 5), (5, 1), (1, 5), (6, 1), (1, 6), (6, 2), (2, 6))


def _coriolis_terms(P: FossenAUVParams) -> list[dict[str, float]]:
    """``-C_RB(nu) nu - C_A(nu) nu`` of [MSS] as bilinear terms per DOF.

    C_RB is the linear-velocity-independent form of ``spheroid.m`` (it depends on p, q, r
    only, which makes the relative-velocity equations exact in an irrotational current);
    C_A is ``m2c(M_A, nu)`` with the entries of ``_CA_ZEROED`` removed. Returns, per DOF,
    ``{factor: coefficient}`` with factors like ``"u*r"``.
    """
    m = P.mass
    ig = np.diag(P.inertia)
    H = _h_matrix(P.zg)
    ma = np.diag(P.added_mass)
    out: list[dict[str, float]] = [{} for _ in range(6)]

    def add(k: int, i: int, j: int, c: float) -> None:
        i, j = min(i, j), max(i, j)
        key = f"{_NU[i]}*{_NU[j]}"
        out[k][key] = out[k].get(key, 0.0) + c

    for i in range(3):  # C_RB(omega) nu = sum_i omega_i C_i nu
        e = np.zeros(3)
        e[i] = 1.0
        c_cg = np.zeros((6, 6))
        c_cg[:3, :3] = m * _skew(e)
        c_cg[3:, 3:] = -_skew(ig @ e)
        Ci = H.T @ c_cg @ H
        for k in range(6):
            for j in range(6):
                add(k, 3 + i, j, -Ci[k, j])
    for j in range(6):  # C_A(nu) nu = sum_j nu_j C_j nu (C_A is linear in nu)
        e = np.zeros(6)
        e[j] = 1.0
        n1 = ma[:3, :3] @ e[:3] + ma[:3, 3:] @ e[3:]
        n2 = ma[3:, :3] @ e[:3] + ma[3:, 3:] @ e[3:]
        Cj = np.zeros((6, 6))
        Cj[:3, 3:] = -_skew(n1)
        Cj[3:, :3] = -_skew(n1)
        Cj[3:, 3:] = -_skew(n2)
        for r_, c_ in _CA_ZEROED:
            Cj[r_ - 1, c_ - 1] = 0.0
        for k in range(6):
            for l_ in range(6):
                add(k, j, l_, -Cj[k, l_])
    # drop round-off residues of terms that cancel exactly (e.g. (A22 - A33) v w)
    scale = max(abs(c) for d in out for c in d.values())
    return [{f: c for f, c in d.items() if abs(c) > 1e-12 * scale} for d in out]


def mss_model_parts(P: FossenAUVParams) -> tuple[np.ndarray, list[str], dict[str, str]]:
    """Mass matrix, precomputed source lines and force expressions of the MSS model.

    Used by :func:`apfnav.sim.vehicles.auv.rhs_source`. The right-hand side is

    ``M nu_dot = tau_fins + tau_prop + tau_liftdrag + tau_crossflow - C(nu) nu - D nu - g``

    with the relative velocity ``nu`` (see ``docs/vehicles.md``, section 5). Inputs
    ``dr``, ``ds`` are in apfnav's (Prestero's) fin signs.
    """
    a = 0.5 * P.length
    rho = P.rho
    S = P.planform_area
    cla = P.lift_slope
    cd0 = P.Cd_axial * math.pi * (0.5 * P.diameter) ** 2 / S
    ar = P.diameter**2 / S
    d11, d22, d33, d44, d55, d66 = P.linear_damping
    kc = 0.5 * rho * P.diameter * P.Cd_crossflow  # cross-flow drag per unit length and v|v|
    h = 0.5 * P.crossflow_span  # the integrals run over x in [-h, h]
    c1, c2, c3 = kc * 2.0 * h, kc * 2.0 / 3.0 * h**3, kc * 4.0 / 3.0 * h**3
    cr = 0.5 * rho * P.rudder_area * P.CL_delta_r
    cs = 0.5 * rho * P.stern_area * P.CL_delta_s
    q_s = 0.5 * rho * S

    def crossflow(vel: str, rate: str, force: str, moment: str) -> list[str]:
        # exact strip integrals over x in [-h, h] of -kc |f| f and -kc x |f| f,
        # f = vel + x rate (MSS crossFlowDrag.m sums 21 strips of the same integrand)
        return [
            f"    f1 = {vel} - {h!r}*{rate}",
            f"    f2 = {vel} + {h!r}*{rate}",
            "    if f1*f2 >= 0.0:",  # no sign change along the hull: polynomial
            f"        if {vel} >= 0.0:",
            f"            {force} = -{c1!r}*{vel}*{vel} - {c2!r}*{rate}*{rate}",
            f"            {moment} = -{c3!r}*{vel}*{rate}",
            "        else:",
            f"            {force} = {c1!r}*{vel}*{vel} + {c2!r}*{rate}*{rate}",
            f"            {moment} = {c3!r}*{vel}*{rate}",
            "    else:",  # the cross-flow changes sign along the hull (then rate != 0)
            "        s3 = f1*f1*f1 + f2*f2*f2",
            f"        ar_ = abs({rate})",
            f"        {force} = -{kc / 3.0!r}*s3/ar_",
            f"        {moment} = -{kc!r}*(0.25*(f1*f1*f1*f1 + f2*f2*f2*f2)"
            f" - {vel}*s3/3.0)/({rate}*ar_)",
        ]

    pre = [
        "    Urh2 = u*u + v*v",
        "    Urv2 = u*u + w*w",
        "    Ur2 = Urh2 + w*w",
        f"    eU = _exp(-{P.damping_decay!r}*_sqrt(Ur2))",
        # hull as a wing in the vertical plane, angle of attack alpha = atan2(w, u)
        "    if Urv2 > 0.0:",
        "        Urv = _sqrt(Urv2)",
        "        ca = u/Urv",
        "        sa = w/Urv",
        "        al = _atan2(w, u)",
        "    else:",
        "        ca = 1.0",
        "        sa = 0.0",
        "        al = 0.0",
        f"    Fl = {q_s * cla!r}*Ur2*al",
        f"    Fd = Ur2*({q_s * cd0!r} + {q_s * cla * cla / (math.pi * P.oswald * ar)!r}*al*al)",
        "    Xld = sa*Fl - ca*Fd",
        "    Zld = -sa*Fd - ca*Fl",
        *crossflow("v", "r", "Ycf", "Ncf"),
        *crossflow("w", "q", "Zcf", "Mcf"),
    ]
    cor = _coriolis_terms(P)
    W, B = P.weight, P.buoyancy
    gz = P.zg * W  # restoring moments r_g x W k (CB at the origin), k = (-sth, cs, cc)
    extra: dict[str, list[tuple[float, str]]] = {
        "X": [
            (-(W - B), "sth"), (1.0, "Xld"), (-cr, "Urh2*dr*dr"), (-cs, "Urv2*ds*ds"),
            (-d11, "eU*u"), (1.0, "T"),
        ],
        "Y": [(W - B, "cs"), (1.0, "Ycf"), (cr, "Urh2*dr"), (-d22, "eU*v")],
        "Z": [(W - B, "cc"), (1.0, "Zld"), (1.0, "Zcf"), (-cs, "Urv2*ds"), (-d33, "w")],
        "K": [(-gz, "cs"), (-d44, "p"), (P.roll_torque_per_thrust, "T")],
        "M": [(-gz, "sth"), (1.0, "Mcf"), (-a * cs, "Urv2*ds"), (-d55, "q")],
        "N": [(1.0, "Ncf"), (-a * cr, "Urh2*dr"), (-d66, "r")],
    }  # fmt: skip
    forces = {}
    for k, (dof, terms) in enumerate(extra.items()):
        bilinear = [(c, f) for f, c in sorted(cor[k].items(), key=_term_order)]
        forces[dof] = sum_source([*bilinear, *terms])
    return P.mass_matrix(), pre, forces


def _term_order(item: tuple[str, float]) -> tuple[int, int]:
    i, j = item[0].split("*")
    return _NU.index(i), _NU.index(j)


#: The REMUS 100 of Fossen (2021) as the MSS ``remus100`` model implements it; the default
#: vehicle of :class:`~apfnav.sim.vehicles.AUV`.
REMUS100_MSS = FossenAUVParams()
