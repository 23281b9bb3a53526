"""The ``nbrdf`` sub-commands, one module per group."""

from __future__ import annotations

_argv: list[str] | None = None
"""the arguments ``training.cli.main`` was called with (None: use ``sys.argv``)"""


def set_command_line(argv: list[str] | None) -> None:
    """Record the arguments of the running ``main(argv)`` call (None: ``sys.argv[1:]``)."""
    global _argv
    _argv = None if argv is None else [str(a) for a in argv]


def command_line() -> str:
    """The command line that is running, as ``nbrdf ARGS`` (recorded in result files)."""
    import shlex
    import sys

    args = sys.argv[1:] if _argv is None else _argv
    return "nbrdf " + " ".join(shlex.quote(a) for a in args)
