"""TOML text of a plain dict: the subset scenario files use (``Scenario.to_toml``)."""

from __future__ import annotations

import json
import re
from typing import Any

__all__ = ["dump_toml"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any, indent: str = "") -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        items = [_value(v, indent + "  ") for v in value]
        flat = "[" + ", ".join(items) + "]"
        if len(flat) <= 88 or not any(isinstance(v, list | tuple) for v in value):
            return flat
        inner = indent + "  "
        return "[\n" + "".join(f"{inner}{item},\n" for item in items) + indent + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    if hasattr(value, "isoformat"):
        return value.isoformat()
    raise TypeError(f"cannot write a {type(value).__name__} to TOML")


def _is_table_array(value: Any) -> bool:
    return (
        isinstance(value, list | tuple)
        and len(value) > 0
        and all(isinstance(v, dict) for v in value)
    )


def _emit(prefix: str, table: dict[str, Any], lines: list[str]) -> None:
    for k, v in table.items():
        if v is None:
            continue
        if not (isinstance(v, dict) and v) and not _is_table_array(v):
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in table.items():
        name = f"{prefix}{_key(k)}"
        if isinstance(v, dict) and v:
            lines.append("")
            lines.append(f"[{name}]")
            _emit(name + ".", v, lines)
        elif _is_table_array(v):
            for item in v:
                lines.append("")
                lines.append(f"[[{name}]]")
                _emit(name + ".", item, lines)


def dump_toml(data: dict[str, Any]) -> str:
    """TOML text of a dict of scalars, arrays, tables and arrays of tables."""
    lines: list[str] = []
    _emit("", data, lines)
    return "\n".join(lines).lstrip("\n") + "\n"
