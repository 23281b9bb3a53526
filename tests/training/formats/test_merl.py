"""MERL .binary: tabulate a released NBRDF, write, read back, compare lookups."""

from __future__ import annotations

import numpy as np
import pytest

from training.conventions import angles_to_directions
from training.formats import FormatError, merl


@pytest.fixture(scope="module")
def table_file(tmp_path_factory, blue_acrylic):
    path = tmp_path_factory.mktemp("merl") / "blue-acrylic.binary"
    merl.MerlTable.tabulate(blue_acrylic.fr, "blue-acrylic").write(path)
    return path


def test_file_layout(table_file, blue_acrylic):
    data = table_file.read_bytes()
    assert len(data) == 34_992_012
    assert list(np.frombuffer(data[:12], "<i4")) == [90, 90, 180]
    blocks = np.frombuffer(data[12:], "<f8").reshape(3, 90, 90, 180)
    # entry (theta_h bin 40, theta_d bin 10, phi_d bin 30) = value at the bin position / scale,
    # averaged with the reciprocal pair (wo, wi) (phi_d + pi)
    th = (40 / 90) ** 2 * np.pi / 2
    td, pd = 10 / 90 * np.pi / 2, 30 / 180 * np.pi
    wi, wo = angles_to_directions(np.array([th]), np.zeros(1), np.array([td]), np.array([pd]))
    mean = 0.5 * (blue_acrylic.fr(wi, wo)[0] + blue_acrylic.fr(wo, wi)[0])
    # float32 network output: numpy 2.4.6 rounds it 3e-6 apart from the table's writer; a
    # neighbouring bin differs by far more (the next assertion)
    np.testing.assert_allclose(blocks[:, 40, 10, 30] * merl.SCALE, mean, rtol=2e-5)
    assert np.abs(blocks[:, 41, 10, 30] / blocks[:, 40, 10, 30] - 1).max() > 1e-3
    assert blocks[0, 89, 89, 0] == -1.0  # below the horizon: invalid


def test_interpolated_lookup_agrees_with_network_away_from_peak(table_file, blue_acrylic):
    table = merl.read(table_file)
    rng = np.random.default_rng(0)
    n = 20000
    th = rng.uniform(0.25, 1.3, n)  # away from the specular peak (theta_h > 14 degrees)
    td = rng.uniform(0.0, 1.3, n)
    pd = rng.uniform(0.0, 2 * np.pi, n)
    wi, wo = angles_to_directions(th, np.zeros(n), td, pd)
    keep = (wi[:, 2] > 0.1) & (wo[:, 2] > 0.1)
    # the net is not exactly reciprocal; the table holds its reciprocal mean
    f_net = 0.5 * (blue_acrylic.fr(wi[keep], wo[keep]) + blue_acrylic.fr(wo[keep], wi[keep]))
    f_tab = table.fr(wi[keep], wo[keep], interpolate=True)
    rel = (np.abs(f_tab - f_net) / np.maximum(f_net, 1e-4)).max(1)
    assert np.percentile(rel, 99) < 0.02, np.percentile(rel, [50, 99])
    f_near = table.fr(wi[keep], wo[keep], interpolate=False)
    rel_near = (np.abs(f_near - f_net) / np.maximum(f_net, 1e-4)).max(1)
    assert np.median(rel) < np.median(rel_near)  # interpolation beats the floor lookup


def test_reciprocity_folding_and_horizon(table_file):
    table = merl.read(table_file)
    th, td = np.array([0.3]), np.array([0.4])
    a, _ = table.lookup_interp(th, td, np.array([0.5]))
    b, _ = table.lookup_interp(th, td, np.array([0.5 + np.pi]))
    np.testing.assert_allclose(a, b)
    below = table.fr(np.array([[0.0, 0.0, -1.0]]), np.array([[0.0, 0.0, 1.0]]))
    assert np.all(below == 0)


def test_read_rejects_malformed(tmp_path, table_file):
    data = table_file.read_bytes()
    t = tmp_path / "trunc.binary"
    t.write_bytes(data[:-8])
    with pytest.raises(FormatError, match="trunc.binary: .*truncated"):
        merl.read(t)
    h = tmp_path / "header.binary"
    h.write_bytes(np.array([90, 90, 360], "<i4").tobytes() + data[12:])
    with pytest.raises(FormatError, match="header dims"):
        merl.read(h)
    nan = bytearray(data)
    nan[12 + 8 * 1000 : 12 + 8 * 1001] = np.float64(np.nan).tobytes()
    p = tmp_path / "nan.binary"
    p.write_bytes(bytes(nan))
    with pytest.raises(FormatError, match="NaN"):
        merl.read(p)
    neg = tmp_path / "neg.binary"
    neg.write_bytes(data[:12] + np.full(3 * merl.N, -1.0, "<f8").tobytes())
    with pytest.raises(FormatError, match="no valid"):
        merl.read(neg)


def _not_reciprocal(wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
    """A BRDF that is not reciprocal: f(wi, wo) != f(wo, wi) wherever wi.x != wo.x."""
    f = 0.2 + 0.1 * wi[:, :1] - 0.05 * wo[:, :1]
    return np.repeat(f, 3, axis=1) * np.array([1.0, 0.5, 0.25])


def test_tabulate_stores_the_reciprocal_mean():
    sym = merl.MerlTable.tabulate(_not_reciprocal, "sym")
    one = merl.MerlTable.tabulate(_not_reciprocal, "one", reciprocal=False)
    th, td, pd = (30 / 90) ** 2 * np.pi / 2, 40 / 90 * np.pi / 2, 20 / 180 * np.pi
    wi, wo = angles_to_directions(np.array([th]), np.zeros(1), np.array([td]), np.array([pd]))
    f_io, f_oi = _not_reciprocal(wi, wo)[0], _not_reciprocal(wo, wi)[0]
    assert np.abs(f_io - f_oi).max() > 0.01  # the test BRDF really is not reciprocal here
    np.testing.assert_allclose(sym.rgb[30, 40, 20], 0.5 * (f_io + f_oi), rtol=1e-9)
    np.testing.assert_allclose(one.rgb[30, 40, 20], f_io, rtol=1e-9)
    # over both halves of phi_d, the mean is the nearer reciprocal table (least squares)
    rng = np.random.default_rng(1)
    n = 20000
    wi, wo = angles_to_directions(
        rng.uniform(0, 1.2, n), np.zeros(n), rng.uniform(0, 1.2, n), rng.uniform(0, 2 * np.pi, n)
    )
    keep = (wi[:, 2] > 0.05) & (wo[:, 2] > 0.05)
    wi, wo = wi[keep], wo[keep]
    truth = _not_reciprocal(wi, wo)
    err_sym = np.mean((sym.fr(wi, wo) - truth) ** 2)
    err_one = np.mean((one.fr(wi, wo) - truth) ** 2)
    # per pair (a, b): the mean errs (a - b)^2 / 2 over both halves, one half alone (a - b)^2
    assert 0.45 < err_sym / err_one < 0.55, (err_sym, err_one)
