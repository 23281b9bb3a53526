"""``training.library``: the 159 released materials, name validation, lookups. No mocks."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.support import REPO
from training.data import MANIFEST, fetch
from training.library import Library, LibraryError, Material, validate_name

SHARED = REPO.parent / "shared" / "data"


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory) -> Path:
    if not all((SHARED / f.folder / f.name).is_file() for f in MANIFEST):
        pytest.skip(f"local copy of the input data not found under {SHARED}")
    dest = tmp_path_factory.mktemp("data")
    fetch(dest, SHARED, progress=False)
    return dest


@pytest.fixture(scope="module")
def lib(data_dir: Path) -> Library:
    return Library(data_dir)


def test_library_holds_the_159_released_materials(lib: Library):
    assert len(lib) == 159
    assert lib.counts() == {"merl": 100, "nielsen": 8, "rgl": 51}
    assert len(lib.names("merl")) == 100 and len(lib.materials("rgl")) == 51
    assert len(set(lib.names())) == 159
    keys = [(m.database, m.name) for m in lib]
    assert keys == sorted(keys)
    assert lib.names() == [m.name for m in lib]
    for name in ("blue-acrylic", "paper_white_rgb", "bluebook"):
        assert name in lib
    assert "nope" not in lib and "../x" not in lib and 3 not in lib


def test_material_fields(lib: Library, data_dir: Path):
    m = lib.get("blue-acrylic")
    assert isinstance(m, Material)
    assert m.database == "merl"
    assert m.path == data_dir / "nbrdf" / "merl" / "blue-acrylic.h5"
    assert m.source == "merl:blue-acrylic released NBRDF (Sztrajman et al. 2021)"
    assert lib.get("vch_golden_yellow_rgb").database == "rgl"
    assert lib.get("bluebook").database == "nielsen"


def test_every_material_loads(lib: Library):
    for m in lib:
        w = m.load()
        assert w.name == m.name
        assert w.source == f"{m.database}:{m.name} released NBRDF (Sztrajman et al. 2021)"
        flat = w.flat()
        assert flat.size == 675 and w.n_weights == 675
        assert w.hidden == (21, 21)
        assert np.all(np.isfinite(flat))
    w = lib.load("gold-paint")
    assert w.name == "gold-paint" and w.n_weights == 675


@pytest.mark.parametrize(
    "bad",
    [
        "../etc/passwd",
        "..",
        "a..b",
        "merl/blue-acrylic",
        "..\\x",
        "/abs",
        "",
        ".hidden",
        "-dash",
        "_under",
        "a b",
        "nul\x00byte",
        "x" * 129,
        "blue-acrylic\n",
    ],
)
def test_invalid_names_are_rejected(lib: Library, bad: str):
    with pytest.raises(ValueError, match="invalid material name"):
        validate_name(bad)
    with pytest.raises(ValueError, match="invalid material name"):
        lib.get(bad)
    with pytest.raises(ValueError, match="invalid material name"):
        lib.load(bad)


def test_non_string_name_is_rejected():
    with pytest.raises(ValueError, match="must be a string"):
        validate_name(None)


@pytest.mark.parametrize("good", ["a", "blue-acrylic", "vch_golden_yellow_rgb", "v1.2", "x" * 128])
def test_valid_names(good: str):
    assert validate_name(good) == good


def test_unknown_material_suggests_close_matches(lib: Library):
    with pytest.raises(KeyError) as info:
        lib.get("blue-acrylc")
    msg = str(info.value)
    assert msg.startswith("unknown material 'blue-acrylc'")
    assert "did you mean blue-acrylic" in msg
    with pytest.raises(KeyError, match="unknown material 'zzzzzz'"):
        lib.load("zzzzzz")


def test_empty_library(tmp_path: Path):
    lib = Library(tmp_path)
    assert len(lib) == 0 and list(lib) == [] and lib.names() == []
    with pytest.raises(KeyError, match="is empty"):
        lib.get("blue-acrylic")


def test_default_data_dir_from_env(monkeypatch, data_dir: Path):
    monkeypatch.setenv("NBRDF_DATA_DIR", str(data_dir))
    assert len(Library()) == 159


def test_name_clash_across_databases_is_an_error(tmp_path: Path, data_dir: Path):
    h5 = data_dir / "nbrdf" / "merl" / "blue-acrylic.h5"
    for db in ("merl", "rgl"):
        (tmp_path / "nbrdf" / db).mkdir(parents=True)
        shutil.copyfile(h5, tmp_path / "nbrdf" / db / "same.h5")
    with pytest.raises(LibraryError, match="'same' is in two databases"):
        Library(tmp_path)


def test_files_with_invalid_names_are_skipped(tmp_path: Path, data_dir: Path):
    folder = tmp_path / "nbrdf" / "nielsen"
    folder.mkdir(parents=True)
    shutil.copyfile(data_dir / "nbrdf" / "nielsen" / "bluebook.h5", folder / "bluebook.h5")
    shutil.copyfile(data_dir / "nbrdf" / "nielsen" / "bluebook.h5", folder / "-odd.h5")
    (folder / "notes.txt").write_text("ignored")
    with pytest.warns(UserWarning, match="skipping"):
        lib = Library(tmp_path)
    assert lib.names() == ["bluebook"]
    assert np.all(np.isfinite(lib.load("bluebook").flat()))
