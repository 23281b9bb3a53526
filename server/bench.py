"""``nbrdf bench-server`` (or ``python -m server.bench``): server benchmarks against a real
uvicorn on 127.0.0.1, written to ``benchmarks/results/server_bench.json`` + ``.png``.

Scenarios (render cache OFF in the server under test):
  decode      one client, sequential POST /api/decode, with and without the Monte Carlo
              energy check of the flags (goal p50 <= 5 ms)
  render256   8 concurrent clients, GET /api/render size 256, random material and light
              (goal p50 <= 30 ms, p99 <= 100 ms)
  mixed       8 concurrent clients for ``--duration`` s: materials, weights, 64 px thumbnails,
              decode, embedding (the load test: p50/p99 per route, errors)
  ratio       in process, the same moderngl pipeline: 256 px NBRDF vs analytic GGX sphere,
              median wall time including read-back (goal <= 1.35, the paper's Mitsuba ratio)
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

from server.settings import REPO

RESULTS = REPO / "benchmarks" / "results"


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


def http_ratio(url: str, names: list[str], repeats: int) -> dict:
    """Median wall time of one GET /api/render (256 px PNG, cache off) for an NBRDF and for the
    analytic GGX, one client, interleaved: the whole request (HTTP, render, PNG)."""
    import httpx

    nb, gg = [], []
    with httpx.Client(base_url=url, timeout=60) as c:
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
    """Median NBRDF and GGX render times (ms) in the same pipeline, interleaved."""
    from server.render.gl import GGXParams, RenderParams
    from server.render.service import RenderService
    from training.library import Library

    svc = RenderService(cache_items=0)
    lib = Library()
    weights = [lib.load(n) for n in names]
    p = RenderParams(size=size)
    nb, gg = [], []
    svc.renderer_call(weights[0], p)  # compile both programs first
    svc._run(svc.renderer.render_ggx, GGXParams(), p)
    for i in range(repeats):
        t0 = time.perf_counter()
        svc.renderer_call(weights[i % len(weights)], p)
        nb.append((time.perf_counter() - t0) * 1000)
        t0 = time.perf_counter()
        svc._run(svc.renderer.render_ggx, GGXParams(alpha=0.05 + 0.01 * (i % 10)), p)
        gg.append((time.perf_counter() - t0) * 1000)
    renderer = svc.renderer.renderer_name
    svc.close()
    n50, g50 = float(np.median(nb)), float(np.median(gg))
    return {"size": size, "repeats": repeats, "gl_renderer": renderer,
            "nbrdf_ms_p50": round(n50, 3), "ggx_ms_p50": round(g50, 3),
            "ratio": round(n50 / g50, 2), "goal": 1.35}  # fmt: skip


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [(f"{s}: {k}", v) for s in ("decode", "render256", "mixed")
            for k, v in result.get(s, {}).items() if k != "all" or s == "mixed"]  # fmt: skip
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 0.45 * len(rows) + 2), width_ratios=[3, 1])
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
    ax.set_title(f"server latency, {result['clients']} concurrent clients, cache off")
    groups = [(k, result[k]) for k in ("ratio", "ratio_http") if k in result]
    x = np.arange(len(groups))
    bx.bar(x - 0.2, [g["nbrdf_ms_p50"] for _, g in groups], 0.4, label="NBRDF")
    bx.bar(x + 0.2, [g["ggx_ms_p50"] for _, g in groups], 0.4, label="GGX")
    bx.set_xticks(x, [f"{'GL only' if k == 'ratio' else 'HTTP+PNG'}\nratio {g['ratio']}"
                      for k, g in groups])  # fmt: skip
    bx.set_ylabel("256 px render, median ms")
    bx.set_title("NBRDF / GGX, goal <= 1.35", fontsize=9)
    bx.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(result: dict) -> str:
    """The table for docs/benchmarks.md (section Server)."""
    rows = ["| measure | p50 ms | p99 ms | requests | errors | goal |", "|---|---|---|---|---|---|"]

    def row(label: str, r: dict, goal: str) -> None:
        rows.append(f"| {label} | {r['p50_ms']} | {r['p99_ms']} | {r['requests']} | "
                    f"{r['errors']} | {goal} |")  # fmt: skip

    for key, r in result.get("decode", {}).items():
        row(f"`{key}`, 1 client", r, "p50 <= 5")
    if "render256" in result:
        n = result["clients"]
        row(f"`GET /api/render` 256 px, {n} clients, cache off",
            result["render256"]["GET /api/render 256"], "p50 <= 30, p99 <= 100")  # fmt: skip
    for key, r in result.get("mixed", {}).items():
        row(f"mixed load, {result['clients']} clients: `{key}`", r, "")
    for key, label in (("ratio", "GL only"), ("ratio_http", "whole request")):
        if key in result:
            r = result[key]
            rows.append(f"| NBRDF / GGX 256 px render time, {label} | {r['nbrdf_ms_p50']} / "
                        f"{r['ggx_ms_p50']} = **{r['ratio']}** | | {r['repeats']} each | | "
                        "<= 1.35 |")  # fmt: skip
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="nbrdf bench-server", description=__doc__.split("\n")[0])
    from server.cli import add_bench_arguments

    add_bench_arguments(ap)
    return run(ap.parse_args(argv))


def run(args) -> int:
    from tqdm import tqdm

    srv = Server(NBRDF_RENDER_CACHE="false")
    result: dict = {
        "command": " ".join(["nbrdf bench-server", *sys.argv[2 if "bench-server" in
                                                             sys.argv[1:2] else 1 :]]),
        "load_average_at_start": [round(x, 2) for x in os.getloadavg()],
        "clients": args.clients, "machine": platform.platform(), "cpus": os.cpu_count(),
        "gl_renderer": srv.health["loaded"]["gl_renderer"],
        "bundle": srv.health["loaded"]["bundle"], "started": time.strftime("%Y-%m-%dT%H:%M:%SZ"),
    }  # fmt: skip
    try:
        import httpx

        names = [m["name"] for m in httpx.get(srv.url + "/api/materials").json()["materials"]]
        names = [n for n in names if not n.startswith("bench-")]
        lat = httpx.get(srv.url + "/api/materials/" + names[0]).json()["latent"]
        steps = tqdm(total=4, desc="bench-server")
        if lat is not None:
            zs = [np.array(lat) + 0.05 * i for i in range(16)]
            body = [{"latent": [float(v) for v in z]} for z in zs]
            result["decode"] = {}
            for key, path in (("POST /api/decode", "/api/decode"),
                              ("POST /api/decode?physical_check=false",
                               "/api/decode?physical_check=false")):  # fmt: skip
                one = load(srv.url, lambda r, k=key, p=path: (k, "POST", p, r.choice(body)),
                           1, 120, args.decode_requests)  # fmt: skip
                result["decode"][key] = one[key]
        steps.update()

        def render(r):
            q = f"material={r.choice(names)}&size=256&light_theta={r.uniform(0, 80):.2f}"
            return "GET /api/render 256", "GET", f"/api/render?{q}", None

        httpx.get(srv.url + f"/api/render?material={names[0]}&size=256", timeout=120)  # warm
        result["render256"] = load(srv.url, render, args.clients, args.render_duration)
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

        result["mixed"] = load(srv.url, mixed, args.clients, args.duration)
        result["ratio_http"] = http_ratio(srv.url, names[:8], args.ratio_repeats)
        steps.update()
    finally:
        srv.stop()
    result["ratio"] = gl_ratio(names[:8], 256, args.ratio_repeats)
    steps.update()
    steps.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    plot(result, args.out.with_suffix(".png"))
    keys = ("decode", "render256", "ratio", "ratio_http")
    print(json.dumps({k: result[k] for k in keys if k in result},
                     indent=1))  # fmt: skip
    print(markdown(result))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
