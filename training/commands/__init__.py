"""The ``nbrdf`` sub-commands, one module per group."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

DATA_DIR_HELP = "fetched data folder (default: $NBRDF_DATA_DIR, else ./data)"
RESULTS_HELP = "folder for the JSON and PNG results (default: $NBRDF_RESULTS_DIR, else ./results)"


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


def guarded(command: str, call: Callable[[], int | None]) -> int:
    """Run a command's function: its exit code, or one error line and 1 for any exception
    (``NBRDF_DEBUG=1`` re-raises), 130 on Ctrl-C, 141 quietly when the reader of stdout left."""
    try:
        return int(call() or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (| head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as e:  # one line for the user; NBRDF_DEBUG=1 shows the traceback
        if os.environ.get("NBRDF_DEBUG"):
            raise
        print(f"nbrdf {command}: error: {error_line(e)}", file=sys.stderr)
        return 1


PATH_LIMIT = 200
"""longest path an error line quotes in full"""


def error_line(e: BaseException) -> str:
    """The one line the CLI prints for an exception: the message of the project's own errors
    and of bad input; path and reason of a file-system error; type and message otherwise,
    marked as an internal error."""
    from training.formats import FormatError
    from training.formats.errors import OutputError
    from training.messages import quoted
    from training.weights import WeightsError

    if isinstance(e, FormatError | WeightsError | OutputError | ValueError):
        text = str(e)
    elif isinstance(e, KeyError):
        text = str(e.args[0]) if e.args else "missing key"
    elif isinstance(e, OSError):
        name = str(e.filename or "")
        where = f"{name if len(name) <= PATH_LIMIT else quoted(name, PATH_LIMIT)}: " if name else ""
        text = f"{where}{e.strerror or e}"
    elif isinstance(e, RecursionError):
        text = "input nested too deeply"
    elif isinstance(e, MemoryError):
        text = "out of memory"
    else:
        text = f"internal error ({type(e).__name__}: {e}); NBRDF_DEBUG=1 shows where"
    return " ".join(text.split()) or type(e).__name__
