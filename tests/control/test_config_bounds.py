"""Every numeric ControllerConfig / SequentialConfig field: an extreme value either builds a
config whose controller then works, or raises ConfigError naming the field."""

import math
from dataclasses import fields

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.baselines.sequential import SequentialConfig, SequentialOperation
from apfnav.control.config import _BOOLEAN, CHOICES
from apfnav.errors import ConfigError

EXTREMES = [0, -0.0, 1e-320, 1e308, -1e308, math.inf, -math.inf, math.nan, 10**400, 2**64,
            True, "x", 1e-9, 1e9, 1e5]
NUMERIC = [f.name for f in fields(ControllerConfig) if f.name not in CHOICES
           and f.name not in _BOOLEAN]


def _steps(controller, dim):
    rng = np.random.default_rng(0)
    x = np.zeros(dim)
    with np.errstate(over="raise", divide="raise", invalid="raise"):
        for k in range(20):
            cmd = controller.step(x, x + rng.uniform(-5, 5, (30, dim)), 0.1 * k)
            d = np.asarray(cmd.direction, float)
            assert np.all(np.isfinite(d)) and abs(np.linalg.norm(d) - 1.0) < 1e-6
            x = x + 0.1 * d


@pytest.mark.parametrize("name", NUMERIC)
@pytest.mark.parametrize("value", EXTREMES, ids=repr)
def test_extreme_value_works_or_names_the_field(name, value):
    kwargs = {**ControllerConfig.key_context(name), name: value}
    try:
        config = ControllerConfig(**kwargs)
    except ConfigError as err:
        assert str(err).startswith(f"{name}: ") or f" {name}" in str(err)
        return
    for dim in (2, 3) if config.descent != "lookahead" else (2,):
        _steps(AvoidanceController(config, np.full(dim, 20.0)), dim)


def test_bounds_that_overflowed_before():
    for kwargs in ({"sensor_range": 1e308}, {"w_o": 10**400}, {"capacity": 2**64},
                   {"min_distance": 1e-320}, {"lookahead_directions": 2**64,
                                              "descent": "lookahead"}):
        with pytest.raises(ConfigError, match=next(iter(kwargs))):
            ControllerConfig(**kwargs)
    with pytest.raises(ConfigError, match=r"reach_horizon: .*sensor_range 10000"):
        ControllerConfig(descent="reachable", sensor_range=1e4)


def test_largest_values_still_step():
    config = ControllerConfig(sensor_range=1e5, w_o=1e9, w_d=1e-12, min_distance=1e-12,
                              approach_gain=1e9, escape_bias=1e9, escape_growth=1e3)
    _steps(AvoidanceController(config, np.full(2, 20.0)), 2)


SEQ = [f.name for f in fields(SequentialConfig)]


@pytest.mark.parametrize("name", SEQ)
@pytest.mark.parametrize("value", EXTREMES, ids=repr)
def test_sequential_extremes(name, value):
    try:
        config = SequentialConfig(**{name: value})
    except ConfigError as err:
        assert str(err).startswith(f"{name}: ")
        return
    op = SequentialOperation(config, [50.0, 0.0, 0.0])
    x = np.zeros(3)
    for k in range(20):
        d = op.step(x, np.array([[3.0, 0.5, 0.0]]), 0.5 * k).direction
        assert np.all(np.isfinite(d))
        x = x + 0.5 * d
