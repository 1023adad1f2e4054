"""Every numeric parameter of the vehicle models, the autopilot and the sensors: an
extreme value either builds an object that then works, or raises ConfigError naming it."""

import inspect
import math

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.sim.autopilot import HeadingDepthAutopilot
from apfnav.sim.sensors import Beam, LidarSensor, OmniSensor
from apfnav.sim.vehicles import AUV, PointVehicle, Unicycle

EXTREMES = [0, -0.0, 1e-320, 1e308, -1e308, math.inf, -math.inf, math.nan, 10**400, 2**64,
            True, "x"]


def _numeric(cls, skip=()):
    sig = inspect.signature(cls.__init__)
    return [n for n, p in sig.parameters.items() if isinstance(p.default, int | float)
            and not isinstance(p.default, bool) and n not in skip]


def _drive(vehicle):
    d = np.zeros(vehicle.dimension)
    d[0] = 1.0
    for _ in range(20):
        s = vehicle.step(d, 0.1)
        for arr in (s.position, s.velocity, s.attitude):
            assert np.all(np.isfinite(arr))


CASES = ([(PointVehicle, n) for n in _numeric(PointVehicle, ("dimension",))]
         + [(Unicycle, n) for n in _numeric(Unicycle)]
         + [(AUV, n) for n in _numeric(AUV)])


@pytest.mark.parametrize("cls, name", CASES, ids=lambda c: getattr(c, "__name__", c))
@pytest.mark.parametrize("value", EXTREMES, ids=repr)
def test_vehicle_extremes(cls, name, value):
    try:
        vehicle = cls(**{name: value})
    except ConfigError as err:
        assert name in str(err)
        return
    _drive(vehicle)


@pytest.mark.parametrize("name", _numeric(HeadingDepthAutopilot))
@pytest.mark.parametrize("value", EXTREMES, ids=repr)
def test_autopilot_extremes(name, value):
    try:
        autopilot = HeadingDepthAutopilot(**{name: value})
    except ConfigError as err:
        assert name in str(err)
        return
    _drive(AUV(autopilot=autopilot))


@pytest.mark.parametrize("make, name", [
    (OmniSensor, "range"), (OmniSensor, "rays"), (OmniSensor, "noise_std"),
    (OmniSensor, "dropout"), (OmniSensor, "false_rate"), (LidarSensor, "fov"),
    (LidarSensor, "rays"), (LidarSensor, "range"),
    (lambda **kw: Beam(**{"azimuth": 0.0, "elevation": 0.0, **kw}), "azimuth"),
    (lambda **kw: Beam(**{"azimuth": 0.0, "elevation": 0.0, **kw}), "rays"),
    (lambda **kw: Beam(**{"azimuth": 0.0, "elevation": 0.0, **kw}), "cone_width"),
])
@pytest.mark.parametrize("value", EXTREMES, ids=repr)
def test_sensor_extremes(make, name, value):
    try:
        make(**{name: value})
    except ConfigError as err:
        assert name in str(err)


def test_current_is_bounded():
    with pytest.raises(ConfigError, match="current"):
        AUV(current=(1e308, 0.0, 0.0))
