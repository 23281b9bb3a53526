"""The material library: released NBRDF networks extracted by ``training.data.fetch``.

``Library(data_dir)`` scans ``data_dir/nbrdf/<database>/*.h5`` (database = merl | rgl |
nielsen). Material names are unique across databases and restricted to
``[A-Za-z0-9][A-Za-z0-9_.-]{0,127}`` without ``..``, so a name can never address a file outside
the library (names arrive from the command line and the server).

No torch here: this module stays light for the command line.
"""

from __future__ import annotations

import difflib
import os
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from training.messages import quoted
from training.weights import NetworkWeights

DATABASES = ("merl", "rgl", "nielsen")
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,127}")
CITATION = "released NBRDF (Sztrajman et al. 2021)"


class LibraryError(ValueError):
    """A library folder that cannot be used as is (e.g. a name present in two databases)."""


class UnknownMaterialError(KeyError):
    """A valid name that is not in the library; the message suggests close matches."""

    def __str__(self) -> str:  # KeyError would print the message with quotes around it
        return str(self.args[0]) if self.args else ""


def validate_name(name: object) -> str:
    """Return ``name`` if it is a valid material name, else raise ``ValueError`` saying why."""
    if not isinstance(name, str):
        raise ValueError(f"material name must be a string, got {type(name).__name__}")
    if not NAME_RE.fullmatch(name) or ".." in name:
        raise ValueError(
            f"invalid material name {quoted(name)}: use 1-128 characters from letters, digits, "
            "'_', '.', '-', starting with a letter or digit, without '..'"
        )
    return name


@dataclass(frozen=True)
class Material:
    name: str
    database: str
    """'merl' | 'rgl' | 'nielsen'"""
    path: Path
    """the released ``.h5`` file"""

    @property
    def source(self) -> str:
        return f"{self.database}:{self.name} {CITATION}"

    def load(self) -> NetworkWeights:
        """Read the network (``training.formats.keras_h5``); FormatError if the file is bad."""
        from training.formats import keras_h5

        return keras_h5.read(self.path, name=self.name, source=self.source)


class Library:
    """Materials under ``data_dir/nbrdf``, sorted by (database, name)."""

    def __init__(self, data_dir: str | os.PathLike | None = None):
        if data_dir is None:
            from training.paths import default_data_dir

            data_dir = default_data_dir()
        self.data_dir = Path(data_dir)
        self.root = self.data_dir / "nbrdf"
        self._materials = self._scan()

    def _scan(self) -> dict[str, Material]:
        found: dict[str, Material] = {}
        for db in DATABASES:
            folder = self.root / db
            if not folder.is_dir():
                continue
            for path in sorted(folder.glob("*.h5")):
                if not path.is_file():
                    continue
                name = path.name[: -len(".h5")]
                try:
                    validate_name(name)
                except ValueError as e:
                    warnings.warn(f"skipping {path}: {e}", stacklevel=3)
                    continue
                if name in found:
                    raise LibraryError(
                        f"material name {name!r} is in two databases: {found[name].path} and "
                        f"{path}; names must be unique across databases"
                    )
                found[name] = Material(name, db, path)
        return dict(sorted(found.items(), key=lambda kv: (kv[1].database, kv[0])))

    def names(self, database: str | None = None) -> list[str]:
        return [m.name for m in self if database is None or m.database == database]

    def materials(self, database: str | None = None) -> list[Material]:
        return [m for m in self if database is None or m.database == database]

    def counts(self) -> dict[str, int]:
        """database -> number of materials, for every database present."""
        out: dict[str, int] = {}
        for m in self:
            out[m.database] = out.get(m.database, 0) + 1
        return out

    def get(self, name: str) -> Material:
        """The material called ``name``: ValueError for an invalid name, KeyError (with close
        matches) for an unknown one."""
        validate_name(name)
        try:
            return self._materials[name]
        except KeyError:
            pass
        if not self._materials:
            raise UnknownMaterialError(
                f"unknown material {name!r}: the library at {self.root} is empty "
                "(run `nbrdf data fetch`)"
            ) from None
        close = difflib.get_close_matches(name, list(self._materials), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UnknownMaterialError(
            f"unknown material {name!r} ({len(self)} materials in {self.root}){hint}"
        ) from None

    def load(self, name: str) -> NetworkWeights:
        return self.get(name).load()

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self._materials

    def __len__(self) -> int:
        return len(self._materials)

    def __iter__(self) -> Iterator[Material]:
        return iter(self._materials.values())

    def __repr__(self) -> str:
        return f"Library({str(self.data_dir)!r}, {len(self)} materials)"
