"""A new user's first run, end to end (``make smoke``; part of ``make test``).

1. a fresh ``git clone`` of this repository into a temporary folder;
2. ``make run`` there in the background (installs everything into the clone's own .venv and
   starts the app; no data is fetched, so the app runs from the shipped bundle alone);
3. waits for ``/api/health``, fetches ``/api/materials`` and a render, and checks the PNG shows
   a lit sphere;
4. opens the page in headless Chromium at ``/?material=NAME`` and checks that the WebGL2
   sphere appears (non-black pixels inside the disc, black corners) with no console errors;
5. stops the server by its process group and checks that it exits.

Environment: ``SMOKE_KEEP=1`` keeps the temporary folder; ``SMOKE_TIMEOUT`` seconds for the
install and start (default 1500). Exit status 0 on success; the reason on stderr otherwise.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url: str, timeout: float = 30) -> bytes:
    with urllib.request.urlopen(url, timeout=timeout) as r:
        if r.status != 200:
            raise RuntimeError(f"{url}: HTTP {r.status}")
        return r.read()


def fail(msg: str, log: Path | None = None) -> None:
    print(f"smoke: FAILED: {msg}", file=sys.stderr)
    if log and log.exists():
        print("--- last lines of the make run log ---", file=sys.stderr)
        print("\n".join(log.read_text(errors="replace").splitlines()[-40:]), file=sys.stderr)
    sys.exit(1)


def check_png_sphere(png: bytes) -> None:
    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    h, w, _ = img.shape
    if img[h // 2, int(w * 0.7)].max() < 10:  # lit side (light towards +x)
        raise RuntimeError("server render: the lit side of the sphere is black")
    if img[0, 0].max() > 0 or img[-1, -1].max() > 0:
        raise RuntimeError("server render: corners are not black")


def check_page(url: str) -> None:
    from playwright.sync_api import sync_playwright

    args = [
        "--no-sandbox",
        "--disable-background-networking",
        "--disable-component-update",
        "--no-first-run",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
    ]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=args)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url, wait_until="commit")
        page.wait_for_selector("#sphere", timeout=60_000)
        stats = page.wait_for_function(
            """() => {
                const c = document.querySelector('#sphere');
                if (!c || !c.width) return null;
                const t = document.createElement('canvas');
                t.width = c.width; t.height = c.height;
                const g = t.getContext('2d');
                g.drawImage(c, 0, 0);
                const d = g.getImageData(0, 0, c.width, c.height).data;
                const at = (x, y) => {
                    const i = 4 * (y * c.width + x);
                    return d[i] + d[i + 1] + d[i + 2];
                };
                const lit = at(Math.floor(c.width * 0.7), Math.floor(c.height / 2));
                const corner = at(0, 0) + at(c.width - 1, c.height - 1);
                return lit > 30 ? {lit, corner} : null;
            }""",
            timeout=90_000,
            polling=500,
        ).json_value()
        browser.close()
    if stats["corner"] > 0:
        raise RuntimeError(f"page: sphere corners are not black ({stats})")
    if errors:
        raise RuntimeError(f"page: console errors {errors[:5]}")


def main() -> int:
    timeout = float(os.environ.get("SMOKE_TIMEOUT", "1500"))
    tmp = Path(tempfile.mkdtemp(prefix="nbrdf-smoke-"))
    clone = tmp / "nbrdf-explorer"
    log = tmp / "make-run.log"
    proc = None
    try:
        subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
        port = free_port()
        env = {k: v for k, v in os.environ.items() if not k.startswith(("NBRDF_", "VIRTUAL_ENV"))}
        print(f"smoke: make run in {clone} on port {port}", flush=True)
        with open(log, "w") as out:
            proc = subprocess.Popen(
                ["make", "run", f"PORT={port}"],
                cwd=clone,
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        base = f"http://127.0.0.1:{port}"
        t0 = time.monotonic()
        while True:
            if proc.poll() is not None:
                fail(f"make run exited with status {proc.returncode} before serving", log)
            try:
                health = json.loads(get(f"{base}/api/health", timeout=5))
                break
            except OSError:
                if time.monotonic() - t0 > timeout:
                    fail(f"no /api/health after {timeout:.0f} s", log)
                time.sleep(2)
        print(f"smoke: up after {time.monotonic() - t0:.0f} s: {health['loaded']}", flush=True)
        materials = json.loads(get(f"{base}/api/materials"))["materials"]
        if not materials:
            fail("/api/materials is empty")
        name = materials[0]["name"]
        check_png_sphere(get(f"{base}/api/render?material={name}&size=64"))
        check_page(f"{base}/?material={name}")
        print(f"smoke: {len(materials)} materials, render and page of {name} OK", flush=True)
    except (RuntimeError, OSError, subprocess.CalledProcessError) as e:
        fail(str(e), log)
    finally:
        if proc is not None and proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                fail("server did not stop within 30 s of SIGTERM")
        if not os.environ.get("SMOKE_KEEP"):
            shutil.rmtree(tmp, ignore_errors=True)
    print("smoke: passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
