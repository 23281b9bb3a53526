"""Training data of the autoencoder: the fixed MERL split, loading, RGB-permutation augmentation.

The split is the bundle's ``split.json`` (``training.paths.SPLIT_FILE``: 80 train / 20 test
MERL names, drawn once with ``make_split(seed=0)``); a rebuilt bundle carries it along.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from training.library import Library
from training.paths import SPLIT_FILE

PERMUTATIONS: list[tuple[int, int, int]] = list(itertools.permutations((0, 1, 2)))
"""the 6 RGB orders; (0, 1, 2) (identity) first"""


def make_split(names: list[str], seed: int = 0, n_test: int = 20) -> dict:
    """A seeded 80/20 split of ``names`` (sorted first, so the result depends only on the set)."""
    names = sorted(names)
    rng = np.random.default_rng(seed)
    test = sorted(rng.choice(names, size=n_test, replace=False).tolist())
    train = [n for n in names if n not in set(test)]
    return {"database": "merl", "seed": seed, "train": train, "test": test}


def load_split(path: Path | None = None) -> dict:
    """The committed split {'train': [...], 'test': [...]}; ValueError if malformed."""
    path = Path(path) if path else SPLIT_FILE
    try:
        split = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"cannot read split file {path}: {e}") from e
    if not isinstance(split, dict) or not all(
        isinstance(split.get(k), list) for k in ("train", "test")
    ):
        raise ValueError(f"split file {path} must hold lists 'train' and 'test'")
    overlap = set(split["train"]) & set(split["test"])
    if overlap:
        raise ValueError(f"split file {path}: names in both train and test: {sorted(overlap)}")
    return split


def permute_flat(flat: np.ndarray, perm: tuple[int, int, int], hidden=(21, 21)) -> np.ndarray:
    """(..., P) flat weights with the output channels reordered: out[c] = old[perm[c]].

    Only the last layer's rows (W3 rows and b3 entries) move."""
    widths = (6, *hidden, 3)
    n_last = widths[-2] * 3 + 3
    out = flat.copy()
    p = flat.shape[-1]
    w_start, b_start = p - n_last, p - 3
    w = flat[..., w_start:b_start].reshape(*flat.shape[:-1], 3, widths[-2])
    out[..., w_start:b_start] = w[..., list(perm), :].reshape(*flat.shape[:-1], -1)
    out[..., b_start:] = flat[..., b_start:][..., list(perm)]
    return out


@dataclass
class AEData:
    """Flat weights by name, the split, and which database each material is from."""

    flats: dict[str, np.ndarray]
    """name -> (675,) float32"""
    databases: dict[str, str]
    split: dict

    def stack(self, names: list[str]) -> np.ndarray:
        return np.stack([self.flats[n] for n in names]).astype(np.float32)

    def train_names(self, extra: bool = False) -> list[str]:
        names = list(self.split["train"])
        if extra:
            names += [n for n, db in self.databases.items() if db != "merl"]
        return names

    def augmented(self, names: list[str], permutations: bool = True) -> np.ndarray:
        """(len(names) * 6, P) with the 6 channel permutations of each (or (len, P))."""
        base = self.stack(names)
        if not permutations:
            return base
        return np.concatenate([permute_flat(base, p) for p in PERMUTATIONS], 0)


def load_data(data_dir: Path | None = None, split_path: Path | None = None) -> AEData:
    """Every library material's weights plus the split; ValueError if split names are missing."""
    lib = Library(data_dir)
    split = load_split(split_path)
    missing = [n for n in split["train"] + split["test"] if n not in lib]
    if missing:
        raise ValueError(
            f"{len(missing)} split materials are not in the library at {lib.root} "
            f"(first: {missing[:3]}); run `nbrdf data fetch`"
        )
    flats, dbs = {}, {}
    for m in lib:
        w = m.load()
        if w.hidden != (21, 21) or w.anisotropic:
            continue
        flats[m.name] = w.flat()
        dbs[m.name] = m.database
    return AEData(flats, dbs, split)
