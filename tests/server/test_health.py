from __future__ import annotations

from training import glsl


def test_health_reports_what_is_loaded(client):
    r = client.get("/api/health")
    assert r.status_code == 200
    body = r.json()
    assert body["status"] == "ok"
    assert body["versions"]["fastapi"]
    loaded = body["loaded"]
    assert loaded["source"] in ("data", "bundle")
    assert loaded["released_weights"] == 159
    assert loaded["gl_renderer"]  # a real EGL context
    assert isinstance(loaded["gl_rasterizer_threads"], str)  # LP_NUM_THREADS, or "Mesa default"
    assert loaded["bundle"] is (loaded["bundle_error"] is None)


def test_static_assets(client):
    r = client.get("/glsl/nbrdf_mlp.glsl")
    assert r.status_code == 200
    assert "nbrdf_fr" in r.text
    assert not any(line.startswith("#version") for line in r.text.splitlines())
    for name, fn in [
        ("sphere_frame.glsl", "sphere_frame"),
        ("ggx.glsl", "ggx_fr"),
        ("sky.glsl", "environment"),
    ]:
        r = client.get(f"/glsl/{name}")
        assert r.status_code == 200
        assert r.text == glsl.shared_source(name)
        assert fn in r.text
        assert not any(line.startswith("#version") for line in r.text.splitlines())
    assert client.get("/glsl/nope.glsl").status_code == 404
    r = client.get("/golden/golden_vectors.json")
    assert r.status_code == 200
    assert len(r.json()["cases"]) == 300
    r = client.get("/")
    assert r.status_code == 200
    assert "text/html" in r.headers["content-type"]
    assert client.get("/docs").status_code == 200
    assert "/api/decode" in client.get("/openapi.json").json()["paths"]


def test_unknown_route_is_json_404(client):
    r = client.get("/api/no-such-thing")
    assert r.status_code == 404
    assert r.json() == {"detail": "Not Found"}


def test_request_body_over_limit_is_413(client):
    r = client.post(
        "/api/decode", content=b"[" + b"0," * 600_000 + b"0]",
        headers={"content-type": "application/json"},
    )  # fmt: skip
    assert r.status_code == 413
    assert "larger than 1000000 bytes" in r.json()["detail"]


def test_chunked_body_over_limit_is_413(client):
    def chunks():
        yield b'{"latent": ['
        for _ in range(300):
            yield b"0," * 2000
        yield b"0]}"

    r = client.post("/api/decode", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413
    assert "larger than" in r.json()["detail"]


def test_torch_threads_are_limited_while_the_app_runs(settings, tmp_path):
    """Settings.torch_threads: torch uses 1 thread in the threads that serve requests while an
    app runs, and its previous count comes back at shutdown."""
    import threading

    import torch
    from fastapi.testclient import TestClient

    from server.main import create_app

    def torch_threads() -> int:
        # torch's count is per OpenMP thread, read at a thread's first use: ask a new thread
        out = []
        t = threading.Thread(target=lambda: out.append(torch.get_num_threads()))
        t.start()
        t.join()
        return out[0]

    orig = torch_threads()
    own = settings.model_copy(
        update={"gl": False, "torch_threads": 1, "db_path": tmp_path / "saved.sqlite3"}
    )
    torch.set_num_threads(2)
    try:
        with TestClient(create_app(own)):
            assert torch_threads() == 1
        assert torch_threads() == 2
    finally:
        torch.set_num_threads(orig)
