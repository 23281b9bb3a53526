"""The ``nbrdf`` command line.

Commands live in modules that expose ``register(subparsers)``; each registers its
subcommands with a ``func(args) -> int`` default. Heavy imports (torch) happen inside the
command functions, so ``nbrdf --help`` and light commands stay fast. Other packages add
commands through the entry-point group ``nbrdf.commands`` (the server adds ``serve`` this way,
so ``training`` never imports ``server``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from importlib.metadata import entry_points

COMMAND_MODULES = [
    "training.commands.core",
    "training.commands.autoencoder",
    "training.commands.fit",
    "training.commands.importance",
    "training.commands.stability",
    "training.commands.bench",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="nbrdf",
        description="Neural BRDFs: fetch data, convert, fit, explore and serve materials.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    for ep in entry_points(group="nbrdf.commands"):
        ep.load()(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from training.commands import format_command

    args.command_line = format_command(sys.argv[1:] if argv is None else argv)

    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (| head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as e:  # one line for the user; NBRDF_DEBUG=1 shows the traceback
        if os.environ.get("NBRDF_DEBUG"):
            raise
        print(f"nbrdf {args.command}: error: {error_line(e)}", file=sys.stderr)
        return 1


PATH_LIMIT = 200
"""longest path an error line quotes in full"""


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


if __name__ == "__main__":
    sys.exit(main())
