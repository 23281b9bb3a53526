"""``nbrdf serve`` and ``nbrdf bench-server``: registered into the ``nbrdf`` CLI through the
``nbrdf.commands`` entry point (so ``training`` never imports ``server``)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="start the web app and API (uvicorn)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--log-level", default="info")
    p.add_argument(
        "--access-log", action="store_true", help="uvicorn's access log as well as the JSON one"
    )
    p.set_defaults(func=cmd_serve)
    b = sub.add_parser("bench-server", help="server load test and render benchmarks (JSON + PNG)")
    add_bench_arguments(b)
    b.set_defaults(func=cmd_bench)


def add_bench_arguments(ap: argparse.ArgumentParser) -> None:
    from pathlib import Path

    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--duration", type=float, default=30.0, help="mixed load test, seconds")
    ap.add_argument("--render-duration", type=float, default=30.0,
                    help="render256 and render256_cold, seconds each")  # fmt: skip
    ap.add_argument("--warm-materials", type=int, default=16,
                    help="library materials of the warm render256 working set")  # fmt: skip
    ap.add_argument("--decode-requests", type=int, default=300)
    ap.add_argument("--ratio-repeats", type=int, default=40)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/server_bench.json"))
    ap.add_argument("--client", choices=("lean", "httpx"), default="lean",
                    help="load generator: lean (raw asyncio sockets, one event loop) or httpx "
                    "(a client per thread)")  # fmt: skip
    ap.add_argument("--compare-clients", action=argparse.BooleanOptionalAction, default=True,
                    help="the warm render scenario with the other load generator too")  # fmt: skip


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


def cmd_bench(args) -> int:
    from server.bench import run

    return run(args)
