"""Helpers for tests that start apfnav in a child process."""

import signal


def default_sigint() -> None:
    """``preexec_fn`` for the child: SIGINT back to its default, so that Python turns it
    into KeyboardInterrupt even when the tests run as a background job (which starts with
    SIGINT ignored, and Python then never raises it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
