"""``training.data.fetch``: local copy, a real local HTTP server, interrupted and corrupted
transfers, and refusal of unsafe zip members. No mocks."""

from __future__ import annotations

import functools
import hashlib
import re
import shutil
import threading
import zipfile
from contextlib import contextmanager
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from tests.support import REPO
from training import data
from training.data import MANIFEST, DataError, default_data_dir, fetch
from training.library import Library

SHARED = REPO.parent / "shared" / "data"


@pytest.fixture(scope="module")
def shared() -> Path:
    if not all((SHARED / f.folder / f.name).is_file() for f in MANIFEST):
        pytest.skip(f"local copy of the input data not found under {SHARED}")
    return SHARED


@pytest.fixture
def src(shared: Path, tmp_path: Path) -> Path:
    """A writable copy of the shared data (in pytest's tmp dir, never in the repo)."""
    out = tmp_path / "src"
    for f in MANIFEST:
        (out / f.folder).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shared / f.folder / f.name, out / f.folder / f.name)
    return out


@pytest.fixture(autouse=True)
def _no_proxy_for_localhost(monkeypatch):
    monkeypatch.setenv("no_proxy", "127.0.0.1,localhost")
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")


def files_in(folder: Path) -> list[str]:
    if not folder.exists():
        return []
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def flip_byte(path: Path, pos: int = 1000) -> None:
    b = bytearray(path.read_bytes())
    b[pos] ^= 0xFF
    path.write_bytes(bytes(b))


class QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


class TruncatingHandler(QuietHandler):
    """Announces the full Content-Length, sends half of the body, then closes the connection."""

    truncate: frozenset[str] | None = None  # file names to cut short; None = every file

    def do_GET(self) -> None:
        path = Path(self.translate_path(self.path))
        if path.is_file() and (self.truncate is None or path.name in self.truncate):
            body = path.read_bytes()
            self.send_response(200)
            self.send_header("Content-Type", "application/octet-stream")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body[: len(body) // 2])
            self.wfile.flush()
            self.close_connection = True
            return
        super().do_GET()


@contextmanager
def serve(directory: Path, handler=QuietHandler, truncate=None):
    cls = type("Handler", (handler,), {"truncate": truncate})
    srv = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(cls, directory=str(directory)))
    thread = threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{srv.server_address[1]}/"
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(timeout=5)


def check_complete(dest: Path, report) -> None:
    assert report.materials == {"merl": 100, "rgl": 51, "nielsen": 8}
    assert report.n_materials == 159
    for f in MANIFEST:
        assert data.sha256_file(dest / f.folder / f.name) == f.sha256
    lib = Library(dest)
    assert len(lib) == 159
    assert lib.counts() == {"merl": 100, "nielsen": 8, "rgl": 51}
    assert not [p for p in files_in(dest) if p.endswith((".part", ".tmp"))]


# --- manifest -----------------------------------------------------------------------------------


def test_manifest_matches_shared_readme(shared: Path):
    readme = (shared / "README.md").read_text()
    table = dict(
        re.findall(r"\|\s*([\w.-]+\.(?:zip|bsdf))\s*\|(?:[^|\n]*\|)?\s*([0-9a-f]{64})", readme)
    )
    assert {f.name: f.sha256 for f in MANIFEST} == table
    assert [f.database for f in MANIFEST if f.database] == ["merl", "rgl", "nielsen"]


def test_public_urls(monkeypatch):
    monkeypatch.delenv("NBRDF_RGL_URL_TEMPLATE", raising=False)
    monkeypatch.delenv("NBRDF_PRETRAINED_URL_TEMPLATE", raising=False)
    by_name = {f.name: f for f in MANIFEST}
    assert (
        by_name["merl_nbrdf.zip"].url
        == "https://github.com/asztr/Neural-BRDF/raw/main/data/merl_nbrdf.zip"
    )
    assert by_name["paper_white_rgb.bsdf"].url == (
        "https://rgl.s3.eu-central-1.amazonaws.com/media/materials/paper_white/paper_white_rgb.bsdf"
    )
    monkeypatch.setenv("NBRDF_RGL_URL_TEMPLATE", "https://mirror.example/{stem}/{name}")
    assert by_name["paper_white_rgb.bsdf"].url == (
        "https://mirror.example/paper_white/paper_white_rgb.bsdf"
    )


def test_default_data_dir(monkeypatch, tmp_path: Path):
    monkeypatch.setenv("NBRDF_DATA_DIR", str(tmp_path / "elsewhere"))
    assert default_data_dir() == tmp_path / "elsewhere"
    monkeypatch.delenv("NBRDF_DATA_DIR")
    assert default_data_dir() == REPO / "data"


# --- local source -------------------------------------------------------------------------------


def test_fetch_local_then_idempotent(shared: Path, tmp_path: Path):
    dest = tmp_path / "dest"
    report = fetch(dest, shared, progress=False)
    assert len(report.fetched) == 8 and report.skipped == []
    assert sum(report.extracted.values()) == 159
    check_complete(dest, report)

    before = {p: (dest / p).stat().st_mtime_ns for p in files_in(dest)}
    again = fetch(dest, str(shared), progress=False)
    assert again.fetched == [] and len(again.skipped) == 8
    assert sum(again.extracted.values()) == 0
    check_complete(dest, again)
    assert {p: (dest / p).stat().st_mtime_ns for p in files_in(dest)} == before


def test_fetch_replaces_a_wrong_existing_file(shared: Path, tmp_path: Path):
    dest = tmp_path / "dest"
    (dest / "rgl-measured").mkdir(parents=True)
    (dest / "rgl-measured" / "paper_white_rgb.bsdf").write_bytes(b"not the real file")
    report = fetch(dest, shared, progress=False)
    assert "rgl-measured/paper_white_rgb.bsdf" in report.fetched
    check_complete(dest, report)


def test_corrupted_local_file_is_refused(src: Path, tmp_path: Path):
    flip_byte(src / "nbrdf-pretrained" / "merl_nbrdf.zip")
    dest = tmp_path / "dest"
    with pytest.raises(DataError, match=r"merl_nbrdf\.zip: sha256 mismatch \(corrupted content\)"):
        fetch(dest, src, progress=False)
    assert files_in(dest) == []
    assert not dest.exists()


def test_missing_local_file(src: Path, tmp_path: Path):
    (src / "nbrdf-pretrained" / "nielsen_nbrdf.zip").unlink()
    dest = tmp_path / "dest"
    with pytest.raises(DataError, match=r"nielsen_nbrdf\.zip: not found in the source directory"):
        fetch(dest, src, progress=False)
    assert "nbrdf-pretrained/nielsen_nbrdf.zip" not in files_in(dest)
    assert not [p for p in files_in(dest) if p.endswith(".part")]


def test_source_that_is_not_a_directory(tmp_path: Path):
    with pytest.raises(DataError, match="not a directory"):
        fetch(tmp_path / "dest", tmp_path / "nowhere", progress=False)
    assert not (tmp_path / "dest").exists()


def test_size_guard(shared: Path, tmp_path: Path):
    dest = tmp_path / "dest"
    with pytest.raises(DataError, match=r"merl_nbrdf\.zip: .* more than 1000 allowed"):
        fetch(dest, shared, progress=False, max_bytes=1000)
    assert files_in(dest) == []


# --- HTTP source (a real server on 127.0.0.1) -----------------------------------------------------


def test_fetch_http(src: Path, tmp_path: Path):
    dest = tmp_path / "dest"
    with serve(src) as url:
        report = fetch(dest, url, progress=True)
        assert len(report.fetched) == 8
        check_complete(dest, report)
        again = fetch(dest, url.rstrip("/"), progress=False)
    assert again.fetched == [] and len(again.skipped) == 8


def test_http_interrupted_download_leaves_nothing(src: Path, tmp_path: Path):
    dest = tmp_path / "dest"
    with serve(src, TruncatingHandler) as url:
        with pytest.raises(DataError) as info:
            fetch(dest, url, progress=False)
    msg = str(info.value)
    assert msg.startswith("nbrdf-pretrained/merl_nbrdf.zip: download interrupted")
    assert f"of {MANIFEST[0].size} bytes" in msg
    assert files_in(dest) == []
    assert not dest.exists()


def test_http_interrupted_later_file_keeps_only_whole_files(src: Path, tmp_path: Path):
    dest = tmp_path / "dest"
    cut = "paper_white_rgb.bsdf"
    with serve(src, TruncatingHandler, truncate=frozenset({cut})) as url:
        with pytest.raises(DataError, match=rf"{cut}: download interrupted: got \d+ of \d+"):
            fetch(dest, url, progress=False)
    names = [f.name for f in MANIFEST]
    done = names[: names.index(cut)]
    assert files_in(dest) == sorted(f"{f.folder}/{f.name}" for f in MANIFEST if f.name in done)
    for f in MANIFEST:
        if f.name in done:
            assert data.sha256_file(dest / f.folder / f.name) == f.sha256
    # the next fetch completes the rest
    with serve(src) as url:
        report = fetch(dest, url, progress=False)
    assert report.fetched == [f"rgl-measured/{n}" for n in names[names.index(cut) :]]
    check_complete(dest, report)


def test_http_corrupted_file_is_refused(src: Path, tmp_path: Path):
    flip_byte(src / "rgl-measured" / "acrylic_felt_green_rgb.bsdf", pos=123456)
    dest = tmp_path / "dest"
    with serve(src) as url:
        with pytest.raises(
            DataError, match=r"acrylic_felt_green_rgb\.bsdf: sha256 mismatch \(corrupted content\)"
        ):
            fetch(dest, url, progress=False)
    assert "rgl-measured/acrylic_felt_green_rgb.bsdf" not in files_in(dest)
    assert not [p for p in files_in(dest) if p.endswith(".part")]
    assert not (dest / "nbrdf").exists()  # nothing extracted before every file is verified


def test_http_missing_file(tmp_path: Path):
    (tmp_path / "empty").mkdir()
    dest = tmp_path / "dest"
    with serve(tmp_path / "empty") as url:
        with pytest.raises(DataError, match=r"merl_nbrdf\.zip: download from .* HTTP 404"):
            fetch(dest, url, progress=False)
    assert not dest.exists()


def test_http_connection_refused(tmp_path: Path):
    with serve(tmp_path) as url:
        pass  # server gone: the port is closed
    with pytest.raises(DataError, match=r"merl_nbrdf\.zip: cannot connect"):
        fetch(tmp_path / "dest", url, progress=False, timeout=5)
    assert not (tmp_path / "dest").exists()


# --- zip extraction -----------------------------------------------------------------------------


def make_zip(path: Path, members: dict[str, bytes]) -> str:
    with zipfile.ZipFile(path, "w") as zf:
        for name, content in members.items():
            zf.writestr(zipfile.ZipInfo(name), content)
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize(
    "bad",
    [
        "../evil.h5",
        "merl_nbrdf/../../evil.h5",
        "/tmp/evil.h5",
        "..\\evil.h5",
        "C:/evil.h5",
        "merl_nbrdf/../evil.json",
        "merl_nbrdf/.evil.h5",
    ],
)
def test_extract_refuses_unsafe_member_names(tmp_path: Path, bad: str):
    zpath = tmp_path / "evil.zip"
    sha = make_zip(zpath, {"merl_nbrdf/good.h5": b"good", bad: b"evil"})
    out = tmp_path / "a" / "b" / "out"
    with pytest.raises(DataError, match="refusing"):
        data._extract_zip(zpath, out, sha)
    assert not out.exists()
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == ["evil.zip"]


def test_extract_only_h5_and_checks_hash(tmp_path: Path):
    zpath = tmp_path / "ok.zip"
    sha = make_zip(
        zpath,
        {"db/": b"", "db/a.h5": b"A", "db/a.json": b"{}", "db/npy/a_b1.npy": b"x", "db/b.h5": b"B"},
    )
    with pytest.raises(DataError, match="sha256 mismatch"):
        data._extract_zip(zpath, tmp_path / "out", "0" * 64)
    assert not (tmp_path / "out").exists()
    assert data._extract_zip(zpath, tmp_path / "out", sha) == (2, 2)
    assert files_in(tmp_path / "out") == ["a.h5", "b.h5"]
    assert (tmp_path / "out" / "a.h5").read_bytes() == b"A"
    assert data._extract_zip(zpath, tmp_path / "out", sha) == (0, 2)  # unchanged: not rewritten


def test_extract_refuses_colliding_members(tmp_path: Path):
    zpath = tmp_path / "dup.zip"
    sha = make_zip(zpath, {"x/a.h5": b"1", "y/a.h5": b"2"})
    with pytest.raises(DataError, match="two members"):
        data._extract_zip(zpath, tmp_path / "out", sha)
    assert not (tmp_path / "out").exists()
