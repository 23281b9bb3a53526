"""A Mitsuba 3 BSDF plugin ``nbrdf``: evaluates an NBRDF (``.nbrdf.json``) with Dr.Jit and
importance-samples it with a Blinn-Phong or GGX mixture (``training.importance.samplers``).

Usage::

    from training.importance.mitsuba_plugin import register
    mi = register()                       # sets the variant (llvm_ad_rgb, else scalar_rgb)
    bsdf = mi.load_dict({"type": "nbrdf", "filename": "gold.nbrdf.json",
                         "model": "phong", "exponent": 27.0, "weight": 0.7})
    # or "sampling": "gold.sampling.json" (a document of training.importance.schema)

Conventions: Mitsuba's ``si.wi`` (towards the viewer) is this project's ``wo`` and Mitsuba's
``wo`` (towards the light) our ``wi`` (``training.formats.rgl``); ``eval`` returns f_r cos,
``sample`` returns (BSDFSample3f, f_r cos / pdf). Front side only, isotropic networks only.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from training.importance.samplers import ALPHA_RANGE, EXPONENT_RANGE, W_MAX

_REGISTERED: set[str] = set()


def _load_network(path: str):
    from training.formats import load_weights

    w = load_weights(Path(path))
    if w.anisotropic:
        raise ValueError(f"{path}: the nbrdf Mitsuba plugin supports isotropic networks only")
    return w


def _sampling_params(props) -> tuple[str, float, float]:
    """(model, shape, weight) from a 'sampling' document or explicit properties."""

    def get(key, default):
        return props[key] if (key in props) else default

    if "sampling" in props:
        from training.importance.schema import validate_document

        doc = json.loads(Path(str(props["sampling"])).read_text())
        validate_document(doc)
        model = doc["model"]
        p = doc["parameters"]
        shape = p["exponent"] if model == "phong" else p["alpha"]
        return model, float(shape), float(p["weight"])
    model = str(get("model", "phong"))
    if model not in ("phong", "ggx", "cosine"):
        raise ValueError(f"nbrdf plugin: model must be phong, ggx or cosine, got {model!r}")
    shape = float(get("exponent", 20.0)) if model == "phong" else float(get("alpha", 0.2))
    return model, shape, float(get("weight", 0.5))


def register():
    """Register the ``nbrdf`` BSDF with Mitsuba for the current variant; returns ``mi``."""
    from training.formats.rgl import mitsuba_module

    mi = mitsuba_module()
    if mi.variant() in _REGISTERED:
        return mi
    import drjit as dr

    class NBRDFBsdf(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            if "filename" not in props:
                raise ValueError("nbrdf plugin needs a 'filename' (.nbrdf.json, .nbrdf.bin, .h5)")
            w = _load_network(str(props["filename"]))
            self.layers = [
                (np.asarray(W, np.float64), np.asarray(b, np.float64)) for W, b in w.layers
            ]
            self.model, shape, weight = _sampling_params(props)
            lo, hi = EXPONENT_RANGE if self.model == "phong" else ALPHA_RANGE
            self.shape = float(np.clip(shape, lo, hi))
            self.weight = 0.0 if self.model == "cosine" else float(np.clip(weight, 0.0, W_MAX))
            flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            self.m_components = [flags]
            self.m_flags = flags

        # --- network -------------------------------------------------------------------
        def _fr(self, wl, wv):
            """f_r for light direction wl (our wi) and view wv (our wo), Color3f."""
            s = wl + wv
            h = dr.normalize(s)
            sin_h = dr.sqrt(dr.maximum(h.x * h.x + h.y * h.y, 0.0))
            snap = sin_h > 1e-6
            inv = dr.select(snap, 1.0 / dr.maximum(sin_h, 1e-30), 0.0)
            cphi = dr.select(snap, h.x * inv, 1.0)
            sphi = dr.select(snap, h.y * inv, 0.0)
            # d = R_y(-theta_h) R_z(-phi_h) wi
            x1 = cphi * wl.x + sphi * wl.y
            y1 = -sphi * wl.x + cphi * wl.y
            z1 = wl.z
            ct, st = h.z, sin_h
            d = [ct * x1 - st * z1, y1, st * x1 + ct * z1]
            x = [st, mi.Float(0.0) * st, ct] + d
            for j, (W, b) in enumerate(self.layers):
                out = []
                for r in range(W.shape[0]):
                    acc = mi.Float(float(b[r]))
                    for c in range(W.shape[1]):
                        if W[r, c] != 0.0:
                            acc = dr.fma(x[c], float(W[r, c]), acc)
                    if j < len(self.layers) - 1:
                        acc = dr.maximum(acc, 0.0)
                    out.append(acc)
                x = out
            f = [dr.maximum(dr.exp(v) - 1.0, 0.0) for v in x]
            return mi.Color3f(f[0], f[1], f[2])

        # --- sampling densities --------------------------------------------------------
        def _lobe_pdf(self, wl, wv):
            s = wl + wv
            norm = dr.maximum(dr.norm(s), 1e-12)
            hz = s.z / norm
            if self.model == "phong":
                n = self.shape
                dens = (n + 1) * dr.exp(n * dr.log(dr.maximum(dr.abs(hz), 1e-30))) / (2 * math.pi)
                return dens / (2 * norm)
            a2 = self.shape * self.shape
            d = a2 / (math.pi * dr.square(hz * hz * (a2 - 1) + 1))
            woz = dr.maximum(wv.z, 1e-7)
            dens = d / (2 * (woz + dr.sqrt(a2 + (1 - a2) * woz * woz)))
            return dr.select(hz > 0, dens, 0.0)

        def _pdf(self, wl, wv):
            cos_pdf = dr.maximum(wl.z, 0.0) / math.pi
            if self.weight == 0.0:
                return cos_pdf
            return self.weight * self._lobe_pdf(wl, wv) + (1 - self.weight) * cos_pdf

        def _lobe_sample(self, wv, u):
            if self.model == "phong":
                cos_t = dr.exp(dr.log(dr.maximum(u.x, 1e-30)) / (self.shape + 1))
                sin_t = dr.sqrt(dr.maximum(1 - cos_t * cos_t, 0.0))
                phi = 2 * math.pi * u.y
                h = mi.Vector3f(sin_t * dr.cos(phi), sin_t * dr.sin(phi), cos_t)
            else:
                a = self.shape
                vh = dr.normalize(mi.Vector3f(a * wv.x, a * wv.y, dr.maximum(wv.z, 1e-7)))
                lensq = vh.x * vh.x + vh.y * vh.y
                has = lensq > 1e-14
                inv = dr.rsqrt(dr.maximum(lensq, 1e-30))
                t1 = mi.Vector3f(
                    dr.select(has, -vh.y * inv, 1.0), dr.select(has, vh.x * inv, 0.0), 0.0
                )
                t2 = dr.cross(vh, t1)
                r = dr.sqrt(u.x)
                phi = 2 * math.pi * u.y
                p1, p2 = r * dr.cos(phi), r * dr.sin(phi)
                sw = 0.5 * (1 + vh.z)
                p2 = (1 - sw) * dr.sqrt(dr.maximum(1 - p1 * p1, 0.0)) + sw * p2
                p3 = dr.sqrt(dr.maximum(1 - p1 * p1 - p2 * p2, 0.0))
                nh = p1 * t1 + p2 * t2 + p3 * vh
                h = dr.normalize(mi.Vector3f(a * nh.x, a * nh.y, dr.maximum(nh.z, 0.0)))
            return 2 * dr.dot(wv, h) * h - wv

        # --- Mitsuba interface ---------------------------------------------------------
        def sample(self, ctx, si, sample1, sample2, active=True):
            wv = si.wi
            cosine = mi.warp.square_to_cosine_hemisphere(sample2)
            if self.weight > 0.0:
                wl = dr.select(sample1 < self.weight, self._lobe_sample(wv, sample2), cosine)
            else:
                wl = cosine
            pdf = self._pdf(wl, wv)
            ok = active & (wv.z > 0) & (wl.z > 0) & (pdf > 0)
            bs = dr.zeros(mi.BSDFSample3f)
            bs.wo = wl
            bs.pdf = dr.select(ok, pdf, 0.0)
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
            bs.sampled_component = mi.UInt32(0)
            value = self._fr(wl, wv) * (wl.z / dr.maximum(pdf, 1e-30))
            return bs, dr.select(ok, value, 0.0)

        def eval(self, ctx, si, wo, active=True):
            ok = active & (si.wi.z > 0) & (wo.z > 0)
            return dr.select(ok, self._fr(wo, si.wi) * wo.z, 0.0)

        def pdf(self, ctx, si, wo, active=True):
            ok = active & (si.wi.z > 0) & (wo.z > 0)
            return dr.select(ok, self._pdf(wo, si.wi), 0.0)

        def eval_pdf(self, ctx, si, wo, active=True):
            return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

        def traverse(self, callback):
            pass

        def parameters_changed(self, keys):
            pass

        def to_string(self):
            return f"NBRDFBsdf[model={self.model}, shape={self.shape}, weight={self.weight}]"

    mi.register_bsdf("nbrdf", lambda props: NBRDFBsdf(props))
    _REGISTERED.add(mi.variant())
    return mi
