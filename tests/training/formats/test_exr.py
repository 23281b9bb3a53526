"""Linear renders as OpenEXR (``training.formats.exr``): float32 RGB, the same array bit for
bit (NaN and Inf included), and the EXR that ``nbrdf eval --plots`` writes beside its PNG."""

from __future__ import annotations

import numpy as np
import pytest

from training.formats import FormatError, exr


def test_exr_round_trip_is_bit_exact(tmp_path):
    rng = np.random.default_rng(0)
    img = (rng.random((37, 53, 3)) * 10).astype(np.float32)
    img[0, 0] = [np.inf, np.nan, -0.0]
    img[1, 1] = [1e-40, 3e38, -2.5]  # a subnormal, near float32 max, a negative
    path = tmp_path / "r.exr"
    exr.write(img, path)
    back = exr.read(path)
    assert back.dtype == np.float32 and back.shape == img.shape
    np.testing.assert_array_equal(back.view(np.uint32), img.view(np.uint32))


def test_exr_is_float32_rgb_with_row_0_at_the_top(tmp_path):
    import OpenEXR

    img = np.zeros((4, 2, 3), dtype=np.float32)
    img[0, :, 0] = 1.0  # top row red
    path = tmp_path / "top.exr"
    exr.write(img, path)
    with OpenEXR.File(str(path), separate_channels=True) as f:
        channels = f.channels()
        assert sorted(channels) == ["B", "G", "R"]
        assert all(c.pixels.dtype == np.float32 for c in channels.values())
        assert channels["R"].pixels[0].tolist() == [1.0, 1.0]
        assert f.header()["dataWindow"][1].tolist() == [1, 3]  # (x max, y max): 2 wide, 4 high


def test_exr_reader_refuses_other_files(tmp_path):
    bad = tmp_path / "x.exr"
    bad.write_bytes(b"not an exr at all")
    with pytest.raises(FormatError, match="x.exr: not an OpenEXR file"):
        exr.read(bad)
    good = exr.to_bytes(np.ones((8, 8, 3), dtype=np.float32))
    bad.write_bytes(good[:60])
    with pytest.raises(FormatError, match="x.exr: not a readable OpenEXR file"):
        exr.read(bad)
    with pytest.raises(FormatError, match="cannot read"):
        exr.read(tmp_path / "missing.exr")
    with pytest.raises(ValueError, match="height, width, 3"):
        exr.to_bytes(np.ones((8, 8), dtype=np.float32))


def test_render_strip_writes_the_linear_renders_beside_the_png(tmp_path):
    from PIL import Image

    from training.evaluate.plots import linear_grid, render_strip

    rng = np.random.default_rng(1)
    views = {
        label: {v: (rng.random((16, 16, 3)) * 2).astype(np.float32) for v in ("a", "b", "c")}
        for label in ("reference", "model")
    }
    png = render_strip(views, tmp_path / "renders.png")
    linear = exr.read(tmp_path / "renders.exr")
    assert linear.shape == (32, 48, 3)
    np.testing.assert_array_equal(linear, linear_grid(views))
    np.testing.assert_array_equal(linear[16:, 16:32], views["model"]["b"])
    with Image.open(png) as im:
        assert im.size == (48, 32)
