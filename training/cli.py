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
    from training.formats import FormatError
    from training.weights import WeightsError

    args.command_line = format_command(sys.argv[1:] if argv is None else argv)

    try:
        return int(args.func(args) or 0)
    except (FormatError, WeightsError, ValueError, KeyError, FileNotFoundError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"nbrdf {args.command}: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
