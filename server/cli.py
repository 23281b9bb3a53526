"""``nbrdf serve``: registered into the ``nbrdf`` CLI through the
``nbrdf.commands`` entry point (so ``training`` never imports ``server``)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="start the web app and API (uvicorn)")
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default loopback only; 0.0.0.0 for every interface)",
    )
    p.add_argument("--port", type=int, default=8000, help="TCP port")
    p.add_argument(
        "--log-level",
        default="info",
        choices=("critical", "error", "warning", "info", "debug", "trace"),
        help="uvicorn's log level",
    )
    p.add_argument(
        "--access-log", action="store_true", help="uvicorn's access log as well as the JSON one"
    )
    p.set_defaults(func=cmd_serve)


def cmd_serve(args) -> int:
    import uvicorn

    uvicorn.run(
        "server.main:create_app",
        factory=True,
        host=args.host,
        port=args.port,
        log_level=args.log_level,
        access_log=args.access_log,
        timeout_graceful_shutdown=30,
    )
    return 0
