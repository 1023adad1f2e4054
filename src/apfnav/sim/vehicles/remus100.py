"""Parameters of a torpedo AUV of the REMUS 100 class (Prestero 2001).

All values are SI and expressed in Prestero's body frame: origin at the centre of
buoyancy, x forward, y starboard, z down (Fossen/SNAME convention). The AUV model
converts to the apfnav world frame (z up, yaw counter-clockwise) at its boundary;
see ``docs/vehicles.md``.

Source, unless noted: T. Prestero, *Verification of a six-degree of freedom simulation
model for the REMUS autonomous underwater vehicle*, MS thesis, MIT/WHOI, 2001, chapter 4
(vehicle parameters, mass properties and the tables of non-linear maneuvering
coefficients), referred to as [P01]. Coefficient names follow Prestero: ``Y_uudr`` is
Y_{uu delta_r}, ``X_uu`` is X_{u|u|}, ``Y_vv`` is Y_{v|v|} and so on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from apfnav.errors import ConfigError
from apfnav.sim.checks import real_magnitude

__all__ = ["AUVParams", "REMUS100"]


@dataclass(frozen=True, slots=True)
class AUVParams:
    """Rigid-body, hydrodynamic and propulsion parameters of a torpedo AUV.

    Units: kg, m, N, s, rad. Added-mass and damping coefficients carry Prestero's units
    (e.g. kg/m for ``X_uu``, kg m^2/rad for ``M_qdot``).
    """

    name: str = "REMUS 100 (Prestero 2001)"
    #: steady turn radius at full (15 deg) rudder and 1.5 m/s, m, as this simulator gives it
    #: (checked by tests/sim/test_auv.py); the controller's reaction distance.
    turn_radius: float = 4.0

    # --- geometry and mass properties [P01, vehicle parameters / mass properties] ---
    length: float = 1.33  # m, overall length [P01]
    diameter: float = 0.191  # m, maximum hull diameter [P01]
    weight: float = 299.0  # N, W = m g [P01]
    buoyancy: float = 306.0  # N, B (slightly positive, a surfacing safety margin) [P01]
    gravity: float = 9.81  # m/s^2
    xg: float = 0.0  # m, centre of gravity w.r.t. the origin at the CB [P01]
    yg: float = 0.0  # m [P01]
    zg: float = 0.0196  # m, CG 2 cm below the CB: metacentric roll/pitch stiffness [P01]
    xb: float = 0.0  # m, centre of buoyancy = origin [P01]
    yb: float = 0.0
    zb: float = 0.0
    Ixx: float = 0.177  # kg m^2 [P01]
    Iyy: float = 3.45  # kg m^2 [P01]
    Izz: float = 3.45  # kg m^2 [P01]

    # --- added mass [P01, added-mass coefficients] ---
    X_udot: float = -0.930  # kg
    Y_vdot: float = -35.5  # kg
    Y_rdot: float = 1.93  # kg m/rad
    Z_wdot: float = -35.5  # kg
    Z_qdot: float = -1.93  # kg m/rad
    K_pdot: float = -0.0704  # kg m^2/rad
    M_wdot: float = -1.93  # kg m
    M_qdot: float = -4.88  # kg m^2/rad
    N_vdot: float = 1.93  # kg m
    N_rdot: float = -4.88  # kg m^2/rad

    # --- axial force [P01, non-linear maneuvering coefficients: forces] ---
    X_uu: float = -1.62  # kg/m, axial drag (Cd = 0.2 on the frontal area)
    X_wq: float = -35.5  # kg/rad, added-mass cross-term
    X_qq: float = -1.93  # kg m/rad, added-mass cross-term
    X_vr: float = 35.5  # kg/rad, added-mass cross-term
    X_rr: float = -1.93  # kg m/rad, added-mass cross-term

    # --- lateral force ---
    # Y_vv: Prestero's table prints -1.31e3 kg/m but Z_ww = -1.31e2 kg/m; the hull is
    # axisymmetric and the cross-flow integral (0.5 rho Cdc * integral of d(x) dx with
    # Cdc = 1.1) gives about -1.3e2, so the printed Y_vv is taken as a typo (docs/vehicles.md).
    Y_vv: float = -131.0  # kg/m, cross-flow drag
    Y_rr: float = 0.632  # kg m/rad^2, cross-flow drag
    Y_uv: float = -28.6  # kg/m, body lift and fin lift
    Y_wp: float = 35.5  # kg/rad, added-mass cross-term
    Y_ur: float = 5.22  # kg/rad, added-mass cross-term and fin lift
    Y_pq: float = 1.93  # kg m/rad, added-mass cross-term
    Y_uudr: float = 9.64  # kg/(m rad), rudder lift

    # --- vertical force ---
    Z_ww: float = -131.0  # kg/m, cross-flow drag
    Z_qq: float = -0.632  # kg m/rad^2, cross-flow drag
    Z_uw: float = -28.6  # kg/m, body lift and fin lift
    Z_uq: float = -5.22  # kg/rad, added-mass cross-term and fin lift
    Z_vp: float = -35.5  # kg/rad, added-mass cross-term
    Z_rp: float = 1.93  # kg/rad, added-mass cross-term
    Z_uuds: float = -9.64  # kg/(m rad), stern-plane lift

    # --- roll moment [P01, non-linear maneuvering coefficients: moments] ---
    K_pp: float = -0.130  # kg m^2/rad^2, rolling resistance
    K_prop: float = -0.543  # N m, propeller torque at the cruise thrust X_prop

    # --- pitch moment ---
    M_ww: float = 3.18  # kg, cross-flow drag
    M_qq: float = -188.0  # kg m^2/rad^2, cross-flow drag
    M_rp: float = 4.86  # kg m^2/rad^2, added-mass cross-term
    M_uq: float = -2.00  # kg m/rad, added-mass cross-term and fin lift
    M_uw: float = 24.0  # kg, body and fin lift and Munk moment
    M_vp: float = -1.93  # kg m/rad, added-mass cross-term
    M_uuds: float = -6.15  # kg/rad, stern-plane moment

    # --- yaw moment ---
    N_vv: float = -3.18  # kg, cross-flow drag
    N_rr: float = -94.0  # kg m^2/rad^2, cross-flow drag
    N_uv: float = -24.0  # kg, body and fin lift and Munk moment
    N_pq: float = -4.86  # kg m^2/rad^2, added-mass cross-term
    N_wp: float = -1.93  # kg m/rad, added-mass cross-term
    N_ur: float = -2.00  # kg m/rad, added-mass cross-term and fin lift
    N_uudr: float = -6.15  # kg/rad, rudder moment

    # --- propulsion ---
    X_prop: float = 3.86  # N, thrust in Prestero's 1.5 m/s straight-line runs [P01]
    # Thrust limits of the apfnav model (not in [P01]): 10 N balances X_uu at about
    # 2.5 m/s, the manufacturer's quoted top speed of the REMUS 100 (about 5 kn).
    thrust_min: float = 0.0  # N, the propeller is not reversed
    thrust_max: float = 10.0  # N

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "name":
                if not isinstance(self.name, str):
                    raise ConfigError(f"AUVParams.name must be a str, got {self.name!r}")
                continue
            value = getattr(self, f.name)
            real_magnitude(value, f"AUVParams.{f.name}")
        for name in ("length", "diameter", "weight", "buoyancy", "gravity", "Ixx", "Iyy", "Izz"):
            if getattr(self, name) <= 0.0:
                raise ConfigError(f"AUVParams.{name} must be > 0, got {getattr(self, name)!r}")
        if self.X_uu >= 0.0:
            raise ConfigError(f"AUVParams.X_uu must be < 0 (axial drag), got {self.X_uu!r}")
        if not (0.0 <= self.thrust_min < self.thrust_max):
            raise ConfigError(
                "AUVParams.thrust_min/thrust_max must satisfy 0 <= thrust_min < thrust_max, "
                f"got {self.thrust_min!r}, {self.thrust_max!r}"
            )

    @property
    def mass(self) -> float:
        """Dry mass m = W / g, kg."""
        return self.weight / self.gravity

    @property
    def drag_coefficient(self) -> float:
        """Axial drag ``-X_uu`` (kg/m): straight-line drag = this * U^2."""
        return -self.X_uu

    @property
    def max_speed(self) -> float:
        """Straight-line speed at ``thrust_max`` (axial drag only), m/s."""
        return math.sqrt(self.thrust_max / -self.X_uu)

    def thrust_for_speed(self, speed: float) -> float:
        """Thrust balancing the axial drag at ``speed`` in straight flight, N."""
        return -self.X_uu * speed * abs(speed)


#: The REMUS 100 parameter set of Prestero (2001), a preset of
#: :class:`~apfnav.sim.vehicles.AUV` (``AUV(params=REMUS100)``; the default is
#: :data:`~apfnav.sim.vehicles.REMUS100_MSS`). Its steady turn at 15 deg rudder and 1.5 m/s
#: has a radius of 4.0 m (``docs/vehicles.md``, "Turning radius").
REMUS100 = AUVParams()
