"""Helpers shared by the test folders (import as ``tests.support``): the fetched data folder and
a real ``nbrdf serve`` (uvicorn) subprocess on a free loopback port."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def data_dir_or_skip() -> Path:
    """The fetched data folder (``$NBRDF_DATA_DIR`` or ``./data``); skips the test when absent."""
    d = Path(os.environ.get("NBRDF_DATA_DIR", REPO / "data"))
    if not (d / "nbrdf" / "merl").is_dir():
        pytest.skip(f"fetched data not found at {d} (run `make data`)")
    return d


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LiveServer:
    """A real ``nbrdf serve`` (uvicorn) subprocess on a free loopback port."""

    def __init__(self, db_path: Path, log_path: Path, **env: str):
        import subprocess
        import sys

        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.db_path = db_path
        self.log_path = log_path
        full_env = {
            **os.environ,
            "NBRDF_DATA_DIR": str(data_dir_or_skip()),
            "NBRDF_DB_PATH": str(db_path),
            **env,
        }
        self.log = open(log_path, "ab")  # noqa: SIM115 - closed in stop()
        nbrdf = Path(sys.executable).with_name("nbrdf")
        self.proc = subprocess.Popen(
            [str(nbrdf), "serve", "--port", str(self.port)],
            cwd=REPO, env=full_env, stdout=self.log, stderr=subprocess.STDOUT,
        )  # fmt: skip
        self.wait_ready()

    def wait_ready(self, timeout: float = 60.0) -> None:
        import time

        import httpx

        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if self.proc.poll() is not None:  # pragma: no cover - a broken start
                raise RuntimeError(f"server exited with {self.proc.returncode}: {self.logs()}")
            try:
                if httpx.get(self.url + "/api/health", timeout=2).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"server not ready after {timeout} s: {self.logs()}")

    def logs(self) -> str:
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text(errors="replace")

    def stop(self, sig=None, timeout: float = 20.0) -> int:
        import signal

        if self.proc.poll() is None:
            self.proc.send_signal(sig or signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except Exception:
                self.proc.kill()
                self.proc.wait(5)
        self.log.close()
        return self.proc.returncode
