"""Property tests of the frame conventions (numpy and torch)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training import conventions as cv


def random_pairs(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(2, n, 3))
    v[..., 2] = np.abs(v[..., 2])
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return v[0], v[1]


def test_round_trip_directions_angles_directions():
    wi, wo = random_pairs(5000)
    angles = cv.directions_to_angles(wi, wo)
    wi2, wo2 = cv.angles_to_directions(*angles)
    np.testing.assert_allclose(wi2, wi, atol=1e-9)
    np.testing.assert_allclose(wo2, wo, atol=1e-9)


def test_round_trip_angles_directions_angles():
    rng = np.random.default_rng(1)
    n = 4000
    th = rng.uniform(0.01, np.pi / 2 - 0.01, n)
    ph = rng.uniform(-np.pi + 0.01, np.pi - 0.01, n)
    td = rng.uniform(0.01, np.pi / 2 - 0.01, n)
    pd = rng.uniform(-np.pi + 0.01, np.pi - 0.01, n)
    out = cv.directions_to_angles(*cv.angles_to_directions(th, ph, td, pd))
    for a, b in zip(out, (th, ph, td, pd)):
        np.testing.assert_allclose(a, b, atol=1e-8)


def test_h_dot_n_is_cos_theta_h_and_cos_theta_i_formula():
    wi, wo = random_pairs(3000, seed=2)
    h, d = cv.half_diff_vectors(wi, wo)
    th, _, td, pd = cv.directions_to_angles(wi, wo)
    np.testing.assert_allclose(h[:, 2], np.cos(th), atol=1e-12)
    np.testing.assert_allclose(cv.cos_theta_i(th, td, pd), wi[:, 2], atol=1e-9)
    np.testing.assert_allclose(cv.cos_theta_o(th, td, pd), wo[:, 2], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, atol=1e-12)


def test_reciprocity_maps_phi_d_to_phi_d_plus_pi():
    wi, wo = random_pairs(3000, seed=3)
    th1, ph1, td1, pd1 = cv.directions_to_angles(wi, wo)
    th2, ph2, td2, pd2 = cv.directions_to_angles(wo, wi)
    np.testing.assert_allclose(th1, th2, atol=1e-12)
    np.testing.assert_allclose(td1, td2, atol=1e-9)
    diff = np.angle(np.exp(1j * (pd2 - pd1 - np.pi)))
    np.testing.assert_allclose(diff, 0, atol=1e-8)


def test_isotropic_input_has_phi_h_zero_and_is_rotation_invariant():
    wi, wo = random_pairs(1000, seed=4)
    x = cv.directions_to_network_input(wi, wo)
    assert np.allclose(x[:, 1], 0)
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    x_rot = cv.directions_to_network_input(wi @ rot.T, wo @ rot.T)
    np.testing.assert_allclose(x_rot, x, atol=1e-9)
    x_aniso = cv.directions_to_network_input(wi, wo, anisotropic=True)
    assert not np.allclose(x_aniso, cv.directions_to_network_input(wi @ rot.T, wo @ rot.T, True))


@pytest.mark.parametrize(
    "wi,wo",
    [
        ([0, 0, 1], [0, 0, 1]),  # normal incidence, wi = wo
        ([0.6, 0, 0.8], [0.6, 0, 0.8]),  # wi = wo off-normal
        ([1, 0, 0], [-1, 0, 0]),  # both exactly grazing, mirror: h = n
        ([1, 0, 0], [0, 1, 0]),  # grazing, theta = 90 degrees
        ([1, 0, 0], [1, 0, 0]),  # grazing, wi = wo
        ([0, 0, 1], [1, 0, 0]),
    ],
)
def test_edge_cases_have_no_nan(wi, wo):
    wi = np.array([wi], dtype=float)
    wo = np.array([wo], dtype=float)
    x = cv.directions_to_network_input(wi, wo)
    angles = cv.directions_to_angles(wi, wo)
    assert np.all(np.isfinite(x))
    assert all(np.all(np.isfinite(a)) for a in angles)
    np.testing.assert_allclose(np.linalg.norm(x[:, :3], axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(x[:, 3:], axis=1), 1, atol=1e-12)


def test_wi_equals_wo_gives_d_at_pole():
    wi = np.array([[0.3, 0.4, np.sqrt(1 - 0.25)]])
    h, d = cv.half_diff_vectors(wi, wi)
    np.testing.assert_allclose(h, wi, atol=1e-12)
    np.testing.assert_allclose(d, [[0, 0, 1]], atol=1e-12)


def test_torch_matches_numpy_and_has_gradients():
    wi, wo = random_pairs(500, seed=5)
    x_np = cv.directions_to_network_input(wi, wo, anisotropic=True)
    twi = torch.tensor(wi, requires_grad=True)
    x_t = cv.directions_to_network_input(twi, torch.tensor(wo), anisotropic=True)
    np.testing.assert_allclose(x_t.detach().numpy(), x_np, atol=1e-12)
    x_t.sum().backward()
    assert torch.isfinite(twi.grad).all()
    ang_t = cv.directions_to_angles(torch.tensor(wi), torch.tensor(wo))
    for a, b in zip(ang_t, cv.directions_to_angles(wi, wo)):
        np.testing.assert_allclose(a.numpy(), b, atol=1e-12)
