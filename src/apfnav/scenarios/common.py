"""What scenario files and suite files share, written once.

- **pydantic**, imported here and nowhere else: without it, importing a schema module
  raises :class:`~apfnav.errors.MissingExtraError` naming the extra to install. The
  schema modules (:mod:`apfnav.scenarios.schema`, :mod:`apfnav.experiments.suites.schema`)
  take pydantic's names from this module.
- **Problems**: a ``(field, message)`` pair per mistake; :func:`raise_problems` raises
  those of a model's cross-field check from inside a pydantic validator,
  :func:`problems_error` turns them into the one error of a file.
- **Message helpers**: :func:`got`, :func:`type_name`, :func:`unknown_key_text`,
  :func:`join_path`, :func:`strip_name`.
- **Config tables** (``[controller]``, ``[sequential]``, a suite's ``overrides``):
  :func:`file_keys`, :func:`from_table`, :func:`table_kwargs`, :func:`override_problems`.
- **Built-in files**: :func:`builtin_dir` and :func:`builtin_index` (name and
  description of every shipped ``.toml`` file of a package).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import inspect
import re
import tomllib
from collections.abc import Iterable, Sequence
from importlib import resources
from typing import Any

from apfnav.errors import ApfnavError, ConfigError, MissingExtraError

try:  # the `X as X` form re-exports the names for the schema modules
    from pydantic import BaseModel as BaseModel
    from pydantic import BeforeValidator as BeforeValidator
    from pydantic import ConfigDict as ConfigDict
    from pydantic import Field as Field
    from pydantic import ValidationError as ValidationError
    from pydantic import field_validator as field_validator
    from pydantic import model_validator as model_validator
    from pydantic_core import PydanticCustomError as PydanticCustomError
except ImportError as _exc:  # pragma: no cover - depends on the environment
    raise MissingExtraError(
        "scenario and suite files need pydantic; install it with: pip install '.[sim]' "
        "(from the apfnav checkout)"
    ) from _exc

__all__ = [
    "PROBLEMS",
    "Problem",
    "builtin_dir",
    "builtin_index",
    "config_fields",
    "file_keys",
    "format_problems",
    "from_table",
    "got",
    "join_path",
    "override_problems",
    "problems_error",
    "raise_problems",
    "strip_name",
    "table_kwargs",
    "type_name",
    "unknown_key_text",
]

#: One validation problem: (field path in TOML terms, message).
Problem = tuple[str, str]

PROBLEMS = "apfnav_problems"
"""Error type of the :class:`PydanticCustomError` that :func:`raise_problems` raises (its
``ctx["problems"]`` holds the pairs, paths relative to the model that raised it)."""


# --------------------------------------------------------------------------------------
# problems
# --------------------------------------------------------------------------------------


def raise_problems(problems: Sequence[Problem]) -> None:
    """Raise the collected cross-field problems of one model (paths relative to it) from
    inside a pydantic validator; nothing if there is none."""
    if problems:
        summary = "; ".join(f"{p}: {m}" if p else m for p, m in problems)
        raise PydanticCustomError(
            PROBLEMS, "{summary}", {"summary": summary, "problems": list(problems)}
        )


def format_problems(source: str, problems: Sequence[Problem], noun: str = "scenario") -> str:
    """The text of a file's error: one ``source: field: message`` line each (after a
    ``source: N problems in the <noun>:`` line when there are several)."""
    lines = [
        f"{source}: {field}: {msg}" if field else f"{source}: {msg}" for field, msg in problems
    ]
    if len(lines) == 1:
        return lines[0]
    return f"{source}: {len(lines)} problems in the {noun}:\n" + "\n".join(
        "  " + line for line in lines
    )


def problems_error(cls: type[ApfnavError], source: str, problems: Sequence[Problem],
                   noun: str) -> ApfnavError:
    """A ``cls`` error with the :func:`format_problems` text and ``source`` and
    ``problems`` attributes."""
    err = cls(format_problems(source, problems, noun))
    err.source = source  # type: ignore[attr-defined]
    err.problems = list(problems)  # type: ignore[attr-defined]
    return err


# --------------------------------------------------------------------------------------
# message helpers
# --------------------------------------------------------------------------------------


def type_name(value: Any) -> str:
    """The TOML name of a value's type."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list | tuple):
        return "array"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


def got(value: Any) -> str:
    """``got <TOML type> <value>`` (booleans as TOML writes them, strings cut at 40
    characters, arrays and tables by their type only)."""
    if isinstance(value, bool):
        return f"got boolean {str(value).lower()}"
    if isinstance(value, int):
        return f"got integer {value}"
    if isinstance(value, float):
        return f"got float {value!r}"
    if isinstance(value, str):
        text = value if len(value) <= 40 else value[:37] + "..."
        return f"got string {text!r}"
    if isinstance(value, list | tuple | dict):
        return f"got {type_name(value)}"
    return f"got {type(value).__name__}"


def unknown_key_text(key: str, valid: Iterable[str], noun: str = "key", where: str = "") -> str:
    """``unknown <noun> 'key'<where>; did you mean 'close'? (valid: ...)``."""
    valid = list(valid)
    close = difflib.get_close_matches(str(key), valid, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown {noun} {key!r}{where}{hint} (valid: {', '.join(valid)})"


def join_path(path: str, part: str | int) -> str:
    """``path`` extended by one key (``a.b``), index (``a[2]``) or bracketed part; an
    empty part leaves it as it is."""
    if isinstance(part, int):
        return f"{path}[{part}]"
    if not part:
        return path
    if part.startswith("["):  # an index below ``path``
        return f"{path}{part}"
    return f"{path}.{part}" if path else part


def strip_name(message: str, key: str) -> str:
    """``"w_o: expected ..."`` → ``"expected ..."`` (the path already names the key)."""
    prefix = f"{key}: "
    return message[len(prefix):] if message.startswith(prefix) else message


# --------------------------------------------------------------------------------------
# config tables
# --------------------------------------------------------------------------------------


def config_fields(cls: type) -> list[str]:
    """The constructor's parameter names of a config class (a dataclass's ``init``
    fields)."""
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls) if f.init]
    params = inspect.signature(cls).parameters.values()
    return [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def file_keys(cls: type) -> list[str]:
    """Keys a file table may use: ``cls.file_keys()`` if the config defines it (e.g. angles
    as ``<name>_deg``), else the constructor's parameters."""
    keys = getattr(cls, "file_keys", None)
    return list(keys()) if callable(keys) else config_fields(cls)


def from_table(cls: type, table: dict[str, Any]) -> Any:
    """The config built from a file table: ``cls.from_table`` if defined, else the
    defaults ``with_overrides`` the table, else ``cls(**table)``."""
    build = getattr(cls, "from_table", None)
    if callable(build):
        return build(dict(table))
    if callable(getattr(cls, "with_overrides", None)):
        return cls().with_overrides(**table)
    return cls(**table)


def table_kwargs(cls: type, table: dict[str, Any]) -> dict[str, Any]:
    """A validated file table as constructor keyword arguments of ``cls`` (a new dict;
    ``<name>_deg`` keys, when ``cls.from_table`` reads them, converted to ``<name>`` in
    radians)."""
    if not table:
        return {}
    custom = getattr(cls, "table_kwargs", None)
    if callable(custom):
        return custom(dict(table))
    if not callable(getattr(cls, "from_table", None)):
        return dict(table)
    config = from_table(cls, table)
    return {
        name: getattr(config, name)
        for name in config_fields(cls)
        if name in table or f"{name}_deg" in table
    }


def override_problems(cls: type, overrides: dict[str, Any]) -> list[Problem]:
    """``(key, message)`` for each unknown key or bad value of a config table (key ``""``
    when a rule across keys fails and its message names none or several of them)."""
    if not overrides:
        return []
    valid = file_keys(cls)
    out: list[Problem] = []
    hint = getattr(cls, "key_hint", None)
    for key in overrides:
        if key not in valid:
            moved = hint(key) if callable(hint) else None
            out.append((key, moved or unknown_key_text(key, valid, f"{cls.__name__} parameter")))
    if out:
        return out
    context = getattr(cls, "key_context", None)
    for key, value in overrides.items():
        try:
            from_table(cls, {**(context(key) if callable(context) else {}), key: value})
        except (ConfigError, TypeError, ValueError) as exc:
            out.append((key, strip_name(str(exc), key)))
    if out:
        return out
    try:
        from_table(cls, overrides)
    except (ConfigError, TypeError, ValueError) as exc:
        named = [k for k in overrides if re.search(rf"\b{re.escape(k)}\b", str(exc))]
        if len(named) == 1:
            out.append((named[0], strip_name(str(exc), named[0])))
        else:
            out.append(("", str(exc)))
    return out


# --------------------------------------------------------------------------------------
# built-in files
# --------------------------------------------------------------------------------------


def builtin_dir(package: str, folder: str = "builtin"):
    """The folder (a ``Traversable``) of the ``.toml`` files shipped in ``package``."""
    return resources.files(package).joinpath(folder)


@functools.cache
def builtin_index(package: str, folder: str = "builtin") -> tuple[tuple[str, str], ...]:
    """(name, description) of every ``.toml`` file in :func:`builtin_dir`, sorted by name
    (``"(unreadable)"`` for a file that is not valid TOML)."""
    out = []
    for entry in builtin_dir(package, folder).iterdir():
        if entry.name.endswith(".toml") and entry.is_file():
            try:
                data = tomllib.loads(entry.read_text(encoding="utf-8"))
                description = str(data.get("description", ""))
            except (tomllib.TOMLDecodeError, OSError):  # pragma: no cover - caught by tests
                description = "(unreadable)"
            out.append((entry.name[: -len(".toml")], description))
    return tuple(sorted(out))
