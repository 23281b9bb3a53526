"""Coordinate conventions of nbrdf-explorer, written once.

Every other module (fitting, rendering, shaders, the server) takes these as given.

Frame
    Local shading frame, right-handed: tangent x = (1, 0, 0), bitangent y = (0, 1, 0),
    normal n = z = (0, 0, 1). Directions are unit 3-vectors, last axis of size 3.
Directions
    ``wi`` points from the surface towards the light (incident), ``wo`` points from the
    surface towards the viewer (outgoing). Both point *away* from the surface; the upper
    hemisphere is ``w.z > 0``.
Angles
    Radians everywhere. ``theta`` is measured from +z, ``phi`` from +x towards +y.
BRDF values
    ``f_r`` in linear RGB, per steradian, *without* the cosine factor. A renderer multiplies by
    ``cos(theta_i) = wi.z`` itself.
Rusinkiewicz parametrisation (Rusinkiewicz 1998)
    ``h = normalize(wi + wo)`` with angles (theta_h, phi_h);
    ``d = R_y(-theta_h) R_z(-phi_h) wi`` with angles (theta_d, phi_d), i.e. ``wi`` expressed
    in the frame where h is the pole. ``R_a(t)`` is the right-handed rotation by t about axis a.
    Inverse: ``wi = R_z(phi_h) R_y(theta_h) d`` and ``wo = 2 (wi.h) h - wi``.
    Swapping wi and wo keeps h and maps phi_d to phi_d + pi (reciprocity).
    ``cos(theta_i) = cos(theta_d) cos(theta_h) - sin(theta_d) cos(phi_d) sin(theta_h)``.
    Degenerate cases: ``wi = -wo`` (both grazing, opposite): h is set to n. Where
    ``sin(theta_h) <= 1e-6`` (h within 1e-6 rad of n, e.g. mirror pairs) phi_h is undefined
    and taken as 0, so rounding noise cannot rotate d (shaders must do the same).
Network input ("hd6")
    6 values ``(h_x, h_y, h_z, d_x, d_y, d_z)``. Isotropic networks (input "hd6") take
    ``phi_h = 0``, so ``h = (sin theta_h, 0, cos theta_h)``; ``d`` is unchanged (it is
    relative to h already). Anisotropic networks (input "hd6-aniso") keep phi_h in h.
    This matches the released networks of Sztrajman et al. (their Mitsuba plugin builds d from
    the light direction and zeroes phi_h).

All functions accept numpy arrays or torch tensors (same type out as in) and broadcast over
leading axes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

HALF_PI = math.pi / 2
_EPS = 1e-12
PHI_H_SNAP = 1e-6
"""below this sin(theta_h), phi_h is taken as 0"""


def _xp(x: Any) -> Any:
    """The array module of ``x``: numpy, or torch for tensors (torch imported lazily)."""
    if isinstance(x, np.ndarray | float | int):
        return np
    import torch

    if isinstance(x, torch.Tensor):
        return torch
    return np


def _stack(xp: Any, parts: list[Any]) -> Any:
    return xp.stack(parts, -1)


def _clip(xp: Any, x: Any, lo: float, hi: float) -> Any:
    return xp.clip(x, lo, hi)


def normalize(v: Any) -> Any:
    """(..., 3) -> (..., 3) unit vectors; zero vectors stay zero (no NaN)."""
    xp = _xp(v)
    norm = xp.sqrt(xp.sum(v * v, -1))[..., None]
    return v / xp.where(norm > _EPS, norm, xp.ones_like(norm))


def spherical_to_vector(theta: Any, phi: Any) -> Any:
    """Angles (...), radians -> unit vectors (..., 3) in the local frame."""
    xp = _xp(theta)
    st = xp.sin(theta)
    return _stack(xp, [st * xp.cos(phi), st * xp.sin(phi), xp.cos(theta)])


def vector_to_spherical(v: Any) -> tuple[Any, Any]:
    """Unit vectors (..., 3) -> (theta in [0, pi], phi in (-pi, pi]); phi = 0 at the poles."""
    xp = _xp(v)
    theta = xp.arccos(_clip(xp, v[..., 2], -1.0, 1.0))
    phi = xp.arctan2(v[..., 1], v[..., 0])
    return theta, phi


def _rot_z(xp: Any, v: Any, angle: Any) -> Any:
    """Right-handed rotation of (..., 3) vectors about z by ``angle`` (...)."""
    c, s = xp.cos(angle), xp.sin(angle)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return _stack(xp, [c * x - s * y, s * x + c * y, z])


def _rot_y(xp: Any, v: Any, angle: Any) -> Any:
    """Right-handed rotation of (..., 3) vectors about y by ``angle`` (...)."""
    c, s = xp.cos(angle), xp.sin(angle)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return _stack(xp, [c * x + s * z, y, -s * x + c * z])


def half_diff_vectors(wi: Any, wo: Any) -> tuple[Any, Any]:
    """(wi, wo) (..., 3) unit, local frame -> (h, d) (..., 3) unit vectors."""
    xp = _xp(wi)
    s = wi + wo
    norm = xp.sqrt(xp.sum(s * s, -1))[..., None]
    n = xp.zeros_like(s)
    n[..., 2] = 1.0
    h = xp.where(norm > 1e-7, s / xp.where(norm > 1e-7, norm, xp.ones_like(norm)), n)
    theta_h, phi_h = vector_to_spherical(h)
    # phi_h is undefined at h = n: snap it to 0 there so float32 and float64 agree
    sin_h = xp.sqrt(h[..., 0] ** 2 + h[..., 1] ** 2)
    phi_h = xp.where(sin_h > PHI_H_SNAP, phi_h, xp.zeros_like(phi_h))
    d = _rot_y(xp, _rot_z(xp, wi, -phi_h), -theta_h)
    return h, d


def directions_to_angles(wi: Any, wo: Any) -> tuple[Any, Any, Any, Any]:
    """(wi, wo) (..., 3) -> Rusinkiewicz angles (theta_h, phi_h, theta_d, phi_d), radians."""
    h, d = half_diff_vectors(wi, wo)
    theta_h, phi_h = vector_to_spherical(h)
    theta_d, phi_d = vector_to_spherical(d)
    return theta_h, phi_h, theta_d, phi_d


def angles_to_directions(theta_h: Any, phi_h: Any, theta_d: Any, phi_d: Any) -> tuple[Any, Any]:
    """Rusinkiewicz angles (...) -> (wi, wo) (..., 3) unit vectors in the local frame."""
    xp = _xp(theta_h)
    h = spherical_to_vector(theta_h, phi_h)
    d = spherical_to_vector(theta_d, phi_d)
    wi = _rot_z(xp, _rot_y(xp, d, theta_h), phi_h)
    wo = 2.0 * xp.sum(wi * h, -1)[..., None] * h - wi
    return normalize(wi), normalize(wo)


def angles_to_network_input(
    theta_h: Any, phi_h: Any, theta_d: Any, phi_d: Any, anisotropic: bool = False
) -> Any:
    """Rusinkiewicz angles (...) -> network input (..., 6) = (h, d); phi_h used only if aniso."""
    xp = _xp(theta_h)
    h = spherical_to_vector(theta_h, phi_h if anisotropic else xp.zeros_like(phi_h))
    d = spherical_to_vector(theta_d, phi_d)
    return xp.concatenate([h, d], -1) if xp is np else xp.cat([h, d], -1)


def directions_to_network_input(wi: Any, wo: Any, anisotropic: bool = False) -> Any:
    """(wi, wo) (..., 3) -> network input (..., 6) ("hd6" or "hd6-aniso")."""
    xp = _xp(wi)
    h, d = half_diff_vectors(wi, wo)
    if not anisotropic:
        theta_h, _ = vector_to_spherical(h)
        h = spherical_to_vector(theta_h, xp.zeros_like(theta_h))
    return xp.concatenate([h, d], -1) if xp is np else xp.cat([h, d], -1)


def cos_theta_i(theta_h: Any, theta_d: Any, phi_d: Any) -> Any:
    """cos of the incident inclination from Rusinkiewicz angles (...)."""
    xp = _xp(theta_h)
    return xp.cos(theta_d) * xp.cos(theta_h) - xp.sin(theta_d) * xp.cos(phi_d) * xp.sin(theta_h)


def cos_theta_o(theta_h: Any, theta_d: Any, phi_d: Any) -> Any:
    """cos of the outgoing inclination from Rusinkiewicz angles (...)."""
    xp = _xp(theta_h)
    return xp.cos(theta_d) * xp.cos(theta_h) + xp.sin(theta_d) * xp.cos(phi_d) * xp.sin(theta_h)


def reflect(w: Any, n: Any) -> Any:
    """Mirror ``w`` (..., 3) about ``n`` (..., 3): 2 (w.n) n - w."""
    xp = _xp(w)
    return 2.0 * xp.sum(w * n, -1)[..., None] * n - w
