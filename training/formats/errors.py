"""Errors and atomic writes shared by every reader and writer."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

MIN_FREE_BYTES = 1 << 20
"""``check_writable`` refuses a file system with less free space than this"""


class FormatError(ValueError):
    """A file that cannot be read as the format it claims; the message names file and problem."""

    def __init__(self, path: str | os.PathLike, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class OutputError(OSError):
    """An output that cannot be written; the message names the path and the reason."""

    def __init__(self, path: str | os.PathLike, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"cannot write {self.path}: {reason}")

    def __str__(self) -> str:
        return self.args[0]


def read_bounded(path: str | os.PathLike, max_bytes: int) -> bytes:
    """The bytes of ``path``; FormatError when it is larger than ``max_bytes`` or unreadable."""
    try:
        size = os.path.getsize(path)
        if size > max_bytes:
            raise FormatError(path, f"file is {size} bytes, more than {max_bytes} allowed")
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise FormatError(path, f"cannot read ({e.strerror or e})") from e


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _existing_ancestor(path: Path) -> Path:
    """The nearest of ``path``'s ancestors that exists (``path``'s parent first)."""
    parent = path.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    return parent


def check_writable(path: str | os.PathLike, folder: bool = False) -> None:
    """Fail now, with ``OutputError``, where writing ``path`` later would fail: it is a folder
    (or, with ``folder``, a file), an ancestor is a file, the place is read-only or not ours,
    or its file system has less than ``MIN_FREE_BYTES`` free. Creates nothing that stays."""
    path = Path(path)
    if path.is_dir() and not folder:
        raise OutputError(path, "is a folder")
    if folder and path.exists() and not path.is_dir():
        raise OutputError(path, "is a file, expected a folder")
    where = path if folder and path.is_dir() else _existing_ancestor(path)
    if not where.is_dir():
        raise OutputError(path, f"{where} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".nbrdf-write-check.", dir=where)
        os.close(fd)
        os.unlink(probe)
        free = shutil.disk_usage(where).free
    except OSError as e:
        raise OutputError(path, _reason(e)) from None
    if free < MIN_FREE_BYTES:
        raise OutputError(path, f"no space left on the file system of {where} ({free} bytes free)")


def _make_parent(path: Path) -> None:
    blocker = _existing_ancestor(path)
    if not blocker.is_dir():
        raise OutputError(path, f"{blocker} is a file, not a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(path, _reason(e)) from None


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename,
    so readers never see a half-written file; ``OutputError`` (nothing left behind) when the
    place is not writable, full, or ``path`` is a folder."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(path, "is a folder")
    _make_parent(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual file mode
        os.replace(tmp, path)
    except OSError as e:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise OutputError(path, _reason(e)) from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_folder(folder: str | os.PathLike, files: dict[str, bytes]) -> Path:
    """Write ``{file name: bytes}`` into ``folder`` all or nothing: every file is written and
    synced in a temporary folder first, then renamed into place (the whole temporary folder
    when ``folder`` does not exist yet). A failure leaves ``folder`` as it was."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(folder, "is a file, expected a folder")
    fresh = not folder.exists()
    if fresh:
        _make_parent(folder)
    stage_in = folder.parent if fresh else folder
    stage = None
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=stage_in))
        for name, data in files.items():
            with open(stage / name, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(stage / name, 0o666 & ~_umask())
        if fresh:
            os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes 0700
            os.replace(stage, folder)
            stage = None
        else:
            for name in files:
                os.replace(stage / name, folder / name)
    except OSError as e:
        raise OutputError(folder, _reason(e)) from None
    finally:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
    return folder
