"""What made a run: its resolved configuration, the backend and apfnav's version.

The results store keys a run by ``config_hash``, the sha256 of :func:`run_identity`'s
canonical JSON: the controller's name (or ``"package.module:factory"``), every parameter
the controller uses on that scenario after defaults, the scenario's table and the vehicle
hints (:meth:`apfnav.control.registry.ControllerEntry.resolved_config`), the backend
(``"numba"`` when the compiled kernels are on, :func:`apfnav.control.jit.enabled`,
else ``"numpy"``), ``apfnav.__version__``, and the overrides as the suite writes them (so
two entries of a suite whose overrides happen to resolve alike, one restating a default,
stay two sets of runs, as they always were). A changed default, another backend or
another apfnav therefore never resumes into runs made before.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import apfnav
from apfnav.control import jit
from apfnav.sim.controllers import resolve

__all__ = ["RUN_HASH_VERSION", "RunIdentity", "backend", "run_identity"]

RUN_HASH_VERSION = "apfnav-run-v2"
"""Salt of :attr:`RunIdentity.config_hash` (changes when the payload's layout does)."""


@dataclass(frozen=True)
class RunIdentity:
    """The facts a run is keyed by.

    Attributes:
        config_json: canonical JSON of the resolved configuration (keys sorted, numbers
            as floats).
        backend: ``"numba"`` or ``"numpy"``.
        apfnav_version: ``apfnav.__version__``.
        config_hash: sha256 (hex) of the three with the controller's name and the
            overrides as written.
    """

    config_json: str
    backend: str
    apfnav_version: str
    config_hash: str


def backend() -> str:
    """``"numba"`` when the compiled kernels are used in this process, else ``"numpy"``."""

    return "numba" if jit.enabled() else "numpy"


def _canonical(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, Mapping):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if hasattr(value, "__float__"):
        return float(value)
    return str(value)


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def run_identity(scenario: Any, controller: Any, params: Mapping[str, Any] | None = None,
                 table: Mapping[str, Any] | None = None, *,
                 backend_name: str | None = None) -> RunIdentity:
    """The identity of a run of ``controller`` (a spec for
    :func:`apfnav.control.registry.resolve`) with ``params`` (the factory's keywords,
    radians) on ``scenario``; ``table``: the overrides as written in the suite (default:
    ``params``); ``backend_name`` defaults to :func:`backend`.

    Raises:
        ConfigError: an unknown controller or parameters it rejects.
    """

    entry = resolve(controller)
    config = _canonical(entry.resolved_config(scenario, dict(params or {})))
    config_json = _dumps(config)
    be = backend() if backend_name is None else str(backend_name)
    version = str(apfnav.__version__)
    written = _canonical(dict(params or {}) if table is None else dict(table))
    payload = _dumps({"controller": entry.name, "config": config, "backend": be,
                      "apfnav_version": version, "overrides": written})
    digest = hashlib.sha256(f"{RUN_HASH_VERSION}\n{payload}".encode()).hexdigest()
    return RunIdentity(config_json, be, version, digest)
