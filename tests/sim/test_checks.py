"""The one scalar validator of the simulator (apfnav.sim.checks)."""

from __future__ import annotations

import math

import pytest

from apfnav.errors import ConfigError
from apfnav.sim.checks import finite_number


def test_values_within_the_bounds_pass():
    assert finite_number(2, "x") == 2.0
    assert finite_number(0, "x", low=0) == 0.0
    assert finite_number(1.0, "x", low=0.0, high=1.0) == 1.0
    assert finite_number("0.5", "x", positive=True) == 0.5


@pytest.mark.parametrize("value, kwargs, message", [
    (-1, {"owner": "Sphere", "positive": True},
     "Sphere.radius: expected a finite number > 0, got -1"),
    (math.nan, {"owner": "OBox"}, "OBox.radius: expected a finite number, got nan"),
    (2.0, {"owner": "OmniSensor", "low": 0.0, "high": 1.0},
     "OmniSensor.radius: expected a finite number >= 0.0 and <= 1.0, got 2.0"),
    (True, {"low": 0}, "radius must be a finite number >= 0, got True"),
    ("x", {"positive": True, "unit": " m"}, "radius must be a finite number > 0 m, got 'x'"),
    (0.0, {"positive": True, "unit": " m"}, "radius must be a finite number > 0 m, got 0.0"),
    (None, {"low": 0, "unit": " s"}, "radius must be a finite number >= 0 s, got None"),
])
def test_the_message_names_the_argument_and_the_bound(value, kwargs, message):
    with pytest.raises(ConfigError) as info:
        finite_number(value, "radius", **kwargs)
    assert str(info.value) == message
