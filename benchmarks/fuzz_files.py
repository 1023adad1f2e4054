"""Fuzz scenario and suite files: seeded mutations of every shipped file (and of two
generated scenarios), each loaded (a scenario that loads also simulated, a short run),
with a table of outcomes per source. Any ``FAIL`` (a foreign exception, an error not
naming the file, non-finite metrics) is printed and makes the exit status 1.

    python benchmarks/fuzz_files.py --cases 2000 --seed 0

The test suite runs a few hundred of these cases (tests/scenarios/test_fuzz_files.py).
"""

from __future__ import annotations

import argparse
import collections
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "scenarios"))

from file_mutations import (  # noqa: E402
    check_scenario,
    check_suite,
    mutate,
    scenario_sources,
    suite_sources,
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000, help="mutations in all (default 1000)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the mutations")
    ap.add_argument("--max-steps", type=int, default=300, help="dynamics steps per run")
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    scenarios = scenario_sources()
    suites = suite_sources()
    sources = [("scenario", n) for n in scenarios] + [("suite", n) for n in suites]
    table: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    fails: list[str] = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        for _, folder in list(suites.values())[:1]:
            for sub in folder.iterdir():
                if sub.is_dir() and not sub.name.startswith("_"):
                    (tmp_path / sub.name).symlink_to(sub, target_is_directory=True)
        for i in range(args.cases):
            kind, name = sources[i % len(sources)]
            text = scenarios[name] if kind == "scenario" else suites[name][0]
            what, data = mutate(text, rng)
            path = tmp_path / f"case{i}.toml"
            path.write_bytes(data)
            if kind == "scenario":
                outcome = check_scenario(path, max_steps=args.max_steps)
            else:
                outcome = check_suite(path)
            path.unlink()
            key = "FAIL" if outcome.startswith("FAIL") else outcome
            table[f"{kind} {name}"][key] += 1
            if key == "FAIL":
                fails.append(f"case {i} {kind} {name} ({what}): {outcome}")
    wall = time.perf_counter() - t0
    cols = ["simulated", "loaded", "rejected", "rejected at run", "FAIL"]
    print(f"{'source':<28}" + "".join(f"{c:>16}" for c in cols))
    for src in sorted(table):
        print(f"{src:<28}" + "".join(f"{table[src][c]:>16}" for c in cols))
    print(f"{args.cases} cases in {wall:.1f} s, {len(fails)} failures")
    for line in fails[:50]:
        print(line)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
