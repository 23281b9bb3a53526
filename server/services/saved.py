"""User-saved materials in SQLite (WAL mode, synchronous=FULL): survives ``kill -9``.

One connection guarded by a lock (sqlite3 objects are not shared safely across threads
otherwise). Rows hold the flat float32 weights (documented order, ``training.weights``), the
hidden widths, and the latent when the material was made from one.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from server.services.errors import Conflict, NotFound, quoted
from training.weights import NetworkWeights

SCHEMA = """
CREATE TABLE IF NOT EXISTS saved_materials (
    name TEXT PRIMARY KEY,
    created REAL NOT NULL,
    hidden TEXT NOT NULL,
    anisotropic INTEGER NOT NULL,
    weights BLOB NOT NULL,
    latent BLOB,
    source TEXT NOT NULL
)
"""


@dataclass
class SavedMaterial:
    name: str
    created: float
    """seconds since the Unix epoch"""
    weights: NetworkWeights
    latent: np.ndarray | None
    """(latent_dim,) float32 when saved from a latent"""


class SavedStore:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._db: sqlite3.Connection | None = sqlite3.connect(
            self.path, check_same_thread=False, isolation_level=None, timeout=10
        )
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute(SCHEMA)

    @property
    def db(self) -> sqlite3.Connection:
        if self._db is None:
            raise RuntimeError("the saved-materials database is closed")
        return self._db

    def add(self, weights: NetworkWeights, latent: np.ndarray | None = None) -> SavedMaterial:
        """Insert ``weights`` under ``weights.name``; Conflict if the name is taken."""
        flat = weights.flat().astype("<f4")
        lat = None if latent is None else np.asarray(latent, dtype="<f4").tobytes()
        created = time.time()
        row = (
            weights.name,
            created,
            json.dumps(list(weights.hidden)),
            int(weights.anisotropic),
            flat.tobytes(),
            lat,
            weights.source,
        )
        with self._lock:
            try:
                self.db.execute("INSERT INTO saved_materials VALUES (?, ?, ?, ?, ?, ?, ?)", row)
            except sqlite3.IntegrityError:
                raise Conflict(f"a saved material called {quoted(weights.name)} exists") from None
        return SavedMaterial(weights.name, created, weights, None if latent is None else latent)

    def _row(self, row: tuple) -> SavedMaterial:
        name, created, hidden, aniso, blob, lat, source = row
        w = NetworkWeights.from_flat(
            np.frombuffer(blob, dtype="<f4"),
            hidden=tuple(json.loads(hidden)),
            anisotropic=bool(aniso),
            name=name,
            source=source,
        )
        latent = None if lat is None else np.frombuffer(lat, dtype="<f4").copy()
        return SavedMaterial(name, created, w, latent)

    def get(self, name: str) -> SavedMaterial:
        with self._lock:
            cur = self.db.execute("SELECT * FROM saved_materials WHERE name = ?", (name,))
            row = cur.fetchone()
        if row is None:
            raise NotFound(f"no saved material called {quoted(name)}")
        return self._row(row)

    def all(self) -> list[SavedMaterial]:
        with self._lock:
            cur = self.db.execute("SELECT * FROM saved_materials ORDER BY created, name")
            rows = cur.fetchall()
        return [self._row(r) for r in rows]

    def summaries(self) -> list[dict]:
        """name, created, hidden, latent of every saved material, without reading the weights
        (what listings need)."""
        with self._lock:
            cur = self.db.execute(
                "SELECT name, created, hidden, latent FROM saved_materials ORDER BY created, name"
            )
            rows = cur.fetchall()
        return [
            {"name": n, "created": c, "hidden": json.loads(h),
             "latent": None if lat is None else np.frombuffer(lat, dtype="<f4").copy()}
            for n, c, h, lat in rows
        ]  # fmt: skip

    def names(self) -> set[str]:
        with self._lock:
            return {r[0] for r in self.db.execute("SELECT name FROM saved_materials")}

    def delete(self, name: str) -> None:
        with self._lock:
            cur = self.db.execute("DELETE FROM saved_materials WHERE name = ?", (name,))
        if cur.rowcount == 0:
            raise NotFound(f"no saved material called {quoted(name)}")

    def integrity(self) -> str:
        with self._lock:
            return self.db.execute("PRAGMA integrity_check").fetchone()[0]

    def close(self) -> None:
        """Checkpoint the WAL into the main file and close (the -wal file is removed)."""
        with self._lock:
            if self._db is None:
                return
            self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            self._db.close()
            self._db = None
