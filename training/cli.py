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
from importlib.metadata import entry_points, version

COMMAND_MODULES = [
    "training.commands.core",
    "training.commands.autoencoder",
    "training.commands.fit",
    "training.commands.importance",
    "training.commands.stability",
    "training.commands.bench",
]


LAB_COMMANDS = {
    "bench-fit": "fitting benchmarks (a checkout's benchmarks/: python -m benchmarks fit)",
    "bench-server": "server load test and render ratios (python -m benchmarks server)",
    "bench-gl": "moderngl cost of the LOD candidates (python -m benchmarks gl)",
    "bench-webgl": "WebGL2 frame times in headless Chromium (python -m benchmarks webgl)",
}
"""commands that run the lab's code (``benchmarks``, in a checkout, not installed)"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="nbrdf",
        description="Neural BRDFs: fetch data, convert, fit, explore and serve materials.",
    )
    parser.add_argument(
        "--version", action="version", version=f"%(prog)s {version('nbrdf-explorer')}"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    for name, what in LAB_COMMANDS.items():
        sub.add_parser(name, help=what, add_help=False)
    for ep in entry_points(group="nbrdf.commands"):
        ep.load()(sub)
    return parser


def run_lab(command: str, argv: list[str]) -> int:
    """Run a ``LAB_COMMANDS`` command through ``python -m benchmarks`` of this checkout."""
    from training.paths import REPO

    if not (REPO / "benchmarks" / "__main__.py").is_file():
        print(f"nbrdf {command}: error: needs the checkout's benchmarks/ ({REPO})", file=sys.stderr)
        return 1
    if str(REPO) not in sys.path:
        sys.path.insert(0, str(REPO))
    from benchmarks.__main__ import NBRDF_COMMANDS
    from benchmarks.__main__ import main as benchmarks_main

    return benchmarks_main([NBRDF_COMMANDS[command], *argv])


def main(argv: list[str] | None = None) -> int:
    args_given = sys.argv[1:] if argv is None else list(argv)
    if args_given and args_given[0] in LAB_COMMANDS:
        from training.commands import guarded

        return guarded(args_given[0], lambda: run_lab(args_given[0], args_given[1:]))
    parser = build_parser()
    args = parser.parse_args(args_given)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from training.commands import format_command, guarded

    args.command_line = format_command(args_given)
    return guarded(args.command, lambda: args.func(args))


if __name__ == "__main__":
    sys.exit(main())
