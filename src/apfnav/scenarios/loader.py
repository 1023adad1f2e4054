"""Load scenarios from TOML text, files and the built-in set; write them back as TOML."""

from __future__ import annotations

import difflib
import os
import re
import tomllib
from collections.abc import Iterable
from pathlib import Path

from apfnav.errors import ScenarioError
from apfnav.scenarios.common import builtin_dir, builtin_index
from apfnav.scenarios.schema import Problem, Scenario, scenario_error
from apfnav.scenarios.toml_writer import dump_toml

__all__ = [
    "builtin_path",
    "builtin_scenarios",
    "dump_toml",
    "load_scenario",
    "parse_scenario",
    "validate_files",
]

_BUILTIN_PACKAGE = "apfnav.scenarios"
_BUILTIN_DIR = "builtin"
_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")
_TOML_END = re.compile(r"\s*\(at end of document\)\s*$")


# --------------------------------------------------------------------------------------
# parsing
# --------------------------------------------------------------------------------------


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parse and validate scenario TOML ``text``; ``source`` names it in error messages.

    Raises:
        ScenarioError: invalid TOML (with line and column: attributes ``line``, ``column``)
            or an invalid scenario (one line per problem; attribute ``problems``).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(source, text, exc) from None
    return Scenario.from_dict(data, source)


def _syntax_error(source: str, text: str, exc: tomllib.TOMLDecodeError) -> ScenarioError:
    msg = str(exc)
    line = column = None
    if m := _TOML_POSITION.search(msg):
        line, column = int(m.group(1)), int(m.group(2))
        msg = msg[: m.start()]
    elif m := _TOML_END.search(msg):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        msg = msg[: m.start()] + " at end of document"
    where = f"line {line}, column {column}: " if line is not None else ""
    err = scenario_error(source, [("", f"{where}invalid TOML syntax: {msg}")])
    err.line = line  # type: ignore[attr-defined]
    err.column = column  # type: ignore[attr-defined]
    return err


# --------------------------------------------------------------------------------------
# built-in scenarios
# --------------------------------------------------------------------------------------


def _builtin_dir():
    return builtin_dir(_BUILTIN_PACKAGE, _BUILTIN_DIR)


def _builtin_index() -> tuple[tuple[str, str], ...]:
    """(name, description) of every built-in file, sorted by name."""
    return builtin_index(_BUILTIN_PACKAGE, _BUILTIN_DIR)


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario name → one-line description, sorted by name."""
    return dict(_builtin_index())


def builtin_path(name: str):
    """The resource (a ``Traversable``, usually a real file) of built-in scenario ``name``."""
    if name not in dict(_builtin_index()):
        raise _unknown_name(name)
    return _builtin_dir().joinpath(f"{name}.toml")


def _unknown_name(name: str) -> ScenarioError:
    known = list(builtin_scenarios())
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    names = ", ".join(known) or "(none)"
    return scenario_error(
        name,
        [
            (
                "",
                f"no built-in scenario or file named {name!r}{hint}; built-in scenarios: "
                f"{names} (or give the path of a .toml file)",
            )
        ],
    )


# --------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------


def load_scenario(name_or_path: str | os.PathLike[str]) -> Scenario:
    """Load a built-in scenario by name (e.g. ``"vertical-3d"``) or a ``.toml`` file.

    A ``str`` is tried as a built-in name first, then as a path; a :class:`~os.PathLike`
    is always a path.

    Raises:
        ScenarioError: unknown name (lists the built-in names), missing or unreadable file,
            invalid TOML or an invalid scenario.
        TypeError: ``name_or_path`` is neither a string nor a path.
    """
    if isinstance(name_or_path, str):
        if name_or_path in dict(_builtin_index()):
            resource = builtin_path(name_or_path)
            return parse_scenario(resource.read_text(encoding="utf-8"), str(resource))
        path = Path(name_or_path)
        if not path.exists() and not _looks_like_path(name_or_path):
            raise _unknown_name(name_or_path)
    elif isinstance(name_or_path, os.PathLike):
        path = Path(name_or_path)
    else:
        raise TypeError(f"expected a scenario name or a path, got {type(name_or_path).__name__}")
    return _load_file(path)


def _looks_like_path(text: str) -> bool:
    return text.endswith(".toml") or "/" in text or os.sep in text or text.startswith(".")


def _load_file(path: Path) -> Scenario:
    source = str(path)
    if path.is_dir():
        raise scenario_error(source, [("", "is a directory, not a scenario file")])
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        hint = ""
        if path.suffix == ".toml" and path.stem in dict(_builtin_index()):
            hint = f" (the built-in scenario is loaded by its name: {path.stem!r})"
        raise scenario_error(source, [("", f"scenario file not found{hint}")]) from None
    except OSError as exc:
        raise scenario_error(
            source, [("", f"cannot read the file: {exc.strerror or exc}")]
        ) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise scenario_error(
            source, [("", f"not UTF-8 text (byte {exc.start}); TOML files must be UTF-8")]
        ) from None
    return parse_scenario(text, source)


def validate_files(
    paths: Iterable[str | os.PathLike[str]],
) -> list[tuple[str, list[Problem]]]:
    """Validate each scenario (file or built-in name); ``(name, problems)`` per input,
    in order, with an empty list for a valid one. For ``apfnav scenarios validate``."""
    out: list[tuple[str, list[Problem]]] = []
    for p in paths:
        try:
            load_scenario(p)
        except ScenarioError as exc:
            problems = getattr(exc, "problems", None) or [("", str(exc))]
            out.append((str(p), list(problems)))
        else:
            out.append((str(p), []))
    return out
