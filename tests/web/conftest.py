"""Fixtures for the browser tests: a real ``nbrdf serve`` (uvicorn) subprocess on a free
loopback port over a data dir fetched from the shared data, and Debian's headless Chromium
(SwiftShader WebGL2) through Playwright. Every page fails its test on a console error or an
uncaught exception; screenshots go to ``test-artifacts/web/``."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHARED_DATA = Path(os.environ.get("NBRDF_SHARED_DATA", REPO.parent / "shared" / "data"))
ARTIFACTS = REPO / "test-artifacts" / "web"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
WIDE = {"width": 1280, "height": 800}
NARROW = {"width": 390, "height": 844}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def web_data_dir(tmp_path_factory) -> Path:
    """A data dir made by ``nbrdf data fetch --from <shared data>``."""
    if not (SHARED_DATA / "nbrdf-pretrained").is_dir():
        pytest.skip(f"shared data not found at {SHARED_DATA}")
    shared = SHARED_DATA
    out = tmp_path_factory.mktemp("web-data")
    nbrdf = Path(sys.executable).with_name("nbrdf")
    subprocess.run(
        [str(nbrdf), "data", "fetch", "--from", str(shared)],
        check=True, env={**os.environ, "NBRDF_DATA_DIR": str(out)}, capture_output=True,
    )  # fmt: skip
    return out


@pytest.fixture(scope="session")
def server(web_data_dir, tmp_path_factory) -> str:
    """Base URL of a real uvicorn serving the app and ``web/``."""
    import httpx

    port = _free_port()
    log_path = tmp_path_factory.mktemp("web-server") / "server.log"
    env = {
        **os.environ,
        "NBRDF_DATA_DIR": str(web_data_dir),
        "NBRDF_DB_PATH": str(log_path.with_name("saved.sqlite3")),
        "MESA_SHADER_CACHE_DIR": str(log_path.with_name("mesa")),
    }
    nbrdf = Path(sys.executable).with_name("nbrdf")
    with open(log_path, "ab") as log:
        proc = subprocess.Popen(
            [str(nbrdf), "serve", "--port", str(port), "--log-level", "warning"],
            cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT,
        )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    t0 = time.monotonic()
    while True:
        if proc.poll() is not None:
            pytest.fail(f"nbrdf serve exited {proc.returncode}: {log_path.read_text()}")
        try:
            if httpx.get(url + "/api/health", timeout=2).status_code == 200:
                break
        except httpx.HTTPError:
            pass
        if time.monotonic() - t0 > 60:
            proc.kill()
            pytest.fail(f"nbrdf serve not ready after 60 s: {log_path.read_text()}")
        time.sleep(0.1)
    yield url
    proc.terminate()
    try:
        proc.wait(15)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="session")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    if not Path(CHROMIUM).exists():
        pytest.skip(f"no Chromium at {CHROMIUM}")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Page:
    """A Playwright page that records console errors and page errors."""

    def __init__(self, browser, server: str, viewport: dict):
        self.server = server
        self.page = browser.new_page(viewport=viewport)
        self.page.set_default_timeout(60_000)  # the machine may be busy: SwiftShader is CPU
        self.errors: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))

    def open(self, path: str = "/", map_ready: bool = True) -> None:
        """Navigate (without waiting for ``load``: module scripts are long) until the app is up."""
        self.page.goto(self.server + path, wait_until="commit")
        self.page.wait_for_function("document.body && document.body.dataset.ready === '1'")
        if map_ready:
            self.page.wait_for_function("document.body.dataset.mapReady === '1'")

    def screenshot(self, name: str) -> Path:
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / f"{name}.png"
        self.page.screenshot(path=str(path), full_page=True)
        return path

    def page_errors_text(self) -> str:
        return self.page.evaluate("document.getElementById('errors').innerText")


@pytest.fixture
def open_page(browser, server):
    """Factory ``open_page(viewport=WIDE)``; fails the test on console errors."""
    pages: list[Page] = []

    def make(viewport: dict = WIDE) -> Page:
        p = Page(browser, server, viewport)
        pages.append(p)
        return p

    yield make
    for p in pages:
        errors = list(p.errors)
        p.page.close()
        assert not errors, f"console errors: {errors}"
