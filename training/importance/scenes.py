"""Test scenes of the sampling benchmark: shading points with their incident radiance.

Every scene is one material seen from a camera, shaded with direct light only (one bounce,
BRDF sampling only, no light sampling: the estimator f cos L / pdf measures the sampler).

``sphere-env``
    ``training.render`` sphere frame (orthographic, unit sphere fills the image) under the
    procedural environment ``training.render.environment_radiance`` (sky, sun lobe, ground).
``veach``
    In the spirit of Veach's multiple-importance-sampling scene: a ground plane z = 0 seen by
    a pinhole camera at (0, -3.2, 1.6) looking at (0, 0.4, 0) (vertical field of view 40 deg),
    four spherical lights at y = 2, z = 1 of radii 0.03, 0.08, 0.2 and 0.5 whose radiance
    scales as 1 / r^2 (equal power), colours from warm to cool, over a dim uniform background
    of radiance 0.03. Pixels that miss the plane are excluded (mask).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import torch
from torch import Tensor

from training.render import environment_radiance, sphere_geometry

LIGHTS = (  # (centre x, y, z), radius, colour
    ((-1.5, 2.0, 1.0), 0.03, (1.0, 0.8, 0.6)),
    ((-0.5, 2.0, 1.0), 0.08, (1.0, 1.0, 0.8)),
    ((0.5, 2.0, 1.0), 0.2, (0.8, 1.0, 1.0)),
    ((1.5, 2.0, 1.0), 0.5, (0.6, 0.8, 1.0)),
)
LIGHT_POWER = 0.08
"""radiance x radius^2 of every light"""
BACKGROUND = 0.03
"""uniform background radiance of the veach scene"""


@dataclass
class Scene:
    """P shading points of an image (height x width)."""

    name: str
    height: int
    width: int
    mask: Tensor  # (height, width) bool: pixels that are shading points
    wo: Tensor  # (P, 3) local view directions
    frame: Tensor  # (P, 3, 3) rows: tangent, bitangent, normal (world)
    position: Tensor  # (P, 3) world
    incident: Callable[[Tensor, Tensor], Tensor]
    """(position (P, 1, 3), world directions (..., P, S, 3)) -> radiance (..., P, S, 3)"""
    light_samplers: list = field(default_factory=list)
    """extra samplers of the reference render (local frame), e.g. cones towards the lights"""

    def to_world(self, local: Tensor) -> Tensor:
        """Local directions (..., P, S, 3) -> world (..., P, S, 3)."""
        return torch.einsum("...psi,pij->...psj", local, self.frame)

    def scatter(self, values: Tensor) -> Tensor:
        """(..., P, 3) -> (..., height, width, 3), black where the mask is False."""
        out = values.new_zeros(*values.shape[:-2], self.height * self.width, 3)
        out[..., self.mask.reshape(-1), :] = values
        return out.reshape(*values.shape[:-2], self.height, self.width, 3)


def sphere_env(size: int) -> Scene:
    geom = sphere_geometry(size)
    frame = torch.stack([geom.tangent, geom.bitangent, geom.normal], -2)
    wo = geom.to_local(torch.tensor([0.0, 0.0, 1.0]))
    return Scene(
        "sphere-env",
        size,
        size,
        geom.mask,
        wo,
        frame,
        geom.normal.clone(),
        lambda pos, w: environment_radiance(w),
    )


def sphere_hit(pos: Tensor, w: Tensor, centre: Tensor, radius: float) -> tuple[Tensor, Tensor]:
    """Rays pos + t w (..., 3) against a sphere: (hit (...), t (...)). Shared by the radiance
    and the cone sampler's pdf so both agree on every direction."""
    oc = pos - centre
    b = (oc * w).sum(-1)
    disc = b * b - ((oc * oc).sum(-1) - radius * radius)
    t = -b - torch.sqrt(disc.clamp(min=0))
    return (disc > 0) & (t > 0), t


def _light_radiance(pos: Tensor, w: Tensor) -> Tensor:
    """Radiance along rays pos + t w (t > 0): the nearest light hit, else the background."""
    out = torch.full_like(w, BACKGROUND)
    best = torch.full(w.shape[:-1], float("inf"), dtype=w.dtype)
    for centre, radius, colour in LIGHTS:
        hit, t = sphere_hit(pos, w, torch.tensor(centre, dtype=w.dtype), radius)
        hit = hit & (t < best)
        best = torch.where(hit, t, best)
        le = torch.tensor(colour, dtype=w.dtype) * (LIGHT_POWER / radius**2)
        out = torch.where(hit[..., None], le.expand_as(w), out)
    return out


def veach(size: int) -> Scene:
    width, height = size, max(8, (size * 3) // 4)
    eye = torch.tensor([0.0, -3.2, 1.6])
    target = torch.tensor([0.0, 0.4, 0.0])
    fwd = (target - eye) / (target - eye).norm()
    right = torch.linalg.cross(fwd, torch.tensor([0.0, 0.0, 1.0]))
    right = right / right.norm()
    up = torch.linalg.cross(right, fwd)
    tan_half = math.tan(math.radians(20.0))
    j = (torch.arange(width) + 0.5) / width * 2 - 1
    i = 1 - (torch.arange(height) + 0.5) / height * 2
    ii, jj = torch.meshgrid(i, j, indexing="ij")
    aspect = width / height
    d = fwd + (jj * tan_half * aspect)[..., None] * right + (ii * tan_half)[..., None] * up
    d = d / d.norm(dim=-1, keepdim=True)
    t = -eye[2] / d[..., 2]
    mask = (d[..., 2] < -1e-4) & (t > 0)
    pos = eye + t[mask][:, None] * d[mask]
    wo_world = -d[mask]
    p = len(pos)
    frame = torch.eye(3).expand(p, 3, 3).clone()  # plane z = 0: local frame = world frame
    cones = [ConeSampler(pos, torch.tensor(c), r) for c, r, _ in LIGHTS]
    return Scene("veach", height, width, mask, wo_world, frame, pos, _incident_veach, cones)


class ConeSampler:
    """Uniform directions in the cone from each shading point towards a spherical light
    (local frame = world frame, as on the veach plane); pdf = 1 / (2 pi (1 - cos theta_max))
    for directions that hit the light. Used for the reference render only."""

    name = "light-cone"

    def __init__(self, position: Tensor, centre: Tensor, radius: float):
        self.position, self.centre, self.radius = position[:, None, :], centre, radius
        d = centre - position  # (P, 3)
        dist = d.norm(dim=-1, keepdim=True)
        self.axis = (d / dist)[:, None, :]  # (P, 1, 3)
        self.cos_max = torch.sqrt((1 - (radius / dist) ** 2).clamp(min=0))[:, None, :]  # (P,1,1)
        ref = torch.where(
            self.axis[..., 2:3].abs() < 0.9,
            torch.tensor([0.0, 0.0, 1.0]),
            torch.tensor([1.0, 0.0, 0.0]),
        )
        t = torch.linalg.cross(ref.expand_as(self.axis), self.axis)
        self.t = t / t.norm(dim=-1, keepdim=True)
        self.b = torch.linalg.cross(self.axis, self.t)

    def sample(self, wo: Tensor, u: Tensor) -> tuple[Tensor, Tensor]:
        cos_t = 1 - u[..., 1:2] * (1 - self.cos_max)
        sin_t = torch.sqrt((1 - cos_t * cos_t).clamp(min=0))
        phi = 2 * math.pi * u[..., 2:3]
        wi = sin_t * (torch.cos(phi) * self.t + torch.sin(phi) * self.b) + cos_t * self.axis
        return wi, self.pdf(wi, wo)

    def pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        # "inside the cone" = "the ray hits the light", tested exactly as the radiance does, so
        # float rounding at the silhouette cannot give a hit direction a pdf without the cone
        inside, _ = sphere_hit(self.position, wi, self.centre.to(wi.dtype), self.radius)
        return inside.to(wi.dtype) / (2 * math.pi * (1 - self.cos_max[..., 0]).clamp(min=1e-12))


def _incident_veach(pos: Tensor, w: Tensor) -> Tensor:
    return _light_radiance(pos[:, None, :].expand_as(w) if pos.dim() == 2 else pos, w)


SCENES = {"sphere-env": sphere_env, "veach": veach}
"""scene name -> builder(size)"""


def make_scene(name: str, size: int) -> Scene:
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; expected one of {sorted(SCENES)}")
    if not 4 <= int(size) <= 1024:
        raise ValueError(f"image size must be in [4, 1024], got {size}")
    return SCENES[name](int(size))
