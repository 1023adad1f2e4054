"""apfnav.simulate (scenarios.run): the loader layer over the simulator's loop."""

from __future__ import annotations

import numpy as np
import pytest

import apfnav
from apfnav.errors import ConfigError


def test_record_every_is_passed_through_and_keeps_the_metrics() -> None:
    full = apfnav.simulate("deadlock-2d", "potential")
    thin = apfnav.simulate("deadlock-2d", "potential", record_every=10)
    assert thin.metrics == full.metrics
    assert len(thin.trajectory.t) < len(full.trajectory.t) / 5
    assert np.array_equal(thin.trajectory.position[-1], full.trajectory.position[-1])


def test_a_bad_record_every_names_the_argument() -> None:
    with pytest.raises(ConfigError, match="record_every"):
        apfnav.simulate("deadlock-2d", "potential", record_every=0)
