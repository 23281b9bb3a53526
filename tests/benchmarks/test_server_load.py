"""The lean load generator of ``nbrdf bench-server`` (``benchmarks.server_load.load_lean``)
against a real uvicorn, and against raw sockets that answer chunked or not at all."""

from __future__ import annotations

import socket
import threading
import time

from benchmarks.server_load import load_lean, run_load


def test_lean_load_against_a_live_server(live_server):
    srv = live_server()

    def make(r):
        if r.random() < 0.5:
            return "GET /api/health", "GET", "/api/health", None
        return "POST /api/render", "POST", "/api/render", {"material": "chrome", "size": 16}

    t0 = time.monotonic()
    out = run_load("lean", srv.url, make, 2, 2.0)
    assert time.monotonic() - t0 < 30
    assert set(out) == {"GET /api/health", "POST /api/render", "all"}
    for key in ("GET /api/health", "POST /api/render"):
        assert out[key]["requests"] > 0 and out[key]["errors"] == 0
        assert 0 < out[key]["p50_ms"] <= out[key]["p99_ms"] <= out[key]["max_ms"]
    a = out["all"]
    assert a["requests"] == out["GET /api/health"]["requests"] + out["POST /api/render"]["requests"]
    assert a["errors"] == 0 and a["clients"] == 2 and a["client"] == "lean"
    assert a["client_cpu_ms_per_request"] > 0 and "first_error" not in a


def test_lean_load_counts_a_404_as_an_error(live_server):
    srv = live_server()
    out = load_lean(srv.url, lambda r: ("missing", "GET", "/api/no-such-route", None), 2, 0.5)
    assert out["missing"]["requests"] > 0
    assert out["missing"]["errors"] == out["missing"]["requests"]
    assert "status 404" in out["all"]["first_error"]
    out = load_lean(srv.url, lambda r: ("health", "GET", "/api/health", None), 1, 10, 5)
    assert out["health"]["requests"] == 5 and out["health"]["errors"] == 0  # max_requests


def _raw_server(answer: bytes | None) -> tuple[str, threading.Event]:
    """A loopback socket that reads a request and sends ``answer`` (None: never answers)."""
    ls = socket.socket()
    ls.bind(("127.0.0.1", 0))
    ls.listen(8)
    ls.settimeout(0.2)
    done = threading.Event()

    def serve(c: socket.socket) -> None:
        with c:
            c.settimeout(0.2)
            while not done.is_set():
                try:
                    if not c.recv(65536):
                        return
                except TimeoutError:
                    continue
                except OSError:
                    return
                if answer is not None:
                    c.sendall(answer)

    def accept() -> None:
        with ls:
            while not done.is_set():
                try:
                    c, _ = ls.accept()
                except TimeoutError:
                    continue
                threading.Thread(target=serve, args=(c,), daemon=True).start()

    threading.Thread(target=accept, daemon=True).start()
    return f"http://127.0.0.1:{ls.getsockname()[1]}", done


def test_lean_load_rejects_chunked_and_missing_length():
    for answer, why in (
        (b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n2\r\nok\r\n0\r\n\r\n", "chunked"),
        (b"HTTP/1.1 200 OK\r\nContent-Type: text/plain\r\n\r\nok", "without Content-Length"),
    ):
        url, done = _raw_server(answer)
        try:
            out = load_lean(url, lambda r: ("x", "GET", "/", None), 1, 10, 3)
        finally:
            done.set()
        assert out["x"]["requests"] == 3 and out["x"]["errors"] == 3
        assert why in out["all"]["first_error"]


def test_lean_load_times_out_instead_of_hanging():
    url, done = _raw_server(None)
    t0 = time.monotonic()
    try:
        out = load_lean(url, lambda r: ("x", "GET", "/", None), 2, 0.1, timeout=0.5)
    finally:
        done.set()
    assert time.monotonic() - t0 < 5
    assert out["x"]["requests"] == 2 and out["x"]["errors"] == 2
    assert "TimeoutError" in out["all"]["first_error"]
