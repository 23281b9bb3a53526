"""A real uvicorn subprocess (``nbrdf serve``) on a free 127.0.0.1 port: end to end, kill -9
during saves, SIGTERM with requests in flight, one JSON log line per request."""

from __future__ import annotations

import json
import signal
import sqlite3
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

import httpx
import numpy as np

from training.formats import nbrdf_json


def test_end_to_end(live_server):
    srv = live_server()
    with httpx.Client(base_url=srv.url, timeout=30) as c:
        assert c.get("/api/health").json()["loaded"]["released_weights"] == 159
        assert c.get("/").status_code == 200
        assert "nbrdf_raw" in c.get("/glsl/nbrdf_mlp.glsl").text
        mats = c.get("/api/materials").json()["materials"]
        png = c.get(mats[0]["thumbnail_url"])
        assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
        doc = c.get("/api/materials/chrome/weights").json()
        assert c.post("/api/library", json={"name": "e2e", "weights": doc}).status_code == 201
        assert c.get("/api/materials/e2e").json()["saved"] is True
        nan = b'{"latent": [' + b", ".join([b"NaN"] * 32) + b"]}"
        r = c.post("/api/decode", content=nan, headers={"content-type": "application/json"})
        assert r.status_code == 422 and r.headers["content-type"] == "application/json"
        r = c.post(
            "/api/library", content=b"{" * 1_100_000, headers={"content-type": "application/json"}
        )
        assert r.status_code == 413
        head = c.head(mats[0]["thumbnail_url"])  # HEAD as GET, no body, over real HTTP
        assert head.status_code == 200 and head.content == b""
        assert head.headers["content-length"] == str(len(png.content))
        r = c.put("/api/library")
        assert r.status_code == 405 and r.headers["allow"] == "GET, HEAD, POST"
        assert c.post("/api/nope").json() == {"detail": "Not Found"}
    assert srv.stop() in (0, -signal.SIGTERM)  # uvicorn re-raises SIGTERM after shutting down
    assert '"event": "shutdown", "database": "closed"' in srv.logs()
    lines = [json.loads(x) for x in srv.logs().splitlines() if x.startswith('{"event": "request"')]
    assert {(x["path"], x["status"]) for x in lines} >= {
        ("/api/materials", 200),
        ("/api/decode", 422),
    }
    assert all(isinstance(x["ms"], float) and x["ms"] >= 0 for x in lines)


def test_kill_9_during_saves_keeps_the_library_intact(live_server, tmp_path):
    db = tmp_path / "kill9.sqlite3"
    srv = live_server(db_path=db)
    doc = httpx.get(srv.url + "/api/materials/nickel/weights").json()
    acked: list[str] = []
    stop = threading.Event()

    def saver(k: int) -> None:
        with httpx.Client(base_url=srv.url, timeout=10) as c:
            for i in range(10_000):
                if stop.is_set():
                    return
                name = f"m{k}-{i:05d}"
                try:
                    r = c.post("/api/library", json={"name": name, "weights": doc})
                except httpx.HTTPError:
                    return
                if r.status_code == 201:
                    acked.append(name)

    threads = [threading.Thread(target=saver, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    t0 = time.monotonic()
    while len(acked) < 20 and time.monotonic() - t0 < 30:
        time.sleep(0.01)
    srv.proc.send_signal(signal.SIGKILL)  # mid-save: 4 clients are posting
    srv.proc.wait(10)
    stop.set()
    for t in threads:
        t.join(10)
    assert len(acked) >= 20
    assert sqlite3.connect(db).execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    srv2 = live_server(db_path=db)
    with httpx.Client(base_url=srv2.url, timeout=30) as c:
        names = {m["name"] for m in c.get("/api/library").json()["materials"]}
        assert set(acked) <= names  # every acknowledged save survived
        assert len(names - set(acked)) <= 4  # at most the saves in flight when killed
        ref = nbrdf_json.from_document(doc).flat()
        for name in acked[:: max(1, len(acked) // 10)]:
            got = nbrdf_json.from_document(c.get(f"/api/materials/{name}/weights").json())
            np.testing.assert_array_equal(got.flat(), ref)
        assert c.post("/api/library", json={"name": "after", "weights": doc}).status_code == 201


def test_sigterm_finishes_in_flight_requests_and_closes_the_db(live_server, tmp_path):
    db = tmp_path / "term.sqlite3"
    srv = live_server(db_path=db, NBRDF_RENDER_CACHE="false")
    doc = httpx.get(srv.url + "/api/materials/nickel/weights").json()
    httpx.post(srv.url + "/api/library", json={"name": "kept", "weights": doc})

    def render(theta: int) -> int:
        q = f"/api/render?material=chrome&size=1024&light_theta={theta}"
        return httpx.get(srv.url + q, timeout=120).status_code

    with ThreadPoolExecutor(4) as pool:
        futures = [pool.submit(render, t) for t in (10, 20, 30, 40)]
        # renders are serialised on the GL thread: once the first is answered the other three
        # have arrived and are queued or running
        done, pending = wait(futures, return_when=FIRST_COMPLETED)
        srv.proc.send_signal(signal.SIGTERM)
        assert len(pending) >= 2
        codes = [f.result() for f in futures]
    assert codes == [200, 200, 200, 200]
    assert srv.proc.wait(30) in (0, -signal.SIGTERM)
    assert '"event": "shutdown", "database": "closed"' in srv.logs()
    wal = db.with_name(db.name + "-wal")
    assert not wal.exists() or wal.stat().st_size == 0  # checkpointed and closed cleanly
    con = sqlite3.connect(db)
    assert con.execute("SELECT name FROM saved_materials").fetchall() == [("kept",)]
