"""The class behind the ``nbrdf`` Mitsuba BSDF, made once per variant by
``training.importance.mitsuba_plugin.register`` (see its docstring for the properties).

The network (6-21-21-3, input "hd6", ``training.conventions``) runs in Dr.Jit: with constant
weights each weight is a literal of the kernel (zeros skipped); with differentiable weights
(``dr.grad_enabled``) each is gathered from the ``weights`` parameter, so one kernel serves
every optimisation step. In scalar variants the network runs in numpy.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np

from training.importance.samplers import ALPHA_RANGE, EXPONENT_RANGE, W_MAX

WIDTHS = (6, 21, 21, 3)
N_WEIGHTS = sum(a * b + b for a, b in zip(WIDTHS[:-1], WIDTHS[1:]))  # 675


def _load_network(path: str) -> np.ndarray:
    from training.formats import load_weights

    w = load_weights(Path(path))
    if w.anisotropic:
        raise ValueError(f"{path}: the nbrdf Mitsuba plugin supports isotropic networks only")
    if w.hidden != WIDTHS[1:-1]:
        raise ValueError(f"{path}: the nbrdf Mitsuba plugin needs 6-21-21-3, got {w.hidden}")
    return w.flat()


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


def _offsets() -> list[tuple[int, int, int, int]]:
    """(weight offset, bias offset, n_out, n_in) per layer in the flat order of training.weights."""
    out, pos = [], 0
    for a, b in zip(WIDTHS[:-1], WIDTHS[1:]):
        out.append((pos, pos + a * b, b, a))
        pos += a * b + b
    return out


def _latent_from_props(props) -> tuple[np.ndarray, object]:
    """(latent (32,), the bundle) for a BSDF given "material" or "latent" (+ "bundle")."""
    from training.bundle import load_bundle

    bundle = load_bundle(Path(str(props["bundle"])) if "bundle" in props else None)
    if "material" in props:
        return bundle.material(str(props["material"])).latent.astype(np.float32), bundle
    z = props["latent"]
    z = np.array([float(t) for t in z.replace(",", " ").split()]) if isinstance(z, str) else z
    z = np.asarray(z, np.float32).ravel()
    if z.size != bundle.latent_dim or not np.all(np.isfinite(z)):
        raise ValueError(f"nbrdf plugin: 'latent' needs {bundle.latent_dim} finite values")
    return z, bundle


def make_bsdf_class(mi):
    import drjit as dr

    scalar = mi.variant().startswith("scalar")
    FloatX = dr.scalar.ArrayXf if scalar else mi.Float  # a dynamic array in every variant
    GLOSSY = mi.BSDFFlags.GlossyReflection
    offsets = _offsets()

    class NBRDFBsdf(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self._decoder = None
            self._latent = None
            if "filename" in props:
                flat = _load_network(str(props["filename"]))
            elif "material" in props or "latent" in props:
                z, bundle = _latent_from_props(props)
                flat = bundle.decode(z[None])[0]
                self._decoder = copy.deepcopy(bundle.model).eval().requires_grad_(False)
                self._latent = FloatX(z)
            else:
                raise ValueError(
                    "nbrdf plugin needs a 'filename' (.nbrdf.json, .nbrdf.bin, .h5), "
                    "a bundle 'material' name or a 'latent'"
                )
            self.model, shape, weight = _sampling_params(props)
            lo, hi = EXPONENT_RANGE if self.model == "phong" else ALPHA_RANGE
            self.shape = float(np.clip(shape, lo, hi))
            self.weight = 0.0 if self.model == "cosine" else float(np.clip(weight, 0.0, W_MAX))
            flags = GLOSSY | mi.BSDFFlags.FrontSide | mi.BSDFFlags.NonSymmetric
            self.m_components = [flags]
            self.m_flags = flags
            self._set_weights(FloatX(np.asarray(flat, np.float32)))

        def _set_weights(self, flat):
            flat = flat.array if dr.is_tensor_v(flat) else flat
            if dr.width(flat) != N_WEIGHTS:
                raise ValueError(f"nbrdf plugin: 'weights' needs {N_WEIGHTS} values")
            self._flat = flat
            # constant weights become literals of the kernel; differentiable ones are gathered
            self._const = None if (not scalar and dr.grad_enabled(flat)) else np.array(flat)

        # --- network -------------------------------------------------------------------
        def _mlp(self, x):
            """hd6 input (x[1] = sin phi_h = 0 dropped: isotropic) -> 3 raw outputs."""
            if scalar:
                y = np.array([0.0 if v is None else float(v) for v in x])
                for j, (w0, b0, n_out, n_in) in enumerate(offsets):
                    W = self._const[w0 : w0 + n_out * n_in].reshape(n_out, n_in)
                    y = W @ y + self._const[b0 : b0 + n_out]
                    y = np.maximum(y, 0.0) if j < len(offsets) - 1 else y
                return [float(v) for v in y]
            const = self._const
            if const is None:
                flat = self._flat
                coef = [dr.gather(mi.Float, flat, i) for i in range(N_WEIGHTS)]
            else:
                coef = [float(c) for c in const]
            for j, (w0, b0, n_out, n_in) in enumerate(offsets):
                out = []
                for r in range(n_out):
                    acc = coef[b0 + r]
                    acc = mi.Float(acc) if const is not None else acc
                    for c in range(n_in):
                        w = coef[w0 + r * n_in + c]
                        if x[c] is None or (const is not None and w == 0.0):
                            continue
                        acc = dr.fma(x[c], w, acc)
                    out.append(dr.maximum(acc, 0.0) if j < len(offsets) - 1 else acc)
                x = out
            return x

        def _fr(self, wl, wv):
            """f_r (no cosine) for light direction wl (our wi) and view wv (our wo)."""
            h = dr.normalize(wl + wv)
            sin_h = dr.sqrt(dr.maximum(h.x * h.x + h.y * h.y, 0.0))
            snap = sin_h > 1e-6
            inv = dr.select(snap, dr.rcp(dr.maximum(sin_h, 1e-30)), 0.0)
            cphi = dr.select(snap, h.x * inv, 1.0)
            sphi = dr.select(snap, h.y * inv, 0.0)
            # d = R_y(-theta_h) R_z(-phi_h) wi
            x1 = cphi * wl.x + sphi * wl.y
            y1 = cphi * wl.y - sphi * wl.x
            ct, st = h.z, sin_h
            x = [st, None, ct, ct * x1 - st * wl.z, y1, st * x1 + ct * wl.z]
            f = [dr.maximum(dr.exp(v) - 1.0, 0.0) for v in self._mlp(x)]
            return mi.Color3f(f[0], f[1], f[2])

        def _fr_ctx(self, ctx, wo, wi):
            """f_r for Mitsuba's (si.wi, wo) under ctx.mode: radiance mode looks from si.wi,
            importance mode (light tracing) from wo."""
            if ctx.mode == mi.TransportMode.Importance:
                return self._fr(wi, wo)
            return self._fr(wo, wi)

        # --- sampling densities --------------------------------------------------------
        def _lobe_pdf(self, wl, wv):
            s = wl + wv
            norm = dr.maximum(dr.norm(s), 1e-12)
            hz = s.z / norm
            if self.model == "phong":
                n = self.shape
                dens = (n + 1) / (2 * math.pi) * dr.power(dr.maximum(hz, 1e-30), n)
                return dens / (2 * norm)
            a2 = self.shape * self.shape
            d = a2 / (math.pi * dr.square(hz * hz * (a2 - 1) + 1))
            woz = dr.maximum(wv.z, 1e-7)
            dens = d / (2 * (woz + dr.sqrt(a2 + (1 - a2) * woz * woz)))
            return dr.select(hz > 0, dens, 0.0)

        def _pdf(self, wl, wv):
            cos_pdf = dr.maximum(wl.z, 0.0) * (1 / math.pi)
            if self.weight == 0.0:
                return cos_pdf
            return self.weight * self._lobe_pdf(wl, wv) + (1 - self.weight) * cos_pdf

        def _lobe_sample(self, wv, u):
            if self.model == "phong":
                cos_t = dr.power(dr.maximum(u.x, 1e-30), 1 / (self.shape + 1))
                sin_t = dr.safe_sqrt(1 - cos_t * cos_t)
                sp, cp = dr.sincos(2 * math.pi * u.y)
                h = mi.Vector3f(sin_t * cp, sin_t * sp, cos_t)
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
                sp, cp = dr.sincos(2 * math.pi * u.y)
                p1, p2 = r * cp, r * sp
                sw = 0.5 * (1 + vh.z)
                p2 = (1 - sw) * dr.safe_sqrt(1 - p1 * p1) + sw * p2
                p3 = dr.safe_sqrt(1 - p1 * p1 - p2 * p2)
                nh = p1 * t1 + p2 * t2 + p3 * vh
                h = dr.normalize(mi.Vector3f(a * nh.x, a * nh.y, dr.maximum(nh.z, 0.0)))
            return 2 * dr.dot(wv, h) * h - wv

        # --- Mitsuba interface ---------------------------------------------------------
        def sample(self, ctx, si, sample1, sample2, active=True):
            bs = dr.zeros(mi.BSDFSample3f)
            if not ctx.is_enabled(GLOSSY, 0):
                return bs, mi.Color3f(0.0)
            wv = si.wi
            cosine = mi.warp.square_to_cosine_hemisphere(sample2)
            if self.weight > 0.0:
                wl = dr.select(sample1 < self.weight, self._lobe_sample(wv, sample2), cosine)
            else:
                wl = cosine
            pdf = self._pdf(wl, wv)
            ok = active & (wv.z > 0) & (wl.z > 0) & (pdf > 0)
            bs.wo = wl
            bs.pdf = dr.select(ok, pdf, 0.0)
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+GLOSSY)
            bs.sampled_component = mi.UInt32(0)
            value = self._fr_ctx(ctx, wl, wv) * (wl.z / dr.maximum(pdf, 1e-30))
            return bs, dr.select(ok, value, 0.0)

        def eval(self, ctx, si, wo, active=True):
            if not ctx.is_enabled(GLOSSY, 0):
                return mi.Color3f(0.0)
            ok = active & (si.wi.z > 0) & (wo.z > 0)
            return dr.select(ok, self._fr_ctx(ctx, wo, si.wi) * wo.z, 0.0)

        def pdf(self, ctx, si, wo, active=True):
            if not ctx.is_enabled(GLOSSY, 0):
                return mi.Float(0.0)
            ok = active & (si.wi.z > 0) & (wo.z > 0)
            return dr.select(ok, self._pdf(wo, si.wi), 0.0)

        def eval_pdf(self, ctx, si, wo, active=True):
            return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

        def traverse(self, callback):
            flags = mi.ParamFlags.NonDifferentiable if scalar else mi.ParamFlags.Differentiable
            callback.put("weights", self._flat, flags)
            if self._latent is not None:
                callback.put("latent", self._latent, flags)

        def parameters_changed(self, keys=()):
            if self._latent is not None and ("latent" in keys or not keys):
                z = self._latent
                self._latent = z.array if dr.is_tensor_v(z) else z
                self._set_weights(self._decode(self._latent))
            elif "weights" in keys:
                self._set_weights(self._flat)

        def _decode(self, z):
            """latent (32) -> weights (675), through the torch decoder, differentiably."""
            import torch

            model = self._decoder
            if scalar or not dr.grad_enabled(z):
                with torch.no_grad():
                    t = torch.from_numpy(np.array(z, np.float32)[None])
                    return FloatX(model.decode(t)[0].numpy())

            @dr.wrap(source="drjit", target="torch")
            def decode(t):
                return model.decode(t[None])[0]

            return decode(z)

        def to_string(self):
            src = "latent" if self._latent is not None else "file"
            return (
                f"NBRDFBsdf[model={self.model}, shape={self.shape}, weight={self.weight}, "
                f"weights from {src}]"
            )

    return NBRDFBsdf
