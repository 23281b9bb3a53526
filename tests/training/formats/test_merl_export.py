"""A network out as a MERL ``.binary`` (``nbrdf convert -o x.binary``, ``merl.from_network``):
the file read back is the table written, and its entries are the network's reciprocal mean
(f_r(wi, wo) + f_r(wo, wi)) / 2 at every bin position, to float32 precision."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest

from training.cli import main
from training.conventions import angles_to_directions, directions_to_network_input
from training.formats import merl, nbrdf_json
from training.weights import NetworkWeights


def small_network(seed: int = 1, anisotropic: bool = False) -> NetworkWeights:
    """A random 6-21-21-3 network (values from 0 to a few per steradian, not reciprocal)."""
    rng = np.random.default_rng(seed)
    flat = rng.normal(scale=0.5, size=675).astype(np.float32)
    return NetworkWeights.from_flat(flat, anisotropic=anisotropic, name="test-net", source="t")


def reciprocal_mean_f64(w: NetworkWeights, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
    """The reference: the network in float64, averaged over (wi, wo) and (wo, wi)."""

    def f(a, b):
        return w.evaluate(directions_to_network_input(a, b, w.anisotropic), np.float64)

    return 0.5 * (f(wi, wo) + f(wo, wi))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("merl-export")
    w = small_network()
    src = folder / "test-net.nbrdf.json"
    nbrdf_json.write(w, src)
    out = folder / "test-net.binary"
    assert main(["convert", str(src), "-o", str(out)]) == 0
    return w, out


def test_convert_writes_a_merl_file_that_reads_back_as_written(exported):
    w, out = exported
    assert out.stat().st_size == merl.FILE_BYTES
    assert not list(out.parent.glob(".*.tmp"))  # atomic: no temporary file left
    expected = merl.from_network(w)
    assert out.read_bytes() == expected.to_bytes()  # deterministic, byte for byte
    back = merl.read(out)
    np.testing.assert_array_equal(back.valid, expected.valid)
    np.testing.assert_allclose(back.rgb[back.valid], expected.rgb[expected.valid], rtol=1e-15)
    assert back.to_bytes() == out.read_bytes()


def test_bin_values_are_the_networks_reciprocal_mean(exported):
    w, out = exported
    table = merl.read(out)
    th, td, pd = np.meshgrid(
        merl.theta_h_bins(), merl.theta_d_bins(), merl.phi_d_bins(), indexing="ij"
    )
    wi, wo = angles_to_directions(th.ravel(), np.zeros(th.size), td.ravel(), pd.ravel())
    up = (wi[:, 2] > 1e-6) & (wo[:, 2] > 1e-6)
    np.testing.assert_array_equal(table.valid.ravel(), up)
    ref = reciprocal_mean_f64(w, wi[up], wo[up])
    got = table.rgb.reshape(-1, 3)[up]
    assert ref.max() > 1.0 and (ref == 0).any()  # the values span a useful range
    # float32 forward pass against float64: a few float32 ulps of the pre-activation, whose
    # terms are of order 1 (so an absolute 1e-6 where they cancel to f_r near 0)
    np.testing.assert_allclose(got, ref, rtol=2e-5, atol=1e-6)
    # not the one-sided value: the network is not reciprocal, the table is its mean
    one_sided = w.evaluate(directions_to_network_input(wi[up], wo[up]), np.float64)
    assert np.abs(one_sided - ref).max() > 1e-3


def test_anisotropic_networks_tabulate_at_phi_h_zero():
    w = small_network(seed=2, anisotropic=True)
    table = merl.from_network(w)
    i, j, k = 50, 30, 70
    th, td, pd = merl.theta_h_bins()[i], merl.theta_d_bins()[j], merl.phi_d_bins()[k]
    wi, wo = angles_to_directions(np.array([th]), np.zeros(1), np.array([td]), np.array([pd]))
    np.testing.assert_allclose(table.rgb[i, j, k], reciprocal_mean_f64(w, wi, wo)[0], rtol=2e-5)


def test_tabulation_time_is_a_few_seconds():
    """2 x 1,458,000 network evaluations; about 2 s on 2 shared cores (generous bound)."""
    w = small_network()
    start = time.perf_counter()
    merl.from_network(w)
    assert time.perf_counter() - start < 20


def test_convert_refuses_an_unwritable_merl_output_before_tabulating(tmp_path, capsys):
    src = tmp_path / "n.nbrdf.json"
    nbrdf_json.write(small_network(), src)
    (tmp_path / "folder.binary").mkdir()
    start = time.perf_counter()
    assert main(["convert", str(src), "-o", str(tmp_path / "folder.binary")]) != 0
    assert time.perf_counter() - start < 1.0  # refused before the tabulation
    assert "folder.binary: is a folder" in capsys.readouterr().err


def test_convert_help_names_the_merl_output():
    import subprocess

    nbrdf = str(Path(sys.executable).with_name("nbrdf"))
    r = subprocess.run([nbrdf, "convert", "--help"], capture_output=True, text=True)
    assert ".binary" in r.stdout
