"""Seeded mutation of scenario and suite files (shared by tests/scenarios/test_fuzz_files.py
and benchmarks/fuzz_files.py).

:func:`mutate` takes the text of a valid file and changes it the way a new user might:
a number replaced by an extreme one (0, -1, 1e308, -1e308, 1e-320, inf, a huge integer),
a value by another type (a string, a table, an array), a key deleted or duplicated, the
file truncated, bytes that are not UTF-8 inserted. :func:`check_scenario` and
:func:`check_suite` load the result and say what happened; anything but loading or one of
apfnav's own errors naming the file is a failure.
"""

from __future__ import annotations

import math
import random
import re
import warnings
from pathlib import Path

from apfnav.errors import ApfnavError

EXTREMES = ("0", "-1", "1e308", "-1e308", "1e-320", "inf", "-inf", "nan",
            "99999999999999999999", "-9223372036854775808", "1e-7", "3.5")
OTHER_TYPES = ('"x"', "{ a = 1 }", "[]", "[1, 2]", "true", '"1e308"')

_NUMBER = re.compile(r"(?<![\w.\"-])-?\d+(?:\.\d+)?(?:[eE][+-]?\d+)?(?![\w.\"])")
_KEY_LINE = re.compile(r"^\s*[A-Za-z_][\w-]*\s*=", re.M)


def _numbers(text: str) -> list[re.Match]:
    """Numbers outside comments and strings (good enough for the shipped files)."""
    out = []
    for line in re.finditer(r"^.*$", text, re.M):
        body = line.group(0).split("#", 1)[0]
        if body.count('"') % 2:
            continue
        for m in _NUMBER.finditer(body):
            if '"' in body[: m.start()] and body[: m.start()].count('"') % 2:
                continue
            out.append((line.start() + m.start(), line.start() + m.end()))
    return out


def mutate(text: str, rng: random.Random) -> tuple[str, bytes]:
    """(what was done, the mutated file as bytes)."""
    kind = rng.choice(("number", "number", "number", "type", "delete", "duplicate",
                       "truncate", "bytes", "multi"))
    if kind == "multi":
        out = text
        for _ in range(rng.randint(2, 4)):
            nums = _numbers(out)
            if not nums:
                break
            a, b = rng.choice(nums)
            out = out[:a] + rng.choice(EXTREMES) + out[b:]
        return "multi", out.encode()
    if kind in ("number", "type"):
        nums = _numbers(text)
        if nums:
            a, b = rng.choice(nums)
            new = rng.choice(EXTREMES if kind == "number" else OTHER_TYPES)
            return f"{kind} {text[a:b]}->{new}", (text[:a] + new + text[b:]).encode()
        kind = "delete"
    lines = text.splitlines(keepends=True)
    keyed = [i for i, line in enumerate(lines) if _KEY_LINE.match(line)]
    if kind == "delete" and keyed:
        i = rng.choice(keyed)
        return f"delete line {i + 1}", "".join(lines[:i] + lines[i + 1:]).encode()
    if kind == "duplicate" and keyed:
        i = rng.choice(keyed)
        return f"duplicate line {i + 1}", "".join(lines[: i + 1] + lines[i:]).encode()
    if kind == "truncate":
        cut = rng.randrange(len(text))
        return f"truncate at {cut}", text[:cut].encode()
    raw = text.encode()
    at = rng.randrange(len(raw) + 1)
    junk = rng.choice((b"\xff", b"\xc3\x28", b"\x80\x80", b"\xfe\xff", b"\x00"))
    return f"bytes at {at}", raw[:at] + junk + raw[at:]


def _finite_metrics(metrics: dict) -> bool:
    return not any(isinstance(v, float) and math.isinf(v) for v in metrics.values())


def check_scenario(path: Path, *, simulate: bool = True, max_steps: int = 400) -> str:
    """``"loaded"``, ``"simulated"``, ``"rejected"`` (an apfnav error naming ``path``), or
    a failure text starting with ``"FAIL"``."""
    import apfnav
    from apfnav.scenarios import load_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            scenario = load_scenario(path)
        except ApfnavError as exc:
            if str(path) not in str(exc):
                return f"FAIL error without the file name: {exc}"
            return "rejected"
        except Exception as exc:  # noqa: BLE001 - what the fuzzing looks for
            return f"FAIL load: {type(exc).__name__}: {exc}"
        if not simulate:
            return "loaded"
        # a short run: at most max_steps dynamics steps
        duration = min(scenario.duration, scenario.dt * max_steps)
        short = scenario.model_copy(update={"duration": max(duration, scenario.dt)})
        try:
            result = apfnav.simulate(short, "potential", record_hits=False)
        except ApfnavError:
            return "rejected at run"
        except Exception as exc:  # noqa: BLE001
            return f"FAIL simulate: {type(exc).__name__}: {exc}"
        if not _finite_metrics(dict(result.metrics)):
            return f"FAIL non-finite metrics: {result.metrics}"
    return "simulated"


def check_suite(path: Path) -> str:
    """``"loaded"``, ``"rejected"`` or ``"FAIL ..."`` (loading only, no runs)."""
    from apfnav.experiments.suites import load_suite

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            suite = load_suite(path)
            suite.planned_runs()
        except ApfnavError as exc:
            if str(path) not in str(exc):
                return f"FAIL error without the file name: {exc}"
            return "rejected"
        except Exception as exc:  # noqa: BLE001
            return f"FAIL load: {type(exc).__name__}: {exc}"
    return "loaded"


def scenario_sources() -> dict[str, str]:
    """name → text of every built-in scenario file and one generated per dimension."""
    from apfnav.scenarios.generators import generate
    from apfnav.scenarios.loader import builtin_path, builtin_scenarios

    out = {n: builtin_path(n).read_text(encoding="utf-8") for n in builtin_scenarios()}
    out["gen-random_circles"] = generate("random_circles", seed=1).to_toml()
    out["gen-corridor_3d"] = generate("corridor_3d", seed=1).to_toml()
    return out


def suite_sources() -> dict[str, tuple[str, Path]]:
    """name → (text, folder) of every shipped suite file."""
    from apfnav.scenarios.common import builtin_dir

    folder = Path(str(builtin_dir("apfnav.experiments.suites")))
    return {p.stem: (p.read_text(encoding="utf-8"), folder)
            for p in sorted(folder.glob("*.toml"))}
