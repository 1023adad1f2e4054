"""Vehicle models for the simulator.

* :class:`PointVehicle`: the paper's ideal robot (2D or 3D), moves exactly as commanded.
* :class:`AUV`: a REMUS 100 class torpedo AUV, 6-DOF dynamics, fins with saturation and
  rate limits, propeller lag, autopilot, optional ocean current. Two published models:
  :data:`REMUS100_MSS` (default; Fossen 2021 as in the MSS ``remus100`` model) and
  :data:`REMUS100` (Prestero 2001).
* :class:`Unicycle`: a differential-drive ground robot (Clearpath Jackal class).

All share one contract (:class:`Vehicle`): ``reset(position, yaw, pitch)``,
``step(direction, dt, speed=None)``, ``state``, ``dimension``, ``radius``,
``actuator_names`` and ``energy_weights``; :func:`check_vehicle` verifies it.
See ``docs/vehicles.md``. With numba (the ``fast`` extra) their steps run compiled
(:mod:`apfnav.sim.jit_vehicle`, bit for bit the same states); :func:`warm_up` compiles
them ahead of the first step.
"""

from apfnav.sim.vehicles._check import check_vehicle
from apfnav.sim.vehicles._common import Vehicle
from apfnav.sim.vehicles.auv import AUV
from apfnav.sim.vehicles.point import PointVehicle
from apfnav.sim.vehicles.remus100 import REMUS100, AUVParams
from apfnav.sim.vehicles.remus100_mss import REMUS100_MSS, FossenAUVParams
from apfnav.sim.vehicles.unicycle import Unicycle

__all__ = [
    "AUV",
    "AUVParams",
    "FossenAUVParams",
    "PointVehicle",
    "REMUS100",
    "REMUS100_MSS",
    "Unicycle",
    "Vehicle",
    "check_vehicle",
    "warm_up",
]


def warm_up() -> bool:
    """Compile (or load from numba's disk cache) the compiled steps of both REMUS 100
    parameter sets, the unicycle and the point robot now, so no vehicle built later
    pays for it; a no-op returning False without numba or with ``APFNAV_JIT=0``."""
    from apfnav.sim import jit_vehicle
    from apfnav.sim.vehicles.auv import rhs_source

    if not jit_vehicle.enabled():
        return False
    return jit_vehicle.warm_up(tuple(rhs_source(P, current_args=True)
                                     for P in (REMUS100_MSS, REMUS100)))
