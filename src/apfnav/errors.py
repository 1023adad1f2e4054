"""The apfnav error hierarchy.

Every error apfnav raises on a user mistake is an :class:`ApfnavError`, and each class
also subclasses the matching built-in error, so ``except ValueError`` keeps working.
"""

from __future__ import annotations

import difflib
import importlib

__all__ = [
    "ApfnavError",
    "ConfigError",
    "InputError",
    "ScenarioError",
    "SuiteError",
    "MissingExtraError",
    "unknown_names",
]


class ApfnavError(Exception):
    """Base class of every error apfnav raises deliberately."""


class ConfigError(ApfnavError, ValueError):
    """A configuration value is out of range or of the wrong type (names the parameter)."""


class InputError(ApfnavError, ValueError):
    """A run-time input (position, detections, destination) is malformed."""


class ScenarioError(ApfnavError, ValueError):
    """A scenario file or name is invalid: names the file, the field and what was expected."""


class SuiteError(ApfnavError, ValueError):
    """A suite file is invalid: names the file, the field and what was expected."""


class MissingExtraError(ApfnavError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


def unknown_names(unknown, valid, noun: str = "parameter") -> str:
    """``name: unknown <noun> (did you mean 'close'?)`` per unknown name, then the valid ones.

    ``unknown`` and ``valid`` are iterables of names (``valid`` in the order to list them);
    the closest valid name comes from :func:`difflib.get_close_matches`.
    """
    valid = list(valid)
    parts = []
    for name in unknown:
        close = difflib.get_close_matches(str(name), valid, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        parts.append(f"{name}: unknown {noun}{hint}")
    return f"{'; '.join(parts)}; valid: {', '.join(valid)}"


def require(module: str, extra: str):
    """Import ``module`` or raise :class:`MissingExtraError` naming the pip extra."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError(
            f"{module!r} is not installed; install it with: pip install '.[{extra}]' "
            f"(from the apfnav checkout)"
        ) from exc
