"""What every ``apfnav`` command prints on a mistake, and the loop that runs a command.

One style for every user-facing error, whichever command or layer raised it::

    error: <file, option or argument>: <what was expected, what was got>

on stderr, one line per problem (a scenario or suite file with several problems gives
one line for each, every one naming the file and the field), exit status 2, never a
traceback. Options are named as they are typed (``--out``, ``--workers``), arguments
as in the usage line (``SCENARIO``). A usage mistake (unknown option, missing argument)
adds ``(see 'apfnav <command> --help')``. A bug prints one line ``error: internal
error: ...`` and exits with 1 (``APFNAV_DEBUG=1`` re-raises it for the traceback);
Ctrl-C exits with 130 (and SIGTERM, which ``apfnav batch`` handles as Ctrl-C, with 143).

Only typer is imported here (click's exception classes are recognised by name, whether
typer bundles click or not), so the batch and benchmark commands can share it.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from apfnav.errors import ApfnavError, ConfigError
from apfnav.io import leftover_files, read_manifest, write_manifest

__all__ = [
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "MAX_WORKERS",
    "PREFIX",
    "check_out_dir",
    "check_range",
    "check_results_file",
    "check_out_file",
    "click_error_line",
    "error_lines",
    "finish_out_dir",
    "print_error",
    "run_command",
]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM: a batch stopped by SIGTERM (apfnav.cli.batch)

PREFIX = "error: "
"""Start of every error line."""

MAX_WORKERS = 1024
"""Most worker processes of a ``--workers`` option (a process pool starts them all)."""


def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def error_lines(exc: BaseException) -> list[str]:
    """The message lines (without :data:`PREFIX`) of an apfnav, value or OS error.

    An error carrying ``problems`` (``(field, message)`` pairs) and a ``source`` (the
    scenario and suite errors) gives one ``source: field: message`` line per problem;
    an :class:`OSError` gives ``file: reason``.
    """
    problems = getattr(exc, "problems", None)
    if problems:
        src = getattr(exc, "source", None)
        lines = []
        for field, message in problems:
            parts = [_one_line(p) for p in (src, field, message) if p]
            lines.append(": ".join(parts))
        return lines
    if isinstance(exc, OSError) and exc.strerror:
        name = exc.filename if exc.filename is not None else ""
        return [f"{name}: {exc.strerror}" if name else str(exc.strerror)]
    return [_one_line(exc) or type(exc).__name__]


def print_error(exc_or_text: BaseException | str) -> None:
    """Print an error (an exception, see :func:`error_lines`, or a text) on stderr."""
    lines = [exc_or_text] if isinstance(exc_or_text, str) else error_lines(exc_or_text)
    for line in lines:
        print(PREFIX + _one_line(line), file=sys.stderr)


def _kinds(exc: BaseException) -> set[str]:
    return {c.__name__ for c in type(exc).__mro__}


def _param_name(param: Any) -> str | None:
    """An option as typed (its long name), an argument as in the usage line."""
    if param is None:
        return None
    opts = list(getattr(param, "opts", None) or [])
    if getattr(param, "param_type_name", "") == "argument" or not opts:
        name = getattr(param, "name", None) or (opts[0] if opts else "")
        return str(name).upper() or None
    longs = [o for o in opts if o.startswith("--")]
    return max(longs or opts, key=len)


def _hint_name(hint: Any) -> str | None:
    """The name in a click ``param_hint`` (``"'--out'"``, ``"'-c' / '--controller'"``)."""
    if hint is None:
        return None
    if isinstance(hint, list | tuple):
        names = [str(h).strip("'\"") for h in hint]
    else:
        names = [h.strip().strip("'\"") for h in str(hint).split(" / ")]
    longs = [n for n in names if n.startswith("--")]
    return max(longs or names, key=len) if names else None


def _sentence(text: str) -> str:
    """``"Input should be ..."`` -> ``"input should be ..."`` (no final full stop)."""
    text = _one_line(text).rstrip(".")
    if len(text) > 1 and text[0].isupper() and text[1].islower():
        text = text[0].lower() + text[1:]
    return text


def click_error_line(exc: BaseException) -> str:
    """``subject: message`` of a click/typer usage error (an option as typed)."""
    kinds = _kinds(exc)
    raw = str(getattr(exc, "message", "") or "")
    if "NoSuchOption" in kinds:
        close = list(getattr(exc, "possibilities", None) or [])
        hint = f" (did you mean {' or '.join(close)}?)" if close else ""
        return f"{exc.option_name}: no such option{hint}"  # type: ignore[attr-defined]
    if "MissingParameter" in kinds:
        param = getattr(exc, "param", None)
        name = _hint_name(getattr(exc, "param_hint", None)) or _param_name(param)
        what = getattr(exc, "param_type", None) or getattr(param, "param_type_name", "value")
        return f"{name}: required {what} is missing"
    if "BadParameter" in kinds:
        name = _hint_name(getattr(exc, "param_hint", None)) or _param_name(
            getattr(exc, "param", None))
        return f"{name}: {_sentence(raw)}" if name else _sentence(raw)
    m = re.fullmatch(r"Option '([^']+)' (.+)", _one_line(raw))
    if m:
        return f"{m.group(1)}: {_sentence(m.group(2))}"
    m = re.fullmatch(r"No such command '([^']+)'\.?\s*(.*)", _one_line(raw))
    if m:
        more = f" ({_sentence(m.group(2))})" if m.group(2) else ""
        return f"{m.group(1)}: no such command{more}"
    m = re.fullmatch(r"Got unexpected extra argument(?:s|\(s\))? \((.*)\)", _one_line(raw))
    if m:
        return f"{m.group(1)}: unexpected extra argument"
    if "FileError" in kinds:
        name = getattr(exc, "ui_filename", None) or getattr(exc, "filename", "")
        return f"{name}: {_sentence(raw)}"
    fmt = getattr(exc, "format_message", None)
    return _sentence(fmt() if callable(fmt) else raw)


def _command_path(exc: BaseException, command: Any, argv: Sequence[str] | None,
                  prog: str) -> str:
    ctx = getattr(exc, "ctx", None)
    path = ctx.command_path if ctx is not None else prog
    if path == prog and argv:  # an error raised before the subcommand's context exists
        names = getattr(command, "commands", {}) or {}
        first = next((a for a in argv if not a.startswith("-")), None)
        if first in names:
            path = f"{prog} {first}"
    return path


def run_command(command: Any, argv: Sequence[str] | None = None, prog: str = "apfnav") -> int:
    """Run a click command built by typer; the exit status (never raises on a mistake)."""
    args = list(argv) if argv is not None else sys.argv[1:]
    try:
        rv = command.main(args=args, prog_name=prog, standalone_mode=False)
    except Exception as exc:
        kinds = _kinds(exc)
        if "Exit" in kinds and "ClickException" not in kinds:
            code = getattr(exc, "exit_code", 0)
            return int(code or 0)
        if "Abort" in kinds:
            print("interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        if "ClickException" in kinds:
            if "NoArgsIsHelpError" in kinds:
                print(exc.format_message())  # type: ignore[attr-defined]
                return EXIT_OK
            where = _command_path(exc, command, args, prog)
            hint = f" (see '{where} --help')" if "UsageError" in kinds else ""
            print_error(click_error_line(exc) + hint)
            code = getattr(exc, "exit_code", EXIT_USAGE)
            return code if isinstance(code, int) and code else EXIT_USAGE
        if isinstance(exc, ApfnavError | ValueError | OSError):
            print_error(exc)
            return EXIT_USAGE
        if os.environ.get("APFNAV_DEBUG"):  # a bug: one line, the traceback on request
            raise
        print_error(f"internal error: {type(exc).__name__}: {_one_line(exc)} "
                    f"(set APFNAV_DEBUG=1 for the traceback, and please report it)")
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return rv if isinstance(rv, int) else EXIT_OK


def _bad_parameter(option: str, message: str) -> Exception:
    return ConfigError(f"{option}: {message}")


def _num(x: Any, exact: bool = False) -> str:
    return str(x) if isinstance(x, int) or exact else f"{x:g}"


def check_range(option: str, value: Any, low: Any, high: Any, what: str = "a number",
                unit: str = "") -> None:
    """Make sure the number ``value`` of ``option`` is in ``[low, high]`` (NaN is not).

    Raises:
        ConfigError: ``option: expected <what> in [low, high] <unit>, got <value>``.
    """
    if not low <= value <= high:
        unit = f" {unit}" if unit else ""
        raise _bad_parameter(option, f"expected {what} in [{_num(low)}, {_num(high)}]{unit}, "
                                     f"got {_num(value, exact=True)}")


def check_out_dir(path: Path, option: str = "--out") -> None:
    """Create ``path`` and make sure files can be written there, before any work is done.

    Raises:
        ConfigError: naming ``option`` and the path (a file, or not writable).
    """
    if path.exists() and not path.is_dir():
        raise _bad_parameter(option, f"{path}: expected a directory, got a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".apfnav-probe-"):
            pass
    except OSError as exc:
        raise _bad_parameter(option, f"{path}: cannot write here "
                                     f"({exc.strerror or exc})") from None


def check_results_file(path: Path) -> None:
    """Make sure ``path`` is an existing results file, before an output directory is
    created for a report of it (a mistyped file name leaves nothing behind).

    Raises:
        StoreError: ``path`` is missing, a directory, or not a results file.
    """
    from apfnav.experiments.batch.store import ResultStore  # not at start-up: sqlite3, numpy

    ResultStore(path, create=False).close()


def check_out_file(path: Path, option: str = "--out") -> None:
    """Make sure the file ``path`` can be written (its directory is created)."""
    if path.is_dir():
        raise _bad_parameter(option, f"{path}: expected a file name, got a directory")
    check_out_dir(path.parent if str(path.parent) else Path("."), option)


def finish_out_dir(out: Path, files: Sequence[Any], command: str,
                   options: dict[str, Any] | None = None, option: str = "--out",
                   echo: bool = False) -> Path:
    """After a command wrote ``files`` into ``out``: write the manifest of this run there
    and say (stderr) which files of the directory this run did not write.

    Nothing is deleted. Files an earlier run's manifest lists that this run did not
    rewrite get a warning naming them (they may be stale: a figure of a suite no longer
    in the results, say); other files only a one-line note with their number. With
    ``echo``, ``wrote <manifest>`` is printed first.
    """
    previous = read_manifest(out)
    manifest = write_manifest(out, files, command=command, options=options)
    if echo:
        print(f"wrote {manifest}", file=sys.stderr)
    stale, others = leftover_files(out, files, previous)
    listed = f"{manifest} lists the files of this run"
    more = f"; {len(others)} other file(s) there untouched" if others else ""
    if stale:
        shown = ", ".join(stale[:5]) + (f" and {len(stale) - 5} more" if len(stale) > 5 else "")
        print(f"warning: {option}: {out}: {len(stale)} file(s) of an earlier run were not "
              f"rewritten by this one and are left as they were (possibly stale): {shown}"
              f"{more}; {listed}", file=sys.stderr)
    elif others:
        print(f"note: {option}: {out}: {len(others)} file(s) there were not written by this "
              f"run and are left as they were; {listed}", file=sys.stderr)
    return manifest


def print_feasibility(scenarios: Any) -> None:
    """Print on stderr, before any run, the feasibility warnings of the design for each
    distinct vehicle and sensor of ``scenarios`` (:func:`apfnav.sim.designed.
    design_warnings`): ``warning: <scenario>: <what this sensor cannot serve>``."""
    from apfnav.sim.designed import design_warnings

    for where, text in design_warnings(scenarios):
        print(f"warning: {where}: {text}", file=sys.stderr)
