"""``training/default_lod/manifest.json``: what the shipped level-of-detail data is and which
command made each file.

Format::

    {"files": {"<file name>": {"sha256": str, "bytes": int, "command": str}, ...}}

``update`` re-hashes the files a command wrote (others keep their entries; entries of
files that are gone are dropped); ``check`` lists the differences between the folder and
its manifest (tests keep them at none).
"""

from __future__ import annotations

import json
from pathlib import Path

from training.data import sha256_file
from training.formats.errors import atomic_write_text

MANIFEST = "manifest.json"


def read(folder: Path) -> dict:
    path = folder / MANIFEST
    return json.loads(path.read_text()) if path.is_file() else {"files": {}}


def update(folder: Path, written: list[Path], command: str) -> Path:
    """Record ``written`` (files inside ``folder``) as made by ``command``; returns the path."""
    doc = read(folder)
    files = {n: e for n, e in doc["files"].items() if (folder / n).is_file()}
    for path in written:
        path = Path(path)
        if path.parent.resolve() != folder.resolve() or not path.is_file():
            continue
        files[path.name] = {
            "sha256": sha256_file(path),
            "bytes": path.stat().st_size,
            "command": command,
        }
    doc["files"] = dict(sorted(files.items()))
    return atomic_write_text(folder / MANIFEST, json.dumps(doc, indent=1) + "\n")


def check(folder: Path) -> list[str]:
    """Differences between ``folder`` and its manifest: unlisted, missing or changed files."""
    files = read(folder)["files"]
    present = {p.name for p in folder.iterdir() if p.is_file() and p.name != MANIFEST}
    problems = [f"{n}: not in the manifest" for n in sorted(present - set(files))]
    problems += [f"{n}: listed but missing" for n in sorted(set(files) - present)]
    for name in sorted(present & set(files)):
        if sha256_file(folder / name) != files[name]["sha256"]:
            problems.append(f"{name}: sha256 differs from the manifest")
    return problems
