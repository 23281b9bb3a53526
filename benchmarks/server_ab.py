"""Interleaved A/B of server settings on the warm 256 px render (a benchmark, not a test).

Starts one real uvicorn per setting (``benchmarks.server_load.Server``, render cache off),
warms each
with the same 16 library materials (two renders each: the second bakes), then alternates short
lean-client loads (8 clients) between them, reversing the order every round, so both see the
same moments of this shared machine. Per round: p50 / p99, requests per second and the server
process's CPU (user + system, /proc) per request. Writes ``benchmarks/results/server_ab.json``.

    flock /tmp/nbrdf-heavy.lock .venv/bin/python benchmarks/server_ab.py \\
        "NBRDF_GL_THREADS=2" "NBRDF_GL_THREADS=0" --rounds 8 --seconds 5
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import httpx

from benchmarks.server_load import Server, run_load

RESULTS = Path(__file__).resolve().parent / "results"


def _cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _setting(text: str) -> dict[str, str]:
    env = dict(kv.split("=", 1) for kv in text.split(",") if kv)
    if not all(k.startswith(("NBRDF_", "LP_", "MESA_")) for k in env):
        raise SystemExit(f"settings are NBRDF_*, LP_* or MESA_* variables: {text!r}")
    return env


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("settings", nargs="+", help="VAR=VALUE[,VAR=VALUE] per server")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=5.0, help="load per server per round")
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--out", type=Path, default=RESULTS / "server_ab.json")
    args = ap.parse_args(argv)
    settings = [_setting(s) for s in args.settings]
    out: dict = {
        "command": "python benchmarks/server_ab.py " + " ".join(argv or sys.argv[1:]),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "load_average_at_start": [round(x, 2) for x in os.getloadavg()],
        "cpus": os.cpu_count(),
    }
    servers = [Server(NBRDF_RENDER_CACHE="false", **env) for env in settings]
    try:
        names = [m["name"] for m in httpx.get(servers[0].url + "/api/materials").json()[
            "materials"]][:16]  # fmt: skip
        for srv in servers:
            for name in names:
                for _ in range(2):
                    httpx.get(srv.url + f"/api/render?material={name}&size=256", timeout=120)

        def render(r):
            q = f"material={r.choice(names)}&size=256&light_theta={r.uniform(0, 80):.2f}"
            return "render", "GET", f"/api/render?{q}", None

        rounds: list[list[dict]] = [[] for _ in servers]
        for k in range(args.rounds):
            order = range(len(servers)) if k % 2 == 0 else reversed(range(len(servers)))
            for i in order:
                cpu0 = _cpu_s(servers[i].proc.pid)
                res = run_load("lean", servers[i].url, render, args.clients, args.seconds)
                r = res["render"]
                cpu = (_cpu_s(servers[i].proc.pid) - cpu0) * 1000 / max(r["requests"], 1)
                rounds[i].append({**r, "server_cpu_ms_per_request": round(cpu, 3)})
                line = f"p50 {r['p50_ms']} ms, {r['throughput_rps']} req/s, {cpu:.2f} ms CPU/req"
                print(f"round {k} {args.settings[i]}: {line}", flush=True)
    finally:
        for srv in servers:
            srv.stop()
    out["load_average_at_end"] = [round(x, 2) for x in os.getloadavg()]
    out["results"] = []
    p50s = [[r["p50_ms"] for r in rs] for rs in rounds]
    for i, rs in enumerate(rounds):
        lower = sum(p50s[i][k] == min(p[k] for p in p50s) for k in range(args.rounds))
        out["results"].append({
            "setting": args.settings[i],
            "p50_ms_median": statistics.median(p50s[i]),
            "p99_ms_median": statistics.median(r["p99_ms"] for r in rs),
            "rps_median": statistics.median(r["throughput_rps"] for r in rs),
            "server_cpu_ms_per_request_median": statistics.median(
                r["server_cpu_ms_per_request"] for r in rs),
            "errors": sum(r["errors"] for r in rs),
            "rounds_with_the_lowest_p50": lower,
            "rounds": rs,
        })  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    for r in out["results"]:
        print({k: v for k, v in r.items() if k != "rounds"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
