"""Analytic BRDFs behind the ``BRDF`` protocol, for numpy arrays and torch tensors alike.

Conventions of ``training.conventions`` (n = +z, wi to the light, wo to the viewer, f_r without
the cosine, 0 where wi.z <= 0 or wo.z <= 0); h = normalize(wi + wo), cos_d = wi.h.
The formulas are pure functions ``*_fr(wi, wo, *params)``, in torch if any argument is a tensor
(differentiable w.r.t. the parameters, for torch optimisers), else numpy. Scalar parameters
broadcast against (...), rgb ones against (..., 3). Intermediates stay finite also where the
result is masked to 0 (z = 0, below the horizon, wi = -wo), so gradients never become NaN.
Frozen dataclasses hold validated floats; ``parse_spec`` builds them from strings.

Models (kd: Lambert diffuse albedo; ks: Schlick F0 for the microfacet models)
  lambert        f = albedo / pi
  blinn-phong    f = kd/pi + ks (n+2)/(2 pi) cos(theta_h)^n. (n+2)/(2 pi) normalises the
                 lobe as a half-vector distribution: its integral times cos(theta_h) over the
                 hemisphere of h is 1 (the microfacet-D normalisation). It is *not* the
                 BRDF-albedo normalisation: without the 1/(4 cos_i cos_o) Jacobian the specular
                 albedo reaches ~4 ks for sharp lobes at normal incidence.
  ggx            f = kd/pi + D F G2 / (4 cos_i cos_o), Trowbridge-Reitz D, Smith
                 *height-correlated* G2 = 1 / (1 + Lambda(wi) + Lambda(wo)) (Heitz 2014).
  cook-torrance  as ggx with Beckmann D (roughness m) and *separable* Smith-Beckmann
                 G = G1(wi) G1(wo), G1 by the rational approximation of Walter et al. 2007.
  aniso-ggx      ggx with alpha_x along the tangent x and alpha_y along the bitangent y,
                 height-correlated anisotropic Smith G2.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from training.conventions import _xp
from training.messages import quoted

_EPS = 1e-12
_PI = math.pi


def _prep(wi: Any, wo: Any, *params: Any) -> tuple[Any, Any, Any, list[Any]]:
    """Common array module and float dtype for directions and parameters."""
    args = (wi, wo, *params)
    tensors = [a for a in args if _xp(a) is not np]
    if not tensors:
        dt = np.result_type(np.asarray(wi).dtype, np.asarray(wo).dtype, np.float32)
        wi, wo, *params = (np.asarray(a, dtype=dt) for a in args)
        return np, wi, wo, params
    import torch

    floats = [t for t in tensors if t.is_floating_point()]
    dt = floats[0].dtype if floats else torch.get_default_dtype()
    dev = tensors[0].device
    out = [torch.as_tensor(a, dtype=dt, device=dev) for a in args]
    return torch, out[0], out[1], out[2:]


def _dot(a: Any, b: Any) -> Any:
    return (a * b).sum(-1)


def _half(wi: Any, wo: Any) -> Any:
    """normalize(wi + wo); the normal where wi = -wo."""
    xp = _xp(wi)
    s = wi + wo
    norm = xp.sqrt(_dot(s, s))[..., None]
    ok = norm > 1e-7
    n = xp.zeros_like(s)
    n[..., 2] = 1.0
    return xp.where(ok, s / xp.where(ok, norm, xp.ones_like(norm)), n)


def _cos(w: Any) -> Any:
    """w.z clamped to [eps, 1], safe to divide by (masked points are zeroed later)."""
    return w[..., 2].clip(min=_EPS, max=1.0)


def _finish(wi: Any, wo: Any, val: Any) -> Any:
    xp = _xp(val)
    val = val * xp.ones_like(wi)  # broadcast to (..., 3)
    ok = ((wi[..., 2] > 0) & (wo[..., 2] > 0))[..., None]
    return xp.where(ok, val, xp.zeros_like(val))


def schlick_fresnel(cos_d: Any, f0: Any) -> Any:
    """(...), rgb F0 -> (..., 3): F0 + (1 - F0) (1 - cos_d)^5."""
    return f0 + (1.0 - f0) * ((1.0 - cos_d.clip(min=0.0, max=1.0)) ** 5)[..., None]


def ggx_d(h: Any, alpha: Any) -> Any:
    """Trowbridge-Reitz (GGX) normal distribution, (..., 3) -> (...); 0 for h.z <= 0."""
    xp, a2 = _xp(h), alpha * alpha
    t = h[..., 2] ** 2 * (a2 - 1.0) + 1.0  # >= min(1, alpha^2) > 0
    d = a2 / (_PI * t * t)
    return xp.where(h[..., 2] > 0, d, xp.zeros_like(d))


def aniso_ggx_d(h: Any, alpha_x: Any, alpha_y: Any) -> Any:
    """Anisotropic GGX distribution, alpha_x along x, alpha_y along y; 0 for h.z <= 0."""
    xp = _xp(h)
    hx, hy = h[..., 0] / alpha_x, h[..., 1] / alpha_y
    t = (hx * hx + hy * hy + h[..., 2] ** 2).clip(min=_EPS)
    d = 1.0 / (_PI * alpha_x * alpha_y * t * t)
    return xp.where(h[..., 2] > 0, d, xp.zeros_like(d))


def beckmann_d(h: Any, m: Any) -> Any:
    """Beckmann distribution exp(-tan^2/m^2) / (pi m^2 cos^4); 0 for h.z <= 0."""
    xp = _xp(h)
    c2 = h[..., 2].clip(min=1e-6) ** 2  # smaller cos gives exp(-1e12/m^2) = 0 anyway
    d = xp.exp(-(1.0 - c2) / (c2 * m * m)) / (_PI * m * m * c2 * c2)
    return xp.where(h[..., 2] > 0, d, xp.zeros_like(d))


def smith_beckmann_g1(c: Any, m: Any) -> Any:
    """Smith G1 for Beckmann, Walter et al. 2007 rational fit; c = cos(theta) clamped > 0."""
    xp = _xp(c)
    s = xp.sqrt((1.0 - c * c).clip(min=_EPS * _EPS))
    a = c / (m * s)
    ar = a.clip(max=1.6)
    g = (3.535 * ar + 2.181 * ar * ar) / (1.0 + 2.276 * ar + 2.577 * ar * ar)
    return xp.where(a < 1.6, g, xp.ones_like(g))


def lambert_fr(wi: Any, wo: Any, albedo: Any) -> Any:
    xp, wi, wo, (albedo,) = _prep(wi, wo, albedo)
    return _finish(wi, wo, albedo / _PI)


def blinn_phong_fr(wi: Any, wo: Any, n: Any, kd: Any, ks: Any) -> Any:
    xp, wi, wo, (n, kd, ks) = _prep(wi, wo, n, kd, ks)
    c = _cos(_half(wi, wo))  # > 0 so c**n has a finite derivative in n
    lobe = (n + 2.0) / (2.0 * _PI) * c**n
    return _finish(wi, wo, kd / _PI + ks * lobe[..., None])


def ggx_fr(wi: Any, wo: Any, alpha: Any, kd: Any, ks: Any) -> Any:
    xp, wi, wo, (alpha, kd, ks) = _prep(wi, wo, alpha, kd, ks)
    h, ci, co, a2 = _half(wi, wo), _cos(wi), _cos(wo), alpha * alpha
    # G2 / (4 cos_i cos_o) with Lambda(w) = (sqrt(1 + a^2 tan^2) - 1) / 2, multiplied out
    vis = 0.5 / (co * xp.sqrt(ci * ci * (1 - a2) + a2) + ci * xp.sqrt(co * co * (1 - a2) + a2))
    spec = (ggx_d(h, alpha) * vis)[..., None] * schlick_fresnel(_dot(wi, h), ks)
    return _finish(wi, wo, kd / _PI + spec)


def aniso_ggx_fr(wi: Any, wo: Any, alpha_x: Any, alpha_y: Any, kd: Any, ks: Any) -> Any:
    xp, wi, wo, (ax, ay, kd, ks) = _prep(wi, wo, alpha_x, alpha_y, kd, ks)
    h, ci, co = _half(wi, wo), _cos(wi), _cos(wo)

    def root(w: Any, c: Any) -> Any:  # cos * sqrt(1 + (ax^2 x^2 + ay^2 y^2) / z^2)
        return xp.sqrt(c * c + (ax * w[..., 0]) ** 2 + (ay * w[..., 1]) ** 2)

    vis = 0.5 / (co * root(wi, ci) + ci * root(wo, co))
    spec = (aniso_ggx_d(h, ax, ay) * vis)[..., None] * schlick_fresnel(_dot(wi, h), ks)
    return _finish(wi, wo, kd / _PI + spec)


def cook_torrance_fr(wi: Any, wo: Any, m: Any, kd: Any, ks: Any) -> Any:
    xp, wi, wo, (m, kd, ks) = _prep(wi, wo, m, kd, ks)
    h, ci, co = _half(wi, wo), _cos(wi), _cos(wo)
    g = smith_beckmann_g1(ci, m) * smith_beckmann_g1(co, m)
    spec = (beckmann_d(h, m) * g / (4.0 * ci * co))[..., None] * schlick_fresnel(_dot(wi, h), ks)
    return _finish(wi, wo, kd / _PI + spec)


# ---- dataclass wrappers and the spec parser --------------------------------------------------

_RGB_KEYS = frozenset({"albedo", "kd", "ks"})
_RULES = {  # rule -> (predicate, description)
    ">0": (lambda v: v > 0, "> 0"),
    ">=0": (lambda v: v >= 0, ">= 0"),
    "01": (lambda v: 0 <= v <= 1, "in [0, 1]"),
}


def _fmt(x: float) -> str:
    s = repr(float(x))
    return s[:-2] if s.endswith(".0") else s


class AnalyticBRDF:
    """Base of the analytic models: validation, ``params()``, ``spec()``, ``name``, ``fr``."""

    model: ClassVar[str]
    rules: ClassVar[dict[str, str]]  # key -> rule in _RULES, in canonical order
    anisotropic: ClassVar[bool] = False
    _fn: ClassVar[Any]

    def __post_init__(self) -> None:
        for key, rule in self.rules.items():
            v = getattr(self, key)
            rgb = key in _RGB_KEYS
            vals = tuple(float(x) for x in np.ravel(v))
            vals = vals * 3 if rgb and len(vals) == 1 else vals
            if len(vals) != (3 if rgb else 1):
                want = "1 or 3 values" if rgb else "one number"
                raise ValueError(f"{self.model}: {key} needs {want}, got {quoted(v)}")
            ok, desc = _RULES[rule]
            for x in vals:
                if not math.isfinite(x) or not ok(x):
                    raise ValueError(f"{self.model}: {key} must be finite and {desc}, got {x!r}")
            object.__setattr__(self, key, vals if rgb else vals[0])

    def params(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}  # type: ignore[arg-type]

    def spec(self) -> str:
        parts = []
        for key, v in self.params().items():
            vals = v if isinstance(v, tuple) and len(set(v)) > 1 else np.ravel(v)[:1]
            parts.append(f"{key}=" + "/".join(_fmt(x) for x in vals))
        return f"{self.model}:" + ",".join(parts)

    @property
    def name(self) -> str:
        return self.spec()

    def fr(self, wi: Any, wo: Any) -> Any:
        """(..., 3), (..., 3) numpy or torch -> (..., 3) f_r of the same kind, no cosine."""
        return type(self)._fn(wi, wo, *self.params().values())


MODELS: dict[str, type[AnalyticBRDF]] = {}


def _register(model: str, fn: Any, **rules: str) -> Any:
    """Class decorator: model name, pure function and per-key validation rules (_RULES)."""

    def deco(cls: type[AnalyticBRDF]) -> type[AnalyticBRDF]:
        cls.model, cls.rules, cls._fn = model, rules, staticmethod(fn)
        MODELS[model] = cls
        return cls

    return deco


@_register("lambert", lambert_fr, albedo="01")
@dataclass(frozen=True)
class Lambert(AnalyticBRDF):
    albedo: Any = 0.5


@_register("blinn-phong", blinn_phong_fr, n=">=0", kd="01", ks=">=0")
@dataclass(frozen=True)
class BlinnPhong(AnalyticBRDF):
    n: float = 50.0
    kd: Any = 0.5
    ks: Any = 0.04


@_register("ggx", ggx_fr, alpha=">0", kd="01", ks="01")
@dataclass(frozen=True)
class GGX(AnalyticBRDF):
    alpha: float = 0.1
    kd: Any = 0.5
    ks: Any = 0.04


@_register("cook-torrance", cook_torrance_fr, m=">0", kd="01", ks="01")
@dataclass(frozen=True)
class CookTorrance(AnalyticBRDF):
    m: float = 0.1
    kd: Any = 0.5
    ks: Any = 0.04


@_register("aniso-ggx", aniso_ggx_fr, alpha_x=">0", alpha_y=">0", kd="01", ks="01")
@dataclass(frozen=True)
class AnisoGGX(AnalyticBRDF):
    alpha_x: float = 0.05
    alpha_y: float = 0.3
    kd: Any = 0.5
    ks: Any = 0.04
    anisotropic = True


_NUMBER = re.compile(r"-?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
"""a plain decimal number: no sign but minus, no underscores, no inf or nan, no spaces"""


def _number(model: str, key: str, text: str) -> float:
    if not _NUMBER.fullmatch(text):
        raise ValueError(f"{model}: {key}={quoted(text)} is not a number (or a/b/c)")
    return float(text)


def parse_spec(spec: str) -> AnalyticBRDF:
    """``model:key=value,...``; rgb values as ``a/b/c`` or one scalar; keys not given take the
    model's defaults, but at least one must be given.

    E.g. ``ggx:alpha=0.1,kd=0.2/0.1/0.05,ks=0.8``. Raises ValueError naming the bad part
    (quoting at most a short prefix of it).
    """
    model, colon, body = spec.strip().partition(":")
    model = model.strip().lower()
    if model not in MODELS:
        raise ValueError(f"unknown BRDF model {quoted(model)}; known: {', '.join(MODELS)}")
    cls = MODELS[model]
    example = cls().spec()
    if not body.strip():
        raise ValueError(f"{model}: give its parameters, e.g. {example}")
    kwargs: dict[str, Any] = {}
    for item in (s.strip() for s in body.split(",")):
        if not item:
            raise ValueError(f"{model}: empty parameter in {quoted(spec)} (e.g. {example})")
        key, eq, val = (s.strip() for s in item.partition("="))
        key = key.lower()
        if not eq:
            raise ValueError(f"{model}: expected key=value, got {quoted(item)}")
        if key not in cls.rules:
            raise ValueError(f"{model}: unknown key {quoted(key)}; allowed: {', '.join(cls.rules)}")
        if key in kwargs:
            raise ValueError(f"{model}: key {key!r} given twice")
        nums = tuple(_number(model, key, p.strip()) for p in val.split("/"))
        kwargs[key] = nums[0] if len(nums) == 1 else nums
    return cls(**kwargs)
