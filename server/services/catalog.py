"""The catalog of materials the API serves: released weights from the data folder, materials
known only through the bundle (decoded from their latents), and user-saved materials.

Names are unique across the three; released names take precedence over bundle names.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from server.services.bundle_state import BundleState
from server.services.errors import NO_BUNDLE, Invalid, NotFound, Unavailable, quoted
from server.services.saved import SavedStore
from training.library import Library, validate_name
from training.weights import NetworkWeights

MERL_TABLES = 2
"""MERL tables (``.binary``, 35 MB each) kept in memory, keyed by the weights' SHA-256"""


@dataclass
class Entry:
    name: str
    database: str
    """'merl' | 'rgl' | 'nielsen' | 'user'"""
    has_weights: bool
    """original (released) weights present; else decoded from the latent or user-made"""
    decoded: bool
    """the weights served are the decoder's output for ``latent``"""
    saved: bool
    """a user-saved material (SQLite)"""
    latent: np.ndarray | None
    """(latent_dim,) float32"""
    tsne: tuple[float, float] | None
    pca: tuple[float, float] | None
    split: str | None
    """'train' | 'test' | 'extra' (autoencoder split), None when unknown"""
    albedo: tuple[float, float, float] | None
    """directional albedo at normal incidence, linear RGB"""


def _valid(name: str) -> str:
    try:
        return validate_name(name)
    except ValueError as e:
        raise Invalid(str(e)) from None


class Catalog:
    def __init__(self, library: Library | None, bundle: BundleState, store: SavedStore):
        self.library = library
        self.bundle_state = bundle
        self.store = store
        self._weights: dict[str, NetworkWeights] = {}
        self._lock = threading.Lock()
        self._static = self._build()
        self._merl: OrderedDict[str, bytes] = OrderedDict()
        self._merl_lock = threading.Lock()
        """held while tabulating: one table at a time (each takes about 200 MB while built)"""

    @property
    def bundle(self):
        return self.bundle_state.bundle

    def require_bundle(self):
        if self.bundle is None:
            raise Unavailable(f"{NO_BUNDLE} ({self.bundle_state.error})")
        return self.bundle

    def _build(self) -> dict[str, Entry]:
        out: dict[str, Entry] = {}
        info = {m.name: m for m in self.bundle.materials} if self.bundle is not None else {}
        if self.library is not None:
            for m in self.library:
                b = info.get(m.name)
                out[m.name] = Entry(
                    m.name, m.database, True, False, False,
                    None if b is None else np.asarray(b.latent, dtype=np.float32),
                    None if b is None else tuple(b.tsne),
                    None if b is None else tuple(b.pca),
                    None if b is None else b.split,
                    None if b is None else tuple(b.albedo_rgb),
                )  # fmt: skip
        for name, b in info.items():
            if name not in out:
                out[name] = Entry(
                    name, b.database, False, True, False,
                    np.asarray(b.latent, dtype=np.float32), tuple(b.tsne), tuple(b.pca),
                    b.split, tuple(b.albedo_rgb),
                )  # fmt: skip
        return out

    @property
    def source(self) -> str:
        """'data' (released weights loaded), 'bundle' (decoded only) or 'none'."""
        if self.library is not None and len(self.library):
            return "data"
        return "bundle" if self.bundle is not None else "none"

    def builtin_names(self) -> set[str]:
        return set(self._static)

    def entries(self) -> list[Entry]:
        saved = [self._saved_entry(s["name"], s["latent"]) for s in self.store.summaries()]
        return [*self._static.values(), *saved]

    @staticmethod
    def _saved_entry(name: str, latent: np.ndarray | None) -> Entry:
        return Entry(name, "user", False, False, True, latent, None, None, None, None)

    def entry(self, name: str) -> Entry:
        _valid(name)
        if name in self._static:
            return self._static[name]
        try:
            s = self.store.get(name)
            return self._saved_entry(s.name, s.latent)
        except NotFound:
            pass
        raise NotFound(f"unknown material {quoted(name)} ({len(self._static)} built-in materials)")

    def loaded_weights(self, name: str) -> NetworkWeights | None:
        """A built-in material's weights if they are in memory already (no file or database
        access: for ``async def`` routes), else None."""
        with self._lock:
            return self._weights.get(name)

    def weights(self, name: str) -> NetworkWeights:
        """Original weights where present, else decoded (bundle) or saved."""
        e = self.entry(name)
        if e.saved:
            return self.store.get(name).weights
        with self._lock:
            if name in self._weights:
                return self._weights[name]
        if e.has_weights:
            w = self.library.load(name)
        else:
            w = self.require_bundle().decode_weights(
                e.latent, name=name, source=f"decoded from the latent of {name} (autoencoder)"
            )
        with self._lock:
            self._weights[name] = w
        return w

    def merl_binary(self, name: str) -> bytes:
        """The material's network tabulated as a MERL ``.binary`` (``merl.from_network``: the
        reciprocal mean at every bin; about 2 s). The last ``MERL_TABLES`` tables are kept,
        keyed by a SHA-256 of the weights, so a saved material replaced under the same name
        is tabulated again; concurrent requests wait for one tabulation."""
        from training.formats import merl

        w = self.weights(name)
        h = hashlib.sha256(b"aniso" if w.anisotropic else b"iso")
        for m, b in w.layers:
            h.update(repr((m.shape, b.shape)).encode())
            h.update(m.tobytes())
            h.update(b.tobytes())
        key = h.hexdigest()
        with self._merl_lock:
            body = self._merl.get(key)
            if body is None:
                body = merl.from_network(w).to_bytes()
                self._merl[key] = body
                while len(self._merl) > MERL_TABLES:
                    self._merl.popitem(last=False)
            self._merl.move_to_end(key)
            return body

    def latent(self, name: str) -> np.ndarray:
        """(latent_dim,) latent of a material: the bundle's, or the encoder's for its weights."""
        e = self.entry(name)
        if e.latent is not None:
            return e.latent
        bundle = self.require_bundle()
        try:
            z = bundle.encode(self.weights(name).flat()[None])[0]
        except ValueError as e:
            raise Invalid(
                f"material {quoted(name)} cannot be encoded by the autoencoder: {e}"
            ) from None
        return np.asarray(z, dtype=np.float32)
