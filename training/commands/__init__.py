"""The ``nbrdf`` sub-commands, one module per group."""

from __future__ import annotations


def command_line() -> str:
    """The command line that is running, as ``nbrdf ARGS`` (recorded in result files)."""
    import shlex
    import sys

    return "nbrdf " + " ".join(shlex.quote(a) for a in sys.argv[1:])
