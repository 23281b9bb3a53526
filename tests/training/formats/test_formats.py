"""Readers and writers: exact round trips, the released files, and malformed input."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from training.formats import (
    FormatError,
    browser_bin,
    keras_h5,
    load_weights,
    mitsuba_npy,
    nbrdf_json,
    save_weights,
)
from training.weights import NetworkWeights


def unit_inputs(n=2000, seed=0):
    from training.conventions import directions_to_network_input

    v = np.random.default_rng(seed).normal(size=(2, n, 3))
    v[..., 2] = np.abs(v[..., 2])
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return directions_to_network_input(v[0], v[1]).astype(np.float32)


def assert_same_weights(a: NetworkWeights, b: NetworkWeights):
    assert len(a.layers) == len(b.layers)
    for (w1, b1), (w2, b2) in zip(a.layers, b.layers):
        assert w1.dtype == w2.dtype == np.float32
        np.testing.assert_array_equal(w1, w2)
        np.testing.assert_array_equal(b1, b2)


def test_released_h5_matches_keras_forward_pass(released_dir):
    """y = x K + b with the file's raw kernels, exactly as Keras computes it."""
    import h5py

    path = released_dir / "blue-acrylic.h5"
    w = keras_h5.read(path)
    x = unit_inputs()
    with h5py.File(path) as f:
        y = x
        for k in (1, 2, 3):
            g = f[f"dense_{k}/dense_{k}"]
            y = y @ g["kernel:0"][()] + g["bias:0"][()]
            if k < 3:
                y = np.maximum(y, 0)
    np.testing.assert_allclose(w.raw(x), y, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("suffix", [".nbrdf.json", ".nbrdf.bin", ".h5"])
def test_round_trip_is_exact(tmp_path, blue_acrylic, suffix):
    path = tmp_path / f"x{suffix}"
    save_weights(blue_acrylic, path)
    back = load_weights(path)
    assert_same_weights(blue_acrylic, back)
    x = unit_inputs()
    np.testing.assert_array_equal(back.evaluate(x), blue_acrylic.evaluate(x))
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_json_document_is_exactly_version_1(tmp_path, blue_acrylic):
    path = tmp_path / "x.nbrdf.json"
    nbrdf_json.write(blue_acrylic, path)
    doc = json.loads(path.read_text())
    assert list(doc) == [
        "format",
        "version",
        "name",
        "source",
        "input",
        "hidden",
        "output",
        "layers",
    ]
    assert doc["format"] == "nbrdf" and doc["version"] == 1
    assert doc["input"] == "hd6" and doc["hidden"] == [21, 21] and doc["output"] == "expm1_relu"
    assert np.array(doc["layers"][0]["weight"]).shape == (21, 6)  # out x in
    np.testing.assert_array_equal(
        np.array(doc["layers"][0]["weight"], dtype=np.float32), blue_acrylic.layers[0][0]
    )


def test_binary_layout_is_as_documented(blue_acrylic):
    data = browser_bin.to_bytes(blue_acrylic)
    assert len(data) == 2740 and data[:4] == b"NBRF"
    header = np.frombuffer(data[4:40], "<u4")
    assert list(header) == [1, 0, 3, 6, 21, 21, 21, 21, 3]
    np.testing.assert_array_equal(np.frombuffer(data[40:], "<f4"), blue_acrylic.flat())


def test_npy_layout_matches_the_released_plugin_files(blue_acrylic, shared_data):
    z = zipfile.ZipFile(shared_data / "nbrdf-pretrained" / "merl_nbrdf.zip")
    ours = mitsuba_npy.to_files(blue_acrylic, "blue-acrylic")
    assert set(ours) == {f"blue-acrylic_{k}.npy" for k in ("fc1", "fc2", "fc3", "b1", "b2", "b3")}
    import io

    for fname, data in ours.items():
        released = np.load(io.BytesIO(z.read(f"merl_nbrdf/npy/{fname}")))
        np.testing.assert_array_equal(np.load(io.BytesIO(data)), released)


def test_npy_zip_and_folder_round_trip(tmp_path, blue_acrylic):
    mitsuba_npy.write(blue_acrylic, tmp_path, "m")
    assert_same_weights(mitsuba_npy.read(tmp_path, "m"), blue_acrylic)
    with zipfile.ZipFile(__import__("io").BytesIO(mitsuba_npy.to_zip(blue_acrylic))) as zf:
        assert len(zf.namelist()) == 6


def _doc(blue_acrylic):
    return nbrdf_json.to_document(blue_acrylic)


@pytest.mark.parametrize(
    "mutate,message",
    [
        (lambda d: d.pop("layers"), "missing keys"),
        (lambda d: d.update(format="other"), '"format"'),
        (lambda d: d.update(version=2), "version"),
        (lambda d: d.update(input="xyz"), '"input"'),
        (lambda d: d.update(output="linear"), '"output"'),
        (lambda d: d.update(hidden=[21]), '"layers"'),
        (lambda d: d.update(hidden=[21, 20]), "does not match the layer shapes"),
        (lambda d: d["layers"][1].update(weight=[[1.0] * 20] * 21), "inputs, expected 21"),
        (lambda d: d["layers"][0].update(weight=[[1.0] * 6] * 20), "bias has 21 values"),
        (lambda d: d["layers"][1].update(weight=[[1.0, 2.0], [3.0]]), "not rectangular"),
        (lambda d: d["layers"][2].update(bias=[0.0, 0.0]), "bias has 2 values"),
        (lambda d: d.update(extra=1), "unknown keys"),
    ],
)
def test_json_rejects_malformed_documents(blue_acrylic, mutate, message):
    doc = _doc(blue_acrylic)
    mutate(doc)
    with pytest.raises(FormatError, match=message):
        nbrdf_json.from_document(doc, "x.nbrdf.json")


def test_json_rejects_nan_and_garbage(tmp_path, blue_acrylic):
    text = nbrdf_json.dumps(blue_acrylic)
    bad = text.replace(str(float(blue_acrylic.layers[0][1][0])), "NaN", 1)
    with pytest.raises(FormatError, match="NaN|non-finite"):
        nbrdf_json.loads(bad, "nan.json")
    huge = text.replace(str(float(blue_acrylic.layers[0][1][0])), "1e300", 1)
    with pytest.raises(FormatError, match="overflow"):
        nbrdf_json.loads(huge, "huge.json")
    p = tmp_path / "trunc.nbrdf.json"
    p.write_text(text[:1000])
    with pytest.raises(FormatError, match="trunc.nbrdf.json: not valid JSON"):
        load_weights(p)
    with pytest.raises(FormatError, match="cannot read"):
        load_weights(tmp_path / "missing.nbrdf.json")


def test_binary_rejects_malformed(blue_acrylic):
    data = browser_bin.to_bytes(blue_acrylic)
    with pytest.raises(FormatError, match="truncated"):
        browser_bin.from_bytes(data[:-4])
    with pytest.raises(FormatError, match="trailing"):
        browser_bin.from_bytes(data + b"\0\0\0\0")
    with pytest.raises(FormatError, match="magic"):
        browser_bin.from_bytes(b"XXXX" + data[4:])
    with pytest.raises(FormatError, match="header"):
        browser_bin.from_bytes(data[:10])
    nan = bytearray(data)
    nan[40:44] = np.float32(np.nan).tobytes()
    with pytest.raises(FormatError, match="NaN"):
        browser_bin.from_bytes(bytes(nan))
    wrong = bytearray(data)
    wrong[12:16] = (9999).to_bytes(4, "little")
    with pytest.raises(FormatError, match="layers"):
        browser_bin.from_bytes(bytes(wrong))


def test_h5_rejects_malformed(tmp_path, released_dir):
    p = tmp_path / "garbage.h5"
    p.write_bytes(b"not an hdf5 file at all")
    with pytest.raises(FormatError, match="garbage.h5: not a readable HDF5"):
        keras_h5.read(p)
    t = tmp_path / "trunc.h5"
    t.write_bytes((released_dir / "blue-acrylic.h5").read_bytes()[:5000])
    with pytest.raises(FormatError, match="trunc.h5"):
        keras_h5.read(t)
    import h5py

    e = tmp_path / "empty.h5"
    with h5py.File(e, "w") as f:
        f.create_dataset("x", data=[1.0])
    with pytest.raises(FormatError, match="no dense layers"):
        keras_h5.read(e)


def test_writer_leaves_no_file_on_bad_weights(tmp_path, blue_acrylic):
    with pytest.raises(FormatError):
        save_weights(blue_acrylic, tmp_path / "x.unknown")
    assert list(tmp_path.iterdir()) == []
