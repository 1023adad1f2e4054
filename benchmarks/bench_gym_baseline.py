"""The Gymnasium baseline policy against ``apfnav batch`` on the same generated worlds.

Run: python benchmarks/bench_gym_baseline.py [--suite clutter-2d] [--count 50]
         [--controller potential] [--noise-std 0.3]

For each generator block of the suite (its first ``--count`` worlds, the world seeds
``apfnav batch`` generates: :func:`apfnav.envs.suite_seeds`) the controller runs three ways:

- ``batch``: the batch worker's run (:func:`apfnav.experiments.batch.runner.run_one`) for
  each world and each of the suite's seeds;
- ``env same``: ``apfnav/Avoid-v0`` with :class:`apfnav.envs.PotentialPolicy`, each world
  with the same sensor seeds (``sim_seed``): the outcome must be identical run for run;
- ``env drawn``: the environment drawing its own sensor seed per episode (as an RL user
  would run it): its success rate must lie within the batch's 95 % Wilson interval.

``--noise-std`` gives the sensor range noise (m) so that the drawn seeds matter. Prints
one row per block and way: successes / runs, the rate with its Wilson 95 % interval,
identical outcomes (``env same``) or whether the rate lies in the batch interval
(``env drawn``), and the wall time per run. Exits 1 if an outcome differs or a drawn
rate falls outside the interval.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from apfnav.envs import AvoidEnv, PotentialPolicy, suite_seeds
from apfnav.experiments.batch.runner import run_one
from apfnav.experiments.stats import wilson_interval
from apfnav.experiments.suites import load_suite
from apfnav.experiments.suites.schema import override_kwargs


def _episode(env: AvoidEnv, policy: PotentialPolicy, seed: int | None,
             options: dict[str, Any]) -> str:
    obs, info = env.reset(seed=seed, options=options)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs, info))
        if terminated or truncated:
            return str(info["outcome"])


def _row(block: str, way: str, outcomes: list[str], wall: float, note: str) -> str:
    k, n = sum(o == "arrived" for o in outcomes), len(outcomes)
    lo, hi = wilson_interval(k, n)
    return (f"{block:<22} {way:<10} {k:>4}/{n:<4} {k / n:>6.3f}  [{lo:.3f}, {hi:.3f}]  "
            f"{note:<18} {1e3 * wall / n:>8.1f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="clutter-2d", help="shipped suite name or path")
    ap.add_argument("--count", type=int, default=50, help="worlds per generator block")
    ap.add_argument("--controller", default="potential", help="a controller of the suite")
    ap.add_argument("--noise-std", type=float, default=None,
                    help="sensor range noise of the generated worlds, m (default: the "
                         "suite's)")
    args = ap.parse_args()
    suite = load_suite(args.suite)
    entry = next((c for c in suite.spec.controllers if c.controller == args.controller), None)
    if entry is None:
        ap.error(f"--controller: {args.controller!r} is not a controller of {suite.name}")
    overrides = override_kwargs(entry.controller, entry.table)
    sim_seeds = [int(s) for s in suite.spec.seeds] if isinstance(
        suite.spec.seeds, list | tuple) else list(range(int(suite.spec.seeds)))
    print(f"suite {suite.name}, controller {args.controller}, sensor seeds {sim_seeds}, "
          f"noise_std {args.noise_std if args.noise_std is not None else 'as the suite'}")
    print(f"{'block':<22} {'way':<10} {'arrived':>9} {'rate':>6}  {'Wilson 95 %':<16}  "
          f"{'check':<18} {'ms / run':>8}")
    failed = False
    for i, block in enumerate(suite.spec.scenarios):
        if block.generator is None:
            continue
        n = min(args.count, block.count or 1)
        params = block.params
        if args.noise_std is not None:
            params = {**params, "noise_std": args.noise_std}
        seeds = suite_seeds(block.seed or 0, n)
        name = f"{i}:{block.generator}"
        env = AvoidEnv(generator=block.generator, seeds=seeds, params=params)
        policy = PotentialPolicy(env, args.controller, overrides)
        batch, same, drawn = [], [], []
        t_batch = t_same = t_drawn = 0.0
        for ws in seeds:
            scenario = env.source.scenario(ws)
            for s in sim_seeds:
                t0 = time.perf_counter()
                res = run_one((scenario, args.controller, overrides, s))
                if not res["ok"]:
                    raise SystemExit(f"{name} world {ws} seed {s}: {res['error']}")
                batch.append(res["outcome"])
                t1 = time.perf_counter()
                same.append(_episode(env, policy, None, {"world_seed": ws, "sim_seed": s}))
                t2 = time.perf_counter()
                t_batch += t1 - t0
                t_same += t2 - t1
        for j, ws in enumerate(seeds):
            for s in range(len(sim_seeds)):
                t0 = time.perf_counter()
                drawn.append(_episode(env, policy, (j * len(sim_seeds) + s) * 7919 + 1,
                                      {"world_seed": ws}))
                t_drawn += time.perf_counter() - t0
        identical = sum(a == b for a, b in zip(batch, same, strict=True))
        k, total = sum(o == "arrived" for o in batch), len(batch)
        lo, hi = wilson_interval(k, total)
        rate = sum(o == "arrived" for o in drawn) / len(drawn)
        inside = lo <= rate <= hi
        failed |= identical != total or not inside
        print(_row(name, "batch", batch, t_batch, ""))
        print(_row(name, "env same", same, t_same, f"identical {identical}/{total}"))
        print(_row(name, "env drawn", drawn, t_drawn, "in interval" if inside else "OUTSIDE"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
