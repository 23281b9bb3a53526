"""The ``nbrdf`` sub-commands, one module per group."""

from __future__ import annotations

import argparse


def format_command(argv: list[str]) -> str:
    """``argv`` (the arguments after the program name) as ``nbrdf ARGS``, shell-quoted."""
    import shlex

    return "nbrdf " + " ".join(shlex.quote(str(a)) for a in argv)


def command_line(args: argparse.Namespace) -> str:
    """The command line that is running, as ``nbrdf ARGS`` (recorded in result files).

    ``training.cli.main`` stores it on ``args`` (from its ``argv``, else ``sys.argv``); a
    namespace built another way falls back to ``sys.argv``."""
    import sys

    return getattr(args, "command_line", None) or format_command(sys.argv[1:])
