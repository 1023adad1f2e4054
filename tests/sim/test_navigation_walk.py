"""The dead-reckoning drift as a random walk (apfnav.sim.navigation.DeadReckoning,
DriftWalk): its statistics over many seeds against the model's closed forms, with
tolerances from the sample size; its bound; determinism; zero drift is the truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.sim.navigation import (
    DRIFT_CORRELATION,
    DeadReckoning,
    DriftingController,
    Faults,
    equip,
)
from apfnav.sim.simulate import make_sensor

SEEDS = 1500  # runs of the walk per statistic
STEPS = 120  # 1 m steps along +x
DRIFT = 0.01
CORR = 60.0  # m: the walk turns visibly within STEPS metres


def walks(correlation: float = CORR, steps: int = STEPS, seeds: int = SEEDS
          ) -> tuple[np.ndarray, np.ndarray]:
    """Errors (seeds, steps, 2) and angles (seeds, steps + 1) of straight 1 m steps."""
    errors = np.empty((seeds, steps, 2))
    angles = np.empty((seeds, steps + 1))
    for k in range(seeds):
        w = DeadReckoning.for_run(DRIFT, 2, seed=k, correlation=correlation).walk()
        angles[k, 0] = w.angle
        for i in range(steps):
            errors[k, i] = w.advance([1.0, 0.0])
            angles[k, i + 1] = w.angle
    return errors, angles


@pytest.fixture(scope="module")
def sample() -> tuple[np.ndarray, np.ndarray]:
    return walks()


def expected_square(n: int, correlation: float) -> float:
    """E|e|^2 after n unit steps: drift^2 sum_ij exp(-|i - j| / L) (the discrete form of
    2 drift^2 L^2 (x - 1 + exp(-x)))."""
    i = np.arange(n)
    return DRIFT ** 2 * float(np.exp(-np.abs(i[:, None] - i[None, :]) / correlation).sum())


def within(values: np.ndarray, expected: float, sigmas: float = 4.0) -> bool:
    """The sample mean is within ``sigmas`` standard errors of ``expected``."""
    se = float(values.std(ddof=1)) / math.sqrt(values.size)
    return abs(float(values.mean()) - expected) <= sigmas * se


def test_the_error_grows_at_the_stated_rate_in_rms(sample):
    errors, _ = sample
    for n in (10, 60, 120):
        sq = (errors[:, n - 1] ** 2).sum(axis=1)
        assert within(sq, expected_square(n, CORR)), n
        # the closed form of the continuous walk agrees with the discrete one
        x = n / CORR
        closed = 2.0 * DRIFT ** 2 * CORR ** 2 * (x - 1.0 + math.exp(-x))
        assert abs(closed - expected_square(n, CORR)) <= 0.02 * closed
    # short paths: RMS = drift * s (the stated rate); long: below it (the walk turns)
    rms = np.sqrt((errors ** 2).sum(axis=2).mean(axis=0))
    assert 0.98 * DRIFT * 5 < rms[4] <= DRIFT * 5  # 5 m: within 2 % of 5 cm
    assert rms[119] < 0.85 * DRIFT * 120  # 1.2 m at most; 2 L^2 (x - 1 + e^-x): 0.86 m


def test_the_error_never_exceeds_the_rate_times_the_path(sample):
    errors, _ = sample
    size = np.linalg.norm(errors, axis=2)
    bound = DRIFT * np.arange(1, STEPS + 1)
    assert np.all(size <= bound * (1.0 + 1e-12))
    assert size[:, -1].max() > 0.95 * bound[-1]  # nearly reached by some walk


def test_the_angle_is_a_random_walk_of_the_correlation_length(sample):
    _, angles = sample
    start = angles[:, 0]
    assert within(np.cos(start), 0.0) and within(np.sin(start), 0.0)  # uniform start
    for n in (20, 60, 120):
        turn = angles[:, n] - start
        assert within(turn, 0.0)
        assert within(turn ** 2, 2.0 * n / CORR), n  # Var = 2 s / L
        assert within(np.cos(turn), math.exp(-n / CORR)), n  # correlation exp(-s / L)


def test_an_infinite_correlation_length_is_a_fixed_bias_in_the_vehicle_frame():
    model = DeadReckoning.for_run(0.02, 2, seed=3, heading=0.0, correlation=math.inf)
    w = model.walk()
    for step in ([10.0, 0.0], [0.0, 10.0], [-10.0, 0.0]):  # along the track each time
        before = w.error.copy()
        after = w.advance(step)
        assert np.allclose(after - before, 0.02 * np.array(step))
    assert np.allclose(w.advance([0.0, -10.0]), [0.0, 0.0], atol=1e-12)  # a closed loop
    left = DeadReckoning.for_run(0.02, 3, seed=3, heading=math.pi / 2,
                                 correlation=math.inf).walk()
    assert np.allclose(left.advance([0.0, 10.0, 5.0]), [-0.2, 0.0, 0.0])  # left of +y


def test_same_seed_same_walk_and_zero_drift_is_the_truth():
    def run(seed: int, drift: float = 0.01) -> np.ndarray:
        w = DeadReckoning.for_run(drift, 3, seed=seed, correlation=20.0).walk()
        rng = np.random.default_rng(0)
        return np.array([w.advance(rng.normal(size=3)).copy() for _ in range(50)])

    assert np.array_equal(run(7), run(7)) and not np.allclose(run(7), run(8))
    assert np.array_equal(run(7, 0.0), np.zeros((50, 3)))
    w = DeadReckoning(0.01, seed=1).walk()
    assert np.array_equal(w.advance([0.0, 0.0]), [0.0, 0.0]) and w.travelled == 0.0
    # a given initial angle rotates the same walk: the increments of the angle agree
    a = DeadReckoning.for_run(0.01, 2, seed=5, heading=0.3, correlation=30.0).walk()
    b = DeadReckoning.for_run(0.01, 2, seed=5, correlation=30.0).walk()
    b0 = b.angle
    for _ in range(10):
        a.advance([1.0, 0.0])
        b.advance([1.0, 0.0])
    assert math.isclose(a.angle - 0.3, b.angle - b0, abs_tol=1e-12)


def test_the_controller_resets_to_a_new_identical_walk():
    class Inner:
        def reset(self):
            pass

        def step(self, position, detections, t, state=None):
            return np.array(position)

    ctrl = DriftingController(Inner(), DeadReckoning.for_run(0.05, 2, seed=2,
                                                             correlation=10.0))
    first = [ctrl.step(np.array([float(x), 0.0]), np.zeros((0, 2)), 0.0) for x in range(30)]
    assert ctrl.travelled == 29.0 and np.linalg.norm(ctrl.error) <= 0.05 * 29.0
    ctrl.reset()
    again = [ctrl.step(np.array([float(x), 0.0]), np.zeros((0, 2)), 0.0) for x in range(30)]
    assert np.array_equal(np.array(first), np.array(again))


def test_parameters_are_checked_and_reach_the_run():
    for kwargs, match in [
        ({"drift": -0.1}, r"DeadReckoning.drift: .*>= 0.0"),
        ({"drift": 0.01, "correlation": 0.5}, r"DeadReckoning.correlation: .*\[1, 1e\+06\]"),
        ({"drift": 0.01, "correlation": math.nan}, r"DeadReckoning.correlation"),
        ({"drift": 0.01, "seed": -1}, r"DeadReckoning.seed: expected an integer >= 0"),
        ({"drift": 0.01, "dimension": 4}, r"DeadReckoning.dimension: expected 2 or 3"),
    ]:
        with pytest.raises(ConfigError, match=match):
            DeadReckoning(**kwargs)
    with pytest.raises(ConfigError, match=r"with_faults.drift_correlation_m: .*>= 1.0"):
        Faults.from_params({"drift": 0.01, "drift_correlation_m": 0})
    f = Faults.from_params({"drift": 0.01, "drift_correlation_m": 250})
    assert f.drift_correlation_m == 250.0 and not f.none

    from apfnav.scenarios import load_scenario
    from apfnav.sim.navigation import FaultedController

    s = load_scenario("deadlock-2d")
    _, plain = equip(s, FaultedController("c", Faults(drift=0.01)), 3, make_sensor)
    _, given = equip(s, FaultedController("c", f), 3, make_sensor)
    assert plain.model.correlation == DRIFT_CORRELATION and given.model.correlation == 250.0
    assert plain.model.seed == 3 and plain.controller == "c"
