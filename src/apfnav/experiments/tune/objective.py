"""What a trial is scored by.

Every run ends in one of three outcomes: **arrived** (success), **collided** (a run that
raised counts as a collision, the worst), or another failure (timeout). The default
objective is one scalar to minimise over a trial's ``n`` runs, lexicographic in three
tiers::

    J = F / n  +  C / (n (n + 1))  +  Q / (n (n + 1)^2)

    F = runs that did not arrive (collisions included), C = collisions,
    Q = sum over the arrivals of q_i,  q_i = 0.5 (1 - T_i / t_i) + 0.5 e_i / (1 + e_i)

with ``t_i`` the run's time (s), ``T_i = straight start-goal distance / cruise speed``
(the time of a straight run, s) and ``e_i`` the energy index; ``q_i`` is in [0, 1). So:

- success comes first: one more arrival lowers J by ``1/n``, more than any change of
  the other two tiers together (below ``(n + 2) / (n + 1)^2 < 1/n``);
- then collisions, the worst outcome: among sets with as many arrivals, the one with
  fewer collisions (and more timeouts) is better, whatever their speed (the speed tier
  is below ``1/(n (n + 1))``, one collision's weight): a collision is never traded for
  speed;
- then time and energy: among sets with the same outcomes, the faster and the more
  economical is better (the two squashed terms weigh equally).

``J`` is in [0, 1 + 1/(n + 1)]; the top when every run collides. A set the controller
rejects is scored :data:`WORST` (2, above any set that runs).

``--multi`` scores three objectives for NSGA-II instead: success rate (maximise), mean
``t_i / T_i`` over the successes (minimise; the timeout's ``duration / T`` if none) and
mean energy index over the successes (minimise; :data:`NO_SUCCESS_ENERGY` if none), with
the collision count as a constraint (a set that collides is dominated by any that does
not).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from apfnav.experiments.stats import wilson_interval

__all__ = ["NO_SUCCESS_ENERGY", "RunScore", "Tally", "run_score", "scalar", "multi"]

NO_SUCCESS_ENERGY = 1e6
"""The energy objective of a set with no success (``--multi``)."""


@dataclass(frozen=True)
class RunScore:
    """One run, reduced to what the objectives read.

    Attributes:
        outcome: ``"arrived"``, ``"collided"``, ``"timeout"`` or ``"error"``.
        time_s: the run's time, s.
        energy: the energy index.
        ref_time_s: straight distance / cruise speed, s.
        max_time_s: the scenario's duration, s.
    """

    outcome: str
    time_s: float
    energy: float
    ref_time_s: float
    max_time_s: float

    @property
    def success(self) -> bool:
        return self.outcome == "arrived"

    @property
    def collided(self) -> bool:
        return self.outcome in ("collided", "error")

    @property
    def q(self) -> float:
        """The speed and energy term of a success, in [0, 1)."""
        t = max(self.time_s, self.ref_time_s, 1e-9)
        e = max(self.energy, 0.0)
        return 0.5 * (1.0 - self.ref_time_s / t) + 0.5 * e / (1.0 + e)


def run_score(world: Any, result: dict[str, Any]) -> RunScore:
    """The :class:`RunScore` of ``result`` (:func:`apfnav.experiments.batch.runner.run_one`)
    on the world's scenario."""
    sc = world.scenario
    straight = math.dist(sc.start_position.tolist(), sc.goal_position.tolist())
    ref = straight / max(float(sc.vehicle.speed), 1e-9)
    if not result.get("ok"):
        return RunScore("error", float(sc.duration), 0.0, ref, float(sc.duration))
    m = result["metrics"]
    t = m.get("time_s")
    e = m.get("energy_index")
    return RunScore(str(result["outcome"]), float(t if t is not None else sc.duration),
                    float(e if e is not None and math.isfinite(e) else 0.0), ref,
                    float(sc.duration))


@dataclass
class Tally:
    """Counts and means of a list of :class:`RunScore`."""

    runs: int
    successes: int
    collisions: int
    failures: int
    mean_time_s: float
    mean_energy: float
    mean_time_ratio: float

    @classmethod
    def of(cls, scores: Sequence[RunScore]) -> Tally:
        ok = [s for s in scores if s.success]
        col = sum(1 for s in scores if s.collided)

        def mean(xs: list[float]) -> float:
            return sum(xs) / len(xs) if xs else math.nan

        return cls(len(scores), len(ok), col, len(scores) - len(ok) - col,
                   mean([s.time_s for s in ok]), mean([s.energy for s in ok]),
                   mean([s.time_s / max(s.ref_time_s, 1e-9) for s in ok]))

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        """Wilson 95 % interval of the success rate."""
        return wilson_interval(self.successes, self.runs)


def scalar(scores: Sequence[RunScore]) -> float:
    """The default objective ``J`` (module docstring; minimised)."""
    n = len(scores)
    if n == 0:
        return math.inf
    missed = sum(1 for s in scores if not s.success)
    cols = sum(1 for s in scores if s.collided)
    q = sum(s.q for s in scores if s.success)
    return missed / n + cols / (n * (n + 1)) + q / (n * (n + 1) ** 2)


WORST = 2.0
"""``J`` of a set the controller rejects (above any set that runs: every run colliding
scores ``1 + 1/(n + 1)``)."""


def multi(scores: Sequence[RunScore]) -> tuple[float, float, float]:
    """``(success rate, mean time ratio, mean energy)`` (``--multi``; module docstring)."""
    t = Tally.of(scores)
    if t.successes == 0:
        worst_ratio = max((s.max_time_s / max(s.ref_time_s, 1e-9) for s in scores),
                          default=1.0)
        return (0.0, worst_ratio, NO_SUCCESS_ENERGY)
    return (t.success_rate, t.mean_time_ratio, t.mean_energy)
