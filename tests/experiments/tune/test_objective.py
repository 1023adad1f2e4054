"""The scalar objective J and the --multi objectives."""

from __future__ import annotations

import itertools
import random

from apfnav.experiments.tune.objective import (
    NO_SUCCESS_ENERGY,
    WORST,
    RunScore,
    Tally,
    multi,
    scalar,
)


def run(outcome: str, t: float = 20.0, e: float = 1.0) -> RunScore:
    return RunScore(outcome, t, e, 10.0, 100.0)


def test_success_first_then_no_collision_and_speed_last():
    ok, slow = run("arrived", 11.0, 0.1), run("arrived", 99.0, 1e6)
    timeout, col = run("timeout", 100.0), run("collided", 5.0)
    assert scalar([ok, ok]) < scalar([slow, slow]) < scalar([slow, timeout])
    assert scalar([slow, timeout]) < scalar([slow, col])
    # success first: one more arrival wins even with a collision more
    assert scalar([ok, ok, col]) < scalar([ok, timeout, timeout])
    # then collisions: as many arrivals, fewer collisions wins whatever the speed
    assert scalar([slow, timeout, timeout]) < scalar([ok, timeout, col])
    n = 4
    assert scalar([col] * n) == 1 + 1 / (n + 1) < WORST
    assert scalar([run("error")]) == scalar([col])


def test_speed_never_outweighs_one_outcome():
    rng = random.Random(3)
    for n in (1, 2, 5, 40):
        for _ in range(50):
            fast = [run("arrived", 10.0 + 1e-6, 0.0)] * n
            slowest = [run("arrived", rng.uniform(10, 1e6), rng.uniform(0, 1e9))
                       for _ in range(n)]
            one_fail = fast[:-1] + [run("timeout")]
            assert scalar(fast) <= scalar(slowest) < scalar(one_fail)
            # the collision tier, too, outweighs every speed term
            slow_timeouts = slowest[:-1] + [run("timeout")]
            fast_col = fast[:-1] + [run("collided")]
            assert scalar(slow_timeouts) < scalar(fast_col)


def test_tally_and_multi():
    scores = [run("arrived", 20.0, 2.0), run("arrived", 30.0, 4.0), run("collided"),
              run("timeout")]
    t = Tally.of(scores)
    assert (t.runs, t.successes, t.collisions, t.failures) == (4, 2, 1, 1)
    assert t.mean_time_s == 25.0 and t.mean_energy == 3.0
    lo, hi = t.interval
    assert 0.0 < lo < 0.5 < hi < 1.0
    assert multi(scores) == (0.5, 2.5, 3.0)
    assert multi([run("timeout")]) == (0.0, 10.0, NO_SUCCESS_ENERGY)
    # every permutation scores alike: the order the workers finish in changes nothing
    assert len({scalar(list(p)) for p in itertools.permutations(scores)}) == 1


def test_a_run_that_raised_counts_as_a_collision():
    from types import SimpleNamespace

    import numpy as np

    from apfnav.experiments.tune.objective import run_score

    sc = SimpleNamespace(start_position=np.zeros(2), goal_position=np.array([30.0, 40.0]),
                         vehicle=SimpleNamespace(speed=2.0), duration=100.0)
    world = SimpleNamespace(scenario=sc)
    s = run_score(world, {"ok": False, "error": "ValueError: x"})
    assert s.outcome == "error" and s.collided and s.ref_time_s == 25.0
    ok = run_score(world, {"ok": True, "outcome": "arrived",
                           "metrics": {"time_s": 50.0, "energy_index": 1.0}})
    assert ok.success and ok.q == 0.5 * 0.5 + 0.5 * 0.5
