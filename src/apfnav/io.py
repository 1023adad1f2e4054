"""Atomic file output: every file is written to a temporary name beside it, then renamed.

A reader never sees a half-written file, and an exception (or Ctrl-C) while writing
leaves the previous version of the file untouched and no temporary file behind:

>>> from apfnav.io import write_json
>>> write_json("out/metrics.json", {"success": True})        # doctest: +SKIP

The temporary file lives in the destination's directory (``.<name>.<random>.part``) so
that :func:`os.replace` is a rename on one file system, which POSIX and Windows make
atomic. Writers for text, JSON, CSV and Parquet (``pyarrow``, the ``cli`` extra) and for
matplotlib figures are built on :func:`atomic_path`.

An output directory is never cleaned: a command replaces the files it writes and leaves
every other file alone. It then writes :data:`MANIFEST` (``apfnav-manifest.json``)
listing the files of that run, so what is current in a reused directory is never a
guess; :func:`leftover_files` finds the files of an earlier run that this one did not
rewrite (a figure of a suite or a failed world no longer in the results, say).
"""

from __future__ import annotations

import contextlib
import csv
import datetime
import errno
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.errors import require

__all__ = [
    "atomic_path",
    "write_text",
    "write_json",
    "write_csv",
    "write_rows_csv",
    "write_parquet",
    "save_figure",
    "to_jsonable",
    "MANIFEST",
    "read_manifest",
    "write_manifest",
    "leftover_files",
]

MANIFEST = "apfnav-manifest.json"
"""Name of the file, in an output directory, that lists what the last run wrote there."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path to write; on success rename it to ``path``.

    The parent directory is created if needed. On any exception, including
    ``KeyboardInterrupt``, the temporary file is removed and ``path`` is left as it was.
    The new file gets the usual permissions (``0o666`` minus the umask).
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a directory, expected a file name", str(path))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:  # name the file the user asked for, not the temporary one
        raise OSError(exc.errno, f"cannot write here: {exc.strerror}", str(path)) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with contextlib.suppress(OSError):  # e.g. a file system without permissions
            os.chmod(tmp, 0o666 & ~_umask())
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise OSError(exc.errno, f"cannot write here: {exc.strerror}", str(path)) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def to_jsonable(value: Any) -> Any:
    """``value`` with numpy scalars/arrays as Python numbers/lists and NaN/inf as None."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalar or array
        return to_jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as indented JSON (see :func:`to_jsonable`) atomically."""
    return write_text(path, json.dumps(to_jsonable(data), indent=2, sort_keys=False) + "\n")


def write_csv(path: str | os.PathLike[str], columns: Mapping[str, Sequence[Any]]) -> Path:
    """Write named, equally long columns (lists or 1-D arrays) as CSV atomically."""
    names = list(columns)
    data = [list(to_jsonable(columns[n])) for n in names]
    lengths = {len(c) for c in data}
    if len(lengths) > 1:
        got = {n: len(c) for n, c in zip(names, data, strict=True)}
        raise ValueError(f"columns: expected equal lengths, got {got}")
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(zip(*data, strict=True))
    return Path(path)


def write_rows_csv(
    path: str | os.PathLike[str], rows: Sequence[Mapping[str, Any]],
    fieldnames: Sequence[str] | None = None,
) -> Path:
    """Write a list of dicts as CSV atomically (``None`` becomes an empty cell)."""
    names = list(fieldnames) if fieldnames is not None else (list(rows[0]) if rows else [])
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=names, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if v is None else v) for k, v in to_jsonable(dict(row)).items()})
    return Path(path)


def write_parquet(path: str | os.PathLike[str], columns: Mapping[str, Any]) -> Path:
    """Write named columns as a Parquet file atomically (needs ``pyarrow``)."""
    pa = require("pyarrow", "cli")
    pq = require("pyarrow.parquet", "cli")
    arrays = {}
    for name, col in columns.items():
        arr = np.asarray(col)
        arrays[name] = pa.array(arr if arr.dtype.kind in "biufU" else to_jsonable(list(col)))
    table = pa.table(arrays)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return Path(path)


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: float | None = None) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix (default PNG)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    kwargs: dict[str, Any] = {"format": fmt, "bbox_inches": "tight"}
    if dpi is not None:
        kwargs["dpi"] = dpi
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)
    return path


def _relative(path: str | os.PathLike[str], root: Path) -> str:
    p = Path(path)
    try:
        return p.resolve().relative_to(root.resolve()).as_posix()
    except ValueError:  # not under root: keep it as given
        return p.as_posix()


def read_manifest(out_dir: str | os.PathLike[str]) -> list[str]:
    """The files (relative to ``out_dir``) its :data:`MANIFEST` lists; ``[]`` if there is
    none or it cannot be read (a damaged manifest is not an error: it is replaced)."""
    path = Path(out_dir) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [str(f) for f in files if isinstance(f, str)] if isinstance(files, list) else []


def write_manifest(
    out_dir: str | os.PathLike[str], files: Sequence[str | os.PathLike[str]], *,
    command: str, options: Mapping[str, Any] | None = None,
) -> Path:
    """Write :data:`MANIFEST` in ``out_dir`` (atomically): the apfnav version, the command
    and its options, the time (UTC) and the ``files`` this run wrote (relative names)."""
    from apfnav import __version__  # the package root (it loads the controller): lazily

    root = Path(out_dir)
    names = list(dict.fromkeys(_relative(f, root) for f in files))
    data = {
        "apfnav_version": __version__,
        "command": command,
        "options": dict(options or {}),
        "finished_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "files": names,
        "note": "the files this run wrote; other files in this directory were left as they "
                "were (apfnav never deletes files in an output directory)",
    }
    return write_json(root / MANIFEST, data)


def leftover_files(
    out_dir: str | os.PathLike[str], files: Sequence[str | os.PathLike[str]],
    previous: Sequence[str] = (),
) -> tuple[list[str], list[str]]:
    """Files in ``out_dir`` that this run (``files``) did not write: ``(stale, others)``.

    ``stale``: listed by the ``previous`` manifest and still there (an earlier run's
    output this run did not replace); ``others``: the remaining visible files in the
    directories this run wrote into (not the manifest, not hidden files). Relative names,
    sorted.
    """
    root = Path(out_dir)
    written = {_relative(f, root) for f in files} | {MANIFEST}
    stale = sorted({f for f in previous if f not in written and (root / f).is_file()})
    dirs = {root} | {(root / name).parent for name in written}
    others = set()
    for d in dirs:
        with contextlib.suppress(OSError):
            for p in d.iterdir():
                name = _relative(p, root)
                if p.is_file() and not p.name.startswith(".") and name not in written:
                    others.add(name)
    return stale, sorted(others - set(stale))
