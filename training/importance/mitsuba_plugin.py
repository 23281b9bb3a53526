"""A Mitsuba 3 BSDF plugin ``nbrdf``: evaluates an NBRDF (``.nbrdf.json``, or a latent decoded
by the bundle's autoencoder) with Dr.Jit and importance-samples it with a Blinn-Phong or GGX
mixture (``training.importance.samplers``).

Usage::

    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")         # any RGB variant: scalar_rgb, llvm_ad_rgb, cuda_ad_rgb
    from training.importance.mitsuba_plugin import register
    register()                            # keeps the variant; sets llvm_ad_rgb only if none is
    bsdf = mi.load_dict({"type": "nbrdf", "filename": "gold.nbrdf.json",
                         "model": "phong", "exponent": 27.0, "weight": 0.7})
    # or "sampling": "gold.sampling.json" (a document of training.importance.schema);
    # or, instead of "filename", "material": a bundle material name, or "latent": mi.Float(32)

Parameters (``mi.traverse``): ``weights`` (675 flat weights, documented order of
``training.weights``) and, for a BSDF made from a latent, ``latent`` (32); both differentiable
in the ``_ad_`` variants. Changing ``latent`` decodes it again through the torch decoder,
differentiably (``dr.wrap``), so ``dr.grad`` reaches the latent from a ``prb`` render.

Conventions: Mitsuba's ``si.wi`` (towards the viewer) is this project's ``wo`` and Mitsuba's
``wo`` (towards the light) our ``wi`` (``training.formats.rgl``); with
``ctx.mode == TransportMode.Importance`` the two swap (the network is not exactly reciprocal).
``eval`` returns f_r cos, ``sample`` returns (BSDFSample3f, f_r cos / pdf). One component,
glossy reflection, front side only, isotropic networks only.
"""

from __future__ import annotations

import os

_REGISTERED: set[str] = set()
DEFAULT_VARIANT = "llvm_ad_rgb"
"""set by ``register`` only when no variant is set (``scalar_rgb`` if LLVM is missing)"""


def _mitsuba():
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        from training.formats.rgl import LLVM_PATHS

        for p in LLVM_PATHS:
            if os.path.exists(p):
                os.environ["DRJIT_LIBLLVM_PATH"] = p
                break
    import mitsuba as mi

    return mi


def register():
    """Register the ``nbrdf`` BSDF for the variant the caller has set and return ``mi``.

    Never changes a variant that is set; with none set, sets ``llvm_ad_rgb`` (``scalar_rgb``
    where LLVM is missing). Raises ``ValueError`` for a non-RGB (spectral, mono, polarized)
    variant."""
    mi = _mitsuba()
    if mi.variant() is None:
        try:
            mi.set_variant(DEFAULT_VARIANT)
        except Exception:
            mi.set_variant("scalar_rgb")
    variant = mi.variant()
    if not variant.endswith("_rgb") or "polarized" in variant:
        raise ValueError(
            f"the nbrdf plugin needs an RGB variant (scalar_rgb, llvm_ad_rgb, cuda_ad_rgb); "
            f"the variant set is {variant!r}: call mi.set_variant('llvm_ad_rgb') or another "
            "RGB variant first"
        )
    if variant not in _REGISTERED:
        from training.importance.mitsuba_bsdf import make_bsdf_class

        cls = make_bsdf_class(mi)
        mi.register_bsdf("nbrdf", lambda props: cls(props))
        _REGISTERED.add(variant)
    return mi
