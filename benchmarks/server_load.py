"""``nbrdf bench-server`` (or ``python -m benchmarks server``): server benchmarks against a real
uvicorn on 127.0.0.1, written to ``benchmarks/results/server_bench.json`` + ``.png``.

Scenarios (render cache OFF in the server under test: no image is ever reused):
  decode       one client, sequential POST /api/decode, with and without the energy check of
               the flags (goal p50 <= 5 ms)
  render256    8 concurrent clients, GET /api/render size 256, random light, a random material
               of a working set of ``--warm-materials`` (16) library materials that were each
               rendered twice before (so their baked programs are cached: the warm path of
               ``server.render.gl``; goal p50 <= 30 ms, p99 <= 100 ms)
  render256_cold  the same clients, POST /api/render size 256 with a NEW latent per request
               (a slider drag: decode + the uniform-block program, never a compile)
  mixed        8 concurrent clients for ``--duration`` s: materials, weights, 64 px thumbnails,
               decode, embedding (the load test: p50/p99 per route, errors)
  ratio, ratio_cold  in process, the same moderngl pipeline: 256 px NBRDF (baked program /
               uniform-block program) vs analytic GGX sphere, median wall time including
               read-back (goal <= 1.35, the paper's Mitsuba ratio)
  ratio_http   one client, GET /api/render 256 PNG of warm materials vs GGX (whole request)
Load generators (``--client``, default ``lean``; every scenario above but ``ratio_http`` uses it):
  lean         ``load_lean``: the keep-alive connections from ONE asyncio (uvloop) event loop
               in this process, raw sockets, pre-built request bytes (~0.1 ms CPU per request)
  httpx        ``load``: one ``httpx.Client`` per thread (~1.5-2 ms CPU per request, on the
               same cores as the server)
  The warm scenario also runs with the other one right after (``render256_httpx`` or
  ``render256_lean``; ``--no-compare-clients`` skips it). Each scenario's ``all`` records
  ``client`` and ``client_cpu_ms_per_request`` (this process's CPU time over its requests).
The server's /api/health ``render_programs`` counters are recorded around both render scenarios
(``programs``), e.g. to show that the cold one compiled nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from benchmarks import REPO, RESULTS


def _stats(ms: list[float], errors: int, wall: float) -> dict:
    a = np.asarray(ms) if ms else np.zeros(1)
    return {
        "requests": len(ms), "errors": errors, "wall_s": round(wall, 2),
        "throughput_rps": round(len(ms) / wall, 1) if wall > 0 else None,
        "p50_ms": round(float(np.percentile(a, 50)), 2),
        "p90_ms": round(float(np.percentile(a, 90)), 2),
        "p99_ms": round(float(np.percentile(a, 99)), 2),
        "max_ms": round(float(a.max()), 2),
    }  # fmt: skip


class Server:
    """uvicorn subprocess serving ``server.main:create_app`` on a free loopback port."""

    def __init__(self, **env: str):
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        self.tmp = Path(tempfile.mkdtemp(prefix="nbrdf-bench-"))
        full = {**os.environ, "NBRDF_DB_PATH": str(self.tmp / "saved.sqlite3"), **env}
        cmd = [sys.executable, "-m", "uvicorn", "server.main:create_app", "--factory",
               "--host", "127.0.0.1", "--port", str(self.port), "--no-access-log",
               "--log-level", "warning"]  # fmt: skip
        self.log = open(self.tmp / "server.log", "wb")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(cmd, cwd=REPO, env=full, stdout=self.log, stderr=self.log)
        import httpx

        t0 = time.monotonic()
        while time.monotonic() - t0 < 120:
            try:
                self.health = httpx.get(self.url + "/api/health", timeout=2).json()
                return
            except (httpx.HTTPError, ValueError):
                if self.proc.poll() is not None:
                    raise RuntimeError((self.tmp / "server.log").read_text()) from None
                time.sleep(0.2)
        raise RuntimeError("server did not start in 120 s")

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.wait(30)
        self.log.close()


def load(url: str, make_request, clients: int, duration: float, max_requests: int = 0) -> dict:
    """``clients`` threads, each looping ``make_request(rng) -> (method, path, json)`` until
    ``duration`` s pass (or ``max_requests`` in total); latency per route key."""
    import httpx

    per: dict[str, list[float]] = {}
    errs: dict[str, int] = {}
    lock = threading.Lock()
    stop_at = time.monotonic() + duration
    count = [0]

    def worker(k: int) -> None:
        rng = random.Random(k)
        with httpx.Client(base_url=url, timeout=30) as c:
            while time.monotonic() < stop_at:
                with lock:
                    if max_requests and count[0] >= max_requests:
                        return
                    count[0] += 1
                key, method, path, body = make_request(rng)
                t0 = time.perf_counter()
                try:
                    r = c.request(method, path, json=body)
                    ok = r.status_code < 400
                except httpx.HTTPError:
                    ok = False
                ms = (time.perf_counter() - t0) * 1000
                with lock:
                    per.setdefault(key, []).append(ms)
                    if not ok:
                        errs[key] = errs.get(key, 0) + 1

    t0 = time.monotonic()
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.monotonic() - t0
    out = {k: _stats(v, errs.get(k, 0), wall) for k, v in sorted(per.items())}
    out["all"] = _stats([x for v in per.values() for x in v], sum(errs.values()), wall)
    out["all"]["clients"] = clients
    return out


def _request_bytes(host: str, method: str, path: str, body) -> bytes:
    """One HTTP/1.1 keep-alive request: method, path, Host; Content-Length and Content-Type
    for a JSON body."""
    head = f"{method} {path} HTTP/1.1\r\nHost: {host}\r\n"
    if body is None:
        if method in ("POST", "PUT", "PATCH"):
            head += "Content-Length: 0\r\n"
        return (head + "\r\n").encode("latin-1")
    data = json.dumps(body, separators=(",", ":")).encode()
    head += f"Content-Type: application/json\r\nContent-Length: {len(data)}\r\n\r\n"
    return head.encode("latin-1") + data


class BadResponse(Exception):
    """A response the lean client cannot frame (chunked, no Content-Length) or a broken one."""


async def _read_response(reader) -> tuple[int, bool]:
    """Read one response (status line, headers, exactly Content-Length body bytes) ->
    (status, keep-alive)."""
    head = await reader.readuntil(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    parts = lines[0].split(" ", 2)
    if len(parts) < 2 or not parts[0].startswith("HTTP/1."):
        raise BadResponse(f"bad status line {lines[0]!r}")
    status = int(parts[1])
    length = None
    keep = parts[0] == "HTTP/1.1"
    for line in lines[1:]:
        if not line:
            continue
        name, _, value = line.partition(":")
        name, value = name.strip().lower(), value.strip().lower()
        if name == "content-length":
            length = int(value)
        elif name == "transfer-encoding" and value != "identity":
            raise BadResponse(f"transfer-encoding {value} (the lean client reads Content-Length)")
        elif name == "connection":
            keep = value != "close" if keep else value == "keep-alive"
    if length is None:
        if status in (204, 304) or 100 <= status < 200:
            return status, keep
        raise BadResponse(f"status {status} without Content-Length")
    await reader.readexactly(length)
    return status, keep


def load_lean(url: str, make_request, clients: int, duration: float, max_requests: int = 0,
              timeout: float = 30.0) -> dict:  # fmt: skip
    """Like :func:`load` (same ``make_request(rng)``, same result), but cheap on the client
    side: ``clients`` keep-alive HTTP/1.1 connections from ONE asyncio event loop (uvloop when
    importable) with raw ``asyncio.open_connection``, the request bytes built before the clock
    starts, the response read by its Content-Length. A status >= 400, a chunked response or one
    without Content-Length, a broken connection or a request past ``timeout`` s is an error
    (the connection is then closed and reopened for the next request)."""
    import asyncio
    from urllib.parse import urlsplit

    u = urlsplit(url)
    host, port = u.hostname, u.port or 80
    host_header = u.netloc
    per: dict[str, list[float]] = {}
    errs: dict[str, int] = {}
    count = [0]
    first_error: list[str] = []

    async def connect():
        return await asyncio.wait_for(asyncio.open_connection(host, port), timeout)

    async def close(writer) -> None:
        if writer is not None:
            writer.close()
            try:
                await asyncio.wait_for(writer.wait_closed(), 1)
            except (OSError, TimeoutError):
                pass

    async def worker(k: int, stop_at: float) -> None:
        rng = random.Random(k)
        try:
            reader, writer = await connect()
        except (OSError, TimeoutError):
            reader = writer = None
        try:
            while time.monotonic() < stop_at:
                if max_requests and count[0] >= max_requests:
                    return
                count[0] += 1
                key, method, path, body = make_request(rng)
                data = _request_bytes(host_header, method, path, body)
                t0 = time.perf_counter()
                ok, keep = False, False
                try:
                    async with asyncio.timeout(timeout):
                        if writer is None:
                            reader, writer = await asyncio.open_connection(host, port)
                        writer.write(data)
                        status, keep = await _read_response(reader)
                    ok = status < 400
                    if not ok and not first_error:
                        first_error.append(f"{key}: status {status}")
                except (OSError, EOFError, ValueError, BadResponse, TimeoutError,
                        asyncio.LimitOverrunError) as e:  # fmt: skip
                    if not first_error:
                        first_error.append(f"{key}: {type(e).__name__}: {e}")
                ms = (time.perf_counter() - t0) * 1000
                per.setdefault(key, []).append(ms)
                if not ok:
                    errs[key] = errs.get(key, 0) + 1
                if not keep:  # an error or Connection: close: a new connection next time
                    await close(writer)
                    reader = writer = None
        finally:
            await close(writer)

    async def main() -> float:
        t0 = time.monotonic()
        stop_at = t0 + duration
        await asyncio.gather(*(worker(k, stop_at) for k in range(clients)))
        return time.monotonic() - t0

    try:
        import uvloop

        factory = uvloop.new_event_loop
    except ImportError:  # pragma: no cover - uvloop is a dependency of uvicorn[standard]
        factory = None
    with asyncio.Runner(loop_factory=factory) as runner:
        wall = runner.run(main())
    out = {k: _stats(v, errs.get(k, 0), wall) for k, v in sorted(per.items())}
    out["all"] = _stats([x for v in per.values() for x in v], sum(errs.values()), wall)
    out["all"]["clients"] = clients
    if first_error:
        out["all"]["first_error"] = first_error[0]
    return out


CLIENTS = {
    "lean": "load_lean: 8 keep-alive HTTP/1.1 connections from one asyncio (uvloop) event loop, "
    "raw sockets, request bytes built before the clock starts",
    "httpx": "load: one httpx.Client (keep-alive) per thread, 8 threads",
}


def run_load(client: str, url: str, make_request, clients: int, duration: float,
             max_requests: int = 0) -> dict:  # fmt: skip
    """``load_lean`` or ``load`` with the benchmark process's own CPU time recorded:
    ``all.client``, ``all.client_cpu_ms_per_request`` (time.process_time around the call: the
    load generator's threads, user + system; the server is another process) and
    ``all.client_sys_ms_per_request`` (its system part, getrusage)."""
    import resource

    fn = load_lean if client == "lean" else load
    r0, c0 = resource.getrusage(resource.RUSAGE_SELF), time.process_time()
    out = fn(url, make_request, clients, duration, max_requests)
    cpu, r1 = time.process_time() - c0, resource.getrusage(resource.RUSAGE_SELF)
    n = out["all"]["requests"]

    def per(x: float) -> float | None:
        return round(x * 1000 / n, 3) if n else None

    out["all"]["client"] = client
    out["all"]["client_cpu_ms_per_request"] = per(cpu)
    # of which in the kernel (loopback TCP, epoll): getrusage's system time
    out["all"]["client_sys_ms_per_request"] = per(r1.ru_stime - r0.ru_stime)
    return out


def http_ratio(url: str, names: list[str], repeats: int) -> dict:
    """Median wall time of one GET /api/render (256 px PNG, cache off) for an NBRDF and for the
    analytic GGX, one client, interleaved: the whole request (HTTP, render, PNG). The materials
    are rendered twice first (warm: their baked programs cached)."""
    import httpx

    nb, gg = [], []
    with httpx.Client(base_url=url, timeout=60) as c:
        for n in names:
            for _ in range(2):
                c.get(f"/api/render?material={n}&size=256").raise_for_status()
        for i in range(repeats):
            for out, q in ((nb, f"material={names[i % len(names)]}"),
                           (gg, f"analytic=ggx:alpha={0.05 + 0.01 * (i % 10):.2f}")):  # fmt: skip
                t0 = time.perf_counter()
                c.get(f"/api/render?{q}&size=256").raise_for_status()
                out.append((time.perf_counter() - t0) * 1000)
    n50, g50 = float(np.median(nb)), float(np.median(gg))
    return {"size": 256, "repeats": repeats, "nbrdf_ms_p50": round(n50, 2),
            "ggx_ms_p50": round(g50, 2), "ratio": round(n50 / g50, 2), "goal": 1.35}  # fmt: skip


def gl_ratio(names: list[str], size: int, repeats: int) -> dict:
    """Median NBRDF and GGX render times (ms) in the same pipeline, interleaved: the NBRDF with
    its baked program (compiled before timing) and with the uniform-block program."""
    from server.render.gl import GGXParams, RenderParams, default_rasterizer_threads
    from server.render.service import RenderService
    from training.library import Library

    svc = RenderService(cache_items=0, rasterizer_threads=default_rasterizer_threads())
    lib = Library()
    weights = [lib.load(n) for n in names]
    p = RenderParams(size=size)
    for w in weights:  # compile every program first
        svc.renderer_call(w, p, "baked")
    svc.renderer_call(weights[0], p, "uniform")
    svc._run(svc.renderer.render_ggx, GGXParams(), p)
    times: dict[str, list[float]] = {"baked": [], "uniform": [], "ggx": []}
    for i in range(repeats):
        w = weights[i % len(weights)]
        for key in ("baked", "uniform", "ggx"):
            t0 = time.perf_counter()
            if key == "ggx":
                svc._run(svc.renderer.render_ggx, GGXParams(alpha=0.05 + 0.01 * (i % 10)), p)
            else:
                svc.renderer_call(w, p, key)
            times[key].append((time.perf_counter() - t0) * 1000)
    renderer = svc.renderer.renderer_name
    svc.close()
    med = {k: float(np.median(v)) for k, v in times.items()}
    out = {}
    for label, key in (("ratio", "baked"), ("ratio_cold", "uniform")):
        out[label] = {"size": size, "repeats": repeats, "gl_renderer": renderer,
                      "program": key, "nbrdf_ms_p50": round(med[key], 3),
                      "ggx_ms_p50": round(med["ggx"], 3),
                      "ratio": round(med[key] / med["ggx"], 2), "goal": 1.35}  # fmt: skip
    return out


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenarios = ("decode", "render256", "render256_lean", "render256_httpx", "render256_cold",
                 "mixed")  # fmt: skip

    def client(s: str, r: dict) -> str:
        c = result.get(s, {}).get("all", r)
        if "client" not in c:
            return ""
        return f" [{c['client']}, {c['client_cpu_ms_per_request']} ms CPU/req]"

    rows = [(f"{s}: {k}{client(s, v)}", v) for s in scenarios
            for k, v in result.get(s, {}).items() if k != "all" or s == "mixed"]  # fmt: skip
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 0.45 * len(rows) + 2), width_ratios=[2.6, 1.4])
    y = np.arange(len(rows))
    ax.barh(y - 0.2, [r[1]["p50_ms"] for r in rows], 0.4, label="p50")
    ax.barh(y + 0.2, [r[1]["p99_ms"] for r in rows], 0.4, label="p99")
    ax.set_yticks(y, [f"{n} ({r['errors']} err)" for n, r in rows])
    ax.set_xscale("log")
    ax.set_xlabel("latency (ms, log)")
    for x, lab in ((5, "decode p50 goal"), (30, "render p50 goal"), (100, "render p99 goal")):
        ax.axvline(x, ls="--", lw=0.8, c="gray")
        ax.text(x, len(rows) - 0.5, lab, rotation=90, fontsize=7, va="top")
    ax.legend()
    ax.set_title(f"server latency, {result['clients']} concurrent clients, cache off; "
                 "[load generator, its CPU per request]", fontsize=9)  # fmt: skip
    labels = {"ratio": "GL\nbaked", "ratio_cold": "GL\nuniform", "ratio_http": "HTTP+PNG\nwarm"}
    groups = [(k, result[k]) for k in labels if k in result]
    x = np.arange(len(groups))
    bx.bar(x - 0.2, [g["nbrdf_ms_p50"] for _, g in groups], 0.4, label="NBRDF")
    bx.bar(x + 0.2, [g["ggx_ms_p50"] for _, g in groups], 0.4, label="GGX")
    bx.set_xticks(x, [f"{labels[k]}\nratio {g['ratio']}" for k, g in groups], fontsize=8)
    bx.set_ylabel("256 px render, median ms")
    bx.set_title("NBRDF / GGX, goal <= 1.35", fontsize=9)
    bx.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(result: dict) -> str:
    """The table for docs/results.md (section Server)."""
    rows = ["| measure | p50 ms | p99 ms | req/s | requests | errors | load generator, its CPU "
            "ms per request | goal |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip

    def row(label: str, r: dict, goal: str, scen: dict | None = None) -> None:
        c = (scen or {}).get("all", r)
        who = f"{c['client']}, {c['client_cpu_ms_per_request']}" if "client" in c else ""
        rows.append(f"| {label} | {r['p50_ms']} | {r['p99_ms']} | {r['throughput_rps']} | "
                    f"{r['requests']} | {r['errors']} | {who} | {goal} |")  # fmt: skip

    for key, r in result.get("decode", {}).items():
        row(f"`{key}`, 1 client", r, "p50 <= 5")
    n = result["clients"]
    for s in ("render256", "render256_lean", "render256_httpx"):
        if s in result:
            row(f"`GET /api/render` 256 px, {n} clients, cache off, warm (baked programs)",
                result[s]["GET /api/render 256"], "p50 <= 30, p99 <= 100", result[s])  # fmt: skip
    if "render256_cold" in result:
        s = result["render256_cold"]
        row(f"`POST /api/render` 256 px, new latent per request, {n} clients, cold "
            "(uniform block)", s["POST /api/render 256 new latent"], "p50 <= 30, p99 <= 100",
            s)  # fmt: skip
    for key, r in result.get("mixed", {}).items():
        row(f"mixed load, {result['clients']} clients: `{key}`", r, "", result["mixed"])
    for key, label in (("ratio", "GL only, baked program (warm)"),
                       ("ratio_cold", "GL only, uniform-block program (cold)"),
                       ("ratio_http", "whole request, warm, 1 httpx client")):  # fmt: skip
        if key in result:
            r = result[key]
            rows.append(f"| NBRDF / GGX 256 px render time, {label} | {r['nbrdf_ms_p50']} / "
                        f"{r['ggx_ms_p50']} = **{r['ratio']}** | | | {r['repeats']} each | | | "
                        "<= 1.35 |")  # fmt: skip
    return "\n".join(rows)


def add_bench_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--duration", type=float, default=30.0, help="mixed load test, seconds")
    ap.add_argument("--render-duration", type=float, default=30.0,
                    help="render256 and render256_cold, seconds each")  # fmt: skip
    ap.add_argument("--warm-materials", type=int, default=16,
                    help="library materials of the warm render256 working set")  # fmt: skip
    ap.add_argument("--decode-requests", type=int, default=300)
    ap.add_argument("--ratio-repeats", type=int, default=40)
    ap.add_argument("--out", type=Path, default=RESULTS / "server_bench.json")
    ap.add_argument("--client", choices=("lean", "httpx"), default="lean",
                    help="load generator: lean (raw asyncio sockets, one event loop) or httpx "
                    "(a client per thread)")  # fmt: skip
    ap.add_argument("--compare-clients", action=argparse.BooleanOptionalAction, default=True,
                    help="the warm render scenario with the other load generator too")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="nbrdf bench-server", description=__doc__.split("\n")[0])
    add_bench_arguments(ap)
    from training.commands import format_command

    args = ap.parse_args(argv)
    args.command_line = format_command(["bench-server", *(sys.argv[1:] if argv is None else argv)])
    return run(args)


def run(args) -> int:
    from tqdm import tqdm

    srv = Server(NBRDF_RENDER_CACHE="false")
    result: dict = {
        "command": args.command_line,
        "load_average_at_start": [round(x, 2) for x in os.getloadavg()],
        "clients": args.clients, "client": args.client, "load_generators": CLIENTS,
        "machine": platform.platform(), "cpus": os.cpu_count(),
        "gl_renderer": srv.health["loaded"]["gl_renderer"],
        "bundle": srv.health["loaded"]["bundle"], "started": time.strftime("%Y-%m-%dT%H:%M:%SZ"),
    }  # fmt: skip
    try:
        import httpx

        names = [m["name"] for m in httpx.get(srv.url + "/api/materials").json()["materials"]]
        names = [n for n in names if not n.startswith("bench-")]
        lat = httpx.get(srv.url + "/api/materials/" + names[0]).json()["latent"]
        steps = tqdm(total=5, desc="bench-server", disable=None)
        if lat is not None:
            zs = [np.array(lat) + 0.05 * i for i in range(16)]
            body = [{"latent": [float(v) for v in z]} for z in zs]
            result["decode"] = {}
            for key, path in (("POST /api/decode", "/api/decode"),
                              ("POST /api/decode?physical_check=false",
                               "/api/decode?physical_check=false")):  # fmt: skip
                one = run_load(args.client, srv.url,
                               lambda r, k=key, p=path: (k, "POST", p, r.choice(body)),
                               1, 120, args.decode_requests)  # fmt: skip
                result["decode"][key] = {**one[key], "client": args.client,
                                         "client_cpu_ms_per_request":
                                         one["all"]["client_cpu_ms_per_request"]}  # fmt: skip
        steps.update()

        def programs() -> dict:
            return httpx.get(srv.url + "/api/health").json()["render_programs"]

        warm = names[: args.warm_materials]
        for n in warm:  # first render: uniform block; second: compiles the baked program
            for _ in range(2):
                httpx.get(srv.url + f"/api/render?material={n}&size=256", timeout=120)
        result["warm_materials"] = warm

        def render(r):
            q = f"material={r.choice(warm)}&size=256&light_theta={r.uniform(0, 80):.2f}"
            return "GET /api/render 256", "GET", f"/api/render?{q}", None

        result["programs"] = {}
        other = "httpx" if args.client == "lean" else "lean"
        # the warm scenario with both load generators back to back: what the client costs
        for key, client in (("render256", args.client), (f"render256_{other}", other)):
            if key != "render256" and not args.compare_clients:
                continue
            before = programs()
            result[key] = run_load(client, srv.url, render, args.clients, args.render_duration)
            result["programs"][key] = {"before": before, "after": programs()}
        steps.update()
        if lat is not None:

            def render_cold(r):
                z = [float(v) + r.gauss(0.0, 0.05) for v in lat]  # a new material every time
                req = {"latent": z, "size": 256, "light_theta": round(r.uniform(0, 80), 2)}
                return "POST /api/render 256 new latent", "POST", "/api/render", req

            before = programs()
            result["render256_cold"] = run_load(args.client, srv.url, render_cold,
                                                args.clients, args.render_duration)  # fmt: skip
            result["programs"]["render256_cold"] = {"before": before, "after": programs()}
        steps.update()

        def mixed(r):
            n = r.choice(names)
            choices = [
                ("GET /api/materials", "GET", "/api/materials", None),
                ("GET /api/materials/{name}", "GET", f"/api/materials/{n}", None),
                ("GET weights?format=bin", "GET", f"/api/materials/{n}/weights?format=bin", None),
                ("GET /api/render 64", "GET", f"/api/render?material={n}&size=64", None),
                ("GET /api/health", "GET", "/api/health", None),
            ]
            if lat is not None:
                choices.append(("POST /api/decode", "POST", "/api/decode", r.choice(body)))
                choices.append(("GET /api/embedding", "GET", "/api/embedding?method=tsne", None))
            return r.choice(choices)

        result["mixed"] = run_load(args.client, srv.url, mixed, args.clients, args.duration)
        result["ratio_http"] = http_ratio(srv.url, names[:8], args.ratio_repeats)
        steps.update()
    finally:
        srv.stop()
    result.update(gl_ratio(names[:8], 256, args.ratio_repeats))
    result["load_average_at_end"] = [round(x, 2) for x in os.getloadavg()]
    steps.update()
    steps.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    plot(result, args.out.with_suffix(".png"))
    keys = ("decode", "render256", "render256_lean", "render256_httpx", "render256_cold",
            "programs", "ratio", "ratio_cold", "ratio_http")  # fmt: skip
    print(json.dumps({k: result[k] for k in keys if k in result},
                     indent=1))  # fmt: skip
    print(markdown(result))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
