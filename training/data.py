"""Fetch the project's input data: released NBRDF zips and RGL measured ``.bsdf`` files.

Layout under a data directory (``default_data_dir()``)::

    nbrdf-pretrained/<database zip>      as released by Sztrajman et al. 2021 (MIT)
    rgl-measured/<name>_rgb.bsdf         RGL material database, Dupuy & Jakob 2018 (CC0)
    nbrdf/<database>/<name>.h5           extracted from the zips; database = merl|rgl|nielsen

Every file is pinned by its sha256 (``MANIFEST``). Downloads and copies stream to a temporary
file in the destination folder, are checked (size, hash), then renamed into place, so an
interrupted or corrupted transfer leaves nothing behind. Files already present with the right
hash are skipped, so ``fetch`` is idempotent.

No torch here: this module stays light for the command line.
"""

from __future__ import annotations

import hashlib
import http.client
import os
import re
import tempfile
import urllib.error
import urllib.parse
import urllib.request
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from training.formats.errors import atomic_write_bytes
from training.paths import default_data_dir

PRETRAINED_DIR = "nbrdf-pretrained"
RGL_DIR = "rgl-measured"
EXTRACT_DIR = "nbrdf"

MAX_BYTES = 64 * 1024 * 1024
"""largest file ``fetch`` accepts (download, copy, or total extracted from one zip)"""
MAX_MEMBER_BYTES = 16 * 1024 * 1024
"""largest single ``.h5`` member extracted from a zip (same bound as ``keras_h5.MAX_BYTES``)"""
TIMEOUT_S = 60.0
"""socket timeout of each HTTP request, seconds"""
CHUNK = 64 * 1024

# Released networks: public repository asztr/Neural-BRDF, folder data/.
# Override with the environment variable NBRDF_PRETRAINED_URL_TEMPLATE (``{name}`` = file name),
# or pass ``source`` to ``fetch`` to use a mirror laid out like the data directory.
NBRDF_URL_TEMPLATE = "https://github.com/asztr/Neural-BRDF/raw/main/data/{name}"

# RGL material database (https://rgl.epfl.ch/materials): this is the database's own download
# location for the measured ``<stem>_rgb.bsdf`` files (``{stem}`` = name without ``_rgb``).
# It can be overridden with the environment variable NBRDF_RGL_URL_TEMPLATE (same ``{stem}`` and
# ``{name}`` placeholders), or by passing ``source`` to ``fetch`` (a mirror directory or URL).
RGL_URL_TEMPLATE = (
    "https://rgl.s3.eu-central-1.amazonaws.com/media/materials/{stem}/{stem}_rgb.bsdf"
)


class DataError(RuntimeError):
    """A data file that could not be fetched or extracted; the message names file and problem."""

    def __init__(self, name: str, problem: str):
        self.name = name
        self.problem = problem
        super().__init__(f"{name}: {problem}")


@dataclass(frozen=True)
class DataFile:
    name: str
    """file name, e.g. ``merl_nbrdf.zip``"""
    folder: str
    """``nbrdf-pretrained`` or ``rgl-measured``"""
    sha256: str
    size: int
    """bytes"""
    database: str | None = None
    """for NBRDF zips: the library database its networks go to (merl | rgl | nielsen)"""

    @property
    def relpath(self) -> str:
        return f"{self.folder}/{self.name}"

    @property
    def url(self) -> str:
        """The public download location (environment overrides applied)."""
        if self.folder == PRETRAINED_DIR:
            template = os.environ.get("NBRDF_PRETRAINED_URL_TEMPLATE") or NBRDF_URL_TEMPLATE
            return template.format(name=self.name)
        template = os.environ.get("NBRDF_RGL_URL_TEMPLATE") or RGL_URL_TEMPLATE
        stem = self.name.removesuffix(".bsdf").removesuffix("_rgb")
        return template.format(stem=stem, name=self.name)


MANIFEST: tuple[DataFile, ...] = (
    DataFile(
        "merl_nbrdf.zip",
        PRETRAINED_DIR,
        "d1678c0cc5059f315d3d3284f36f3082787474106d72e3cae41fbad76d8f271a",
        461136,
        "merl",
    ),
    DataFile(
        "rgl-isotropic_nbrdf.zip",
        PRETRAINED_DIR,
        "401f588f08a66714ebd9d1355298f85e4d2f3782c9a87f370538dc8657cf5389",
        236195,
        "rgl",
    ),
    DataFile(
        "nielsen_nbrdf.zip",
        PRETRAINED_DIR,
        "fd034c57b2cbe0e976b088ea4bb7ccbdda3782dad90946243124e07316442166",
        36674,
        "nielsen",
    ),
    DataFile(
        "acrylic_felt_green_rgb.bsdf",
        RGL_DIR,
        "3429e2bdbe2045dca11582479fa251866ffe056b909b47e3fbf1c3c776fcb72b",
        658936,
    ),
    DataFile(
        "cc_ibiza_sunset_rgb.bsdf",
        RGL_DIR,
        "ce356ec33ac086aa19eb534dbfc21e08c793790c299e2cab660705d40c665f0a",
        658952,
    ),
    DataFile(
        "cc_iris_purple_gem_rgb.bsdf",
        RGL_DIR,
        "3e87004db0f7395365f93addb21042505e7531935645653b6fa0c7180b021500",
        658960,
    ),
    DataFile(
        "paper_white_rgb.bsdf",
        RGL_DIR,
        "9d641fbb56358275509b2b1053d1002313e2dabc7b3ec202eb5c5a6943f7b70e",
        658928,
    ),
    DataFile(
        "vch_golden_yellow_rgb.bsdf",
        RGL_DIR,
        "a250881145be70d7a7e628e6485fdace109ecbca1803621184e9bf98269d693f",
        658960,
    ),
)


@dataclass
class FetchReport:
    dest: Path
    fetched: list[str] = field(default_factory=list)
    """files downloaded or copied (relative paths)"""
    skipped: list[str] = field(default_factory=list)
    """files already present with the right hash"""
    extracted: dict[str, int] = field(default_factory=dict)
    """database -> number of ``.h5`` files written (unchanged ones are not rewritten)"""
    materials: dict[str, int] = field(default_factory=dict)
    """database -> number of ``.h5`` networks in its zip"""

    @property
    def n_materials(self) -> int:
        return sum(self.materials.values())

    def __str__(self) -> str:
        per_db = ", ".join(f"{n} {db}" for db, n in self.materials.items())
        return (
            f"{self.dest}: {len(self.fetched)} fetched, {len(self.skipped)} already present; "
            f"{self.n_materials} materials ({per_db}), {sum(self.extracted.values())} extracted"
        )


def sha256_file(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _is_url(source: str) -> bool:
    return urllib.parse.urlsplit(source).scheme in ("http", "https")


def fetch(
    dest: str | os.PathLike | None = None,
    source: str | os.PathLike | None = None,
    progress: bool = True,
    *,
    timeout: float = TIMEOUT_S,
    max_bytes: int = MAX_BYTES,
    files: tuple[DataFile, ...] = MANIFEST,
) -> FetchReport:
    """Fetch every file of ``files`` into ``dest`` (default ``default_data_dir()``), verify it,
    and extract the NBRDF zips to ``dest/nbrdf/<database>/<name>.h5``.

    ``source``: None = the public URLs; a local directory laid out like the data directory
    (``nbrdf-pretrained/``, ``rgl-measured/``); or an http(s) base URL laid out the same way;
    ``file://`` URLs are read as local directories. Raises ``DataError`` naming the file and the
    problem; completed, verified files stay, nothing partial does.
    """
    dest = Path(dest) if dest is not None else default_data_dir()
    report = FetchReport(dest=dest)
    src_dir: Path | None = None
    base_url: str | None = None
    if source is not None:
        source = os.fspath(source)
        if _is_url(source):
            base_url = source.rstrip("/") + "/"
        else:
            if source.startswith("file://"):
                source = urllib.request.url2pathname(urllib.parse.urlsplit(source).path)
            src_dir = Path(source).expanduser()
            if not src_dir.is_dir():
                raise DataError(str(src_dir), "source is not a directory (or an http(s) URL)")
    # folders this call creates, removed again (when empty) if it fails
    created = [
        d
        for d in (
            *(dest / EXTRACT_DIR / db for db in sorted({f.database for f in files if f.database})),
            dest / EXTRACT_DIR,
            *(dest / folder for folder in sorted({f.folder for f in files})),
            dest,
        )
        if not d.exists()
    ]
    try:
        _fetch_into(dest, files, report, src_dir, base_url, progress, timeout, max_bytes)
    except BaseException:
        for d in created:
            try:
                d.rmdir()
            except OSError:
                pass
        raise
    return report


def _fetch_into(
    dest: Path,
    files: tuple[DataFile, ...],
    report: FetchReport,
    src_dir: Path | None,
    base_url: str | None,
    progress: bool,
    timeout: float,
    max_bytes: int,
) -> None:
    opener = None
    for entry in files:
        target = dest / entry.folder / entry.name
        if target.is_file() and sha256_file(target) == entry.sha256:
            report.skipped.append(entry.relpath)
            continue
        if src_dir is not None:
            _copy_verified(src_dir / entry.folder / entry.name, target, entry, max_bytes)
        else:
            if base_url is not None:
                url = urllib.parse.urljoin(
                    base_url, f"{entry.folder}/{urllib.parse.quote(entry.name)}"
                )
            else:
                url = entry.url
            if opener is None:
                # a fresh opener per fetch so proxy settings are read from the environment now
                opener = urllib.request.build_opener()
            _download_verified(url, target, entry, max_bytes, timeout, progress, opener)
        report.fetched.append(entry.relpath)

    for entry in files:
        if entry.database is None:
            continue
        written, total = _extract_zip(
            dest / entry.folder / entry.name,
            dest / EXTRACT_DIR / entry.database,
            entry.sha256,
            max_bytes=max_bytes,
        )
        report.extracted[entry.database] = report.extracted.get(entry.database, 0) + written
        report.materials[entry.database] = report.materials.get(entry.database, 0) + total


# --- transfers ----------------------------------------------------------------------------------


def _tempfile_for(target: Path) -> tuple[int, Path]:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    return fd, Path(tmp)


def _finish(tmp: Path, target: Path, entry: DataFile, n: int, digest: str, where: str) -> None:
    """Check size and hash of the completed temp file, then rename it into place."""
    if n != entry.size:
        raise DataError(entry.relpath, f"{where} gave {n} bytes, expected {entry.size}")
    if digest != entry.sha256:
        raise DataError(
            entry.relpath,
            f"sha256 mismatch (corrupted content): {where} gave {digest}, expected {entry.sha256}",
        )
    os.replace(tmp, target)


def _copy_verified(src: Path, target: Path, entry: DataFile, max_bytes: int) -> None:
    if not src.is_file():
        raise DataError(entry.relpath, f"not found in the source directory (looked for {src})")
    size = src.stat().st_size
    if size > max_bytes:
        raise DataError(entry.relpath, f"{src} is {size} bytes, more than {max_bytes} allowed")
    fd, tmp = _tempfile_for(target)
    try:
        h, n = hashlib.sha256(), 0
        with os.fdopen(fd, "wb") as out, open(src, "rb") as f:
            while chunk := f.read(CHUNK):
                n += len(chunk)
                if n > max_bytes:
                    raise DataError(entry.relpath, f"{src} grew past {max_bytes} bytes")
                h.update(chunk)
                out.write(chunk)
            out.flush()
            os.fsync(out.fileno())
        _finish(tmp, target, entry, n, h.hexdigest(), str(src))
    except OSError as e:
        raise DataError(entry.relpath, f"cannot copy from {src} ({e.strerror or e})") from e
    finally:
        tmp.unlink(missing_ok=True)


def _download_verified(
    url: str,
    target: Path,
    entry: DataFile,
    max_bytes: int,
    timeout: float,
    progress: bool,
    opener: urllib.request.OpenerDirector,
) -> None:
    from tqdm import tqdm

    req = urllib.request.Request(url, headers={"User-Agent": "nbrdf-explorer data fetch"})
    fd, tmp = _tempfile_for(target)
    out = os.fdopen(fd, "wb")
    try:
        try:
            resp = opener.open(req, timeout=timeout)
        except urllib.error.HTTPError as e:
            e.close()
            raise DataError(
                entry.relpath, f"download from {url} failed: HTTP {e.code} {e.reason}"
            ) from e
        except (urllib.error.URLError, OSError, http.client.HTTPException) as e:
            reason = getattr(e, "reason", None) or e
            raise DataError(entry.relpath, f"cannot connect to {url} ({reason})") from e
        with resp, out:
            length = resp.headers.get("Content-Length")
            expected = None
            if length is not None:
                try:
                    expected = int(length)
                except ValueError:
                    expected = None
            if expected is not None and expected > max_bytes:
                raise DataError(
                    entry.relpath,
                    f"{url} announces {expected} bytes, more than {max_bytes} allowed",
                )
            h, n = hashlib.sha256(), 0
            with tqdm(
                total=expected or entry.size,
                unit="B",
                unit_scale=True,
                desc=entry.name,
                disable=not progress,
                leave=False,
            ) as bar:
                while True:
                    try:
                        chunk = resp.read(CHUNK)
                    except (OSError, http.client.HTTPException) as e:
                        raise DataError(
                            entry.relpath,
                            f"download interrupted after {n} bytes from {url} ({e!r})",
                        ) from e
                    if not chunk:
                        break
                    n += len(chunk)
                    if n > max_bytes:
                        raise DataError(
                            entry.relpath, f"download from {url} exceeds {max_bytes} bytes"
                        )
                    h.update(chunk)
                    out.write(chunk)
                    bar.update(len(chunk))
            if expected is not None and n != expected:
                raise DataError(
                    entry.relpath,
                    f"download interrupted: got {n} of {expected} bytes from {url} "
                    "(connection closed early)",
                )
            out.flush()
            os.fsync(out.fileno())
        _finish(tmp, target, entry, n, h.hexdigest(), url)
    except OSError as e:
        raise DataError(entry.relpath, f"cannot write {target} ({e.strerror or e})") from e
    finally:
        out.close()
        tmp.unlink(missing_ok=True)


# --- zip extraction -----------------------------------------------------------------------------

_UNSAFE = re.compile(r"^[/\\]|\\|^[A-Za-z]:|\x00")


def _member_h5_name(zip_label: str, member: str) -> str | None:
    """Material name of a zip member, None for members that are not extracted; DataError for a
    member name that could escape the destination (absolute, drive letter, backslash, ``..``)."""
    from training.library import validate_name

    parts = member.split("/")
    if _UNSAFE.search(member) or ".." in parts:
        raise DataError(zip_label, f"refusing unsafe member name {member!r} (path traversal)")
    if member.endswith("/") or parts[0] == "__MACOSX" or not member.endswith(".h5"):
        return None
    stem = parts[-1][: -len(".h5")]
    try:
        validate_name(stem)
    except ValueError as e:
        raise DataError(zip_label, f"refusing member {member!r}: {e}") from e
    return stem


def _extract_zip(
    zip_path: Path, out_dir: Path, sha256: str, *, max_bytes: int = MAX_BYTES
) -> tuple[int, int]:
    """Extract the ``.h5`` members of a verified zip to ``out_dir/<name>.h5``.

    Checks the zip's hash, every member name and size before writing anything; each file is
    written atomically and left alone if already identical. Returns (written, total).
    """
    label = str(zip_path)
    if not zip_path.is_file():
        raise DataError(label, "zip not found")
    digest = sha256_file(zip_path)
    if digest != sha256:
        raise DataError(label, f"sha256 mismatch: {digest}, expected {sha256}")
    contents: dict[str, bytes] = {}
    try:
        with zipfile.ZipFile(zip_path) as zf:
            infos = zf.infolist()
            selected = []
            for info in infos:
                stem = _member_h5_name(label, info.filename)
                if stem is not None:
                    if stem in {s for s, _ in selected}:
                        raise DataError(label, f"two members would extract to {stem}.h5")
                    selected.append((stem, info))
            total = sum(info.file_size for _, info in selected)
            if total > max_bytes:
                raise DataError(label, f"would extract {total} bytes, more than {max_bytes}")
            for stem, info in selected:
                if info.file_size > MAX_MEMBER_BYTES:
                    raise DataError(label, f"member {info.filename!r} is too large")
                with zf.open(info) as f:
                    data = f.read(MAX_MEMBER_BYTES + 1)
                if len(data) > MAX_MEMBER_BYTES:
                    raise DataError(label, f"member {info.filename!r} is too large")
                contents[stem] = data
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError) as e:
        raise DataError(label, f"not a readable zip ({e})") from e

    written = 0
    for stem, data in contents.items():
        target = out_dir / f"{stem}.h5"
        if target.is_file() and target.stat().st_size == len(data) and target.read_bytes() == data:
            continue
        atomic_write_bytes(target, data)
        written += 1
    return written, len(contents)
