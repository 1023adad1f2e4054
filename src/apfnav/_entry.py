"""The ``apfnav`` console script: a clear message when the ``cli`` extra is missing."""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> int:
    """Run :func:`apfnav.cli.main.main`, or say which extra to install (exit 2)."""
    try:
        from apfnav.cli.main import main as cli_main
    except ImportError as exc:
        missing = getattr(exc, "name", None) or str(exc)
        print(f"error: the command needs the 'cli' extra ({missing} is not "
              "installed): pip install '.[cli]' (from the apfnav checkout)", file=sys.stderr)
        return 2
    return cli_main()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
