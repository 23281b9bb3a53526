"""Build the default bundle (``training.bundle``) from a trained autoencoder.

``build_bundle(model_path, out_dir, data_dir, seed, command)`` encodes every library material,
computes the t-SNE/PCA maps, decoded albedos, training-latent statistics and reference renders,
copies the checkpoint and split, and writes the manifest with input and file sha256s.
"""

from __future__ import annotations

import hashlib
import json
import platform
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from training.autoencoder.albedo import directional_albedo
from training.autoencoder.data import SPLIT_FILE, load_data
from training.autoencoder.refine import latent_prior, refine_config_for, refine_latents
from training.autoencoder.train import decode_numpy, encode_numpy, load_model
from training.bundle import sha256_file
from training.embedding import material_maps, plot_maps
from training.latent_stats import mahalanobis_distance

REFERENCE_MATERIALS = ("blue-acrylic", "gold-metallic-paint", "white-fabric")
REFERENCE_SIZE = 32
MAX_BUNDLE_BYTES = 5 * 1024 * 1024


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            cwd=Path(__file__).parent,
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _versions() -> dict:
    import scipy
    import sklearn
    import torch

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "scikit-learn": sklearn.__version__,
        "scipy": scipy.__version__,
        "git_commit": _git_commit(),
    }


def reference_renders(model_path: Path, latents: np.ndarray) -> np.ndarray:
    """(K, 32) -> (K, 32, 32, 3) float32 linear renders of the decoded materials."""
    from training.autoencoder.metrics import SphereRenderer

    model, _ = load_model(model_path)
    return SphereRenderer(REFERENCE_SIZE).render_numpy(decode_numpy(model, latents))


def build_bundle(
    model_path: Path,
    out_dir: Path,
    data_dir: Path | None = None,
    seed: int = 0,
    command: str = "",
    report: dict | None = None,
    figures_dir: Path | None = None,
) -> dict:
    """Write the bundle into ``out_dir`` (replacing its files); returns the manifest."""
    model_path, out_dir = Path(model_path), Path(out_dir)
    data = load_data(data_dir)
    model, cfg = load_model(model_path)
    train, test = set(data.split["train"]), set(data.split["test"])
    names = list(data.flats)
    splits = ["train" if n in train else "test" if n in test else "extra" for n in names]
    flat = data.stack(names)
    prior = latent_prior(model, data, cfg.extra_data, cfg.permutations)
    refine_cfg = refine_config_for(cfg, prior)
    latents = refine_latents(
        model, flat, encode_numpy(model, flat), prior.mean, prior.cov, refine_cfg
    )
    decoded = decode_numpy(model, latents)
    albedo = directional_albedo(decoded, (0.0,))[:, 0]
    albedo_orig = directional_albedo(flat, (0.0,))[:, 0]
    maps = material_maps(latents, seed)

    out_dir.mkdir(parents=True, exist_ok=True)
    for stale in out_dir.glob("*.tmp"):
        stale.unlink()
    shutil.copyfile(model_path, out_dir / "autoencoder.pt")
    if not (out_dir / "split.json").exists() or not (out_dir / "split.json").samefile(SPLIT_FILE):
        shutil.copyfile(SPLIT_FILE, out_dir / "split.json")
    rows = [
        {
            "name": n,
            "database": data.databases[n],
            "split": s,
            "latent": [round(float(v), 6) for v in latents[i]],
            "tsne": [round(float(v), 4) for v in maps["tsne"][i]],
            "pca": [round(float(v), 5) for v in maps["pca"][i]],
            "albedo_rgb": [round(float(v), 5) for v in albedo[i]],
            "albedo_rgb_original": [round(float(v), 5) for v in albedo_orig[i]],
        }
        for i, (n, s) in enumerate(zip(names, splits))
    ]
    (out_dir / "materials.json").write_text(
        json.dumps({"materials": rows}, separators=(",", ":")) + "\n"
    )
    stats = {
        "mean": prior.mean.tolist(),
        "cov": prior.cov.tolist(),
        "n": prior.n,
        "what": "encoder latents of the training networks with their RGB permutations",
        "refine": refine_cfg.to_dict(),
        "refine_note": "materials.json latents = encoder latents refined by "
        "training.autoencoder.refine under this config (radius = the largest distance of a "
        "training material's encoder latent)",
    }
    stats["ood_mahalanobis"] = _ood_threshold(
        stats, latents[[i for i, s in enumerate(splits) if s == "train"]]
    )
    (out_dir / "latent_stats.json").write_text(json.dumps(stats) + "\n")
    ref_idx = [names.index(n) for n in REFERENCE_MATERIALS]
    ref_lat = latents[ref_idx]
    np.savez_compressed(
        out_dir / "reference_renders.npz",
        names=np.array(REFERENCE_MATERIALS),
        latents=ref_lat,
        renders=reference_renders(model_path, ref_lat),
    )
    inputs = {
        f"{data.databases[n]}/{n}.h5": sha256_file(
            Path(data_dir or "data") / "nbrdf" / data.databases[n] / f"{n}.h5"
        )
        for n in names
    }
    inputs["split.json"] = sha256_file(SPLIT_FILE)
    files = {
        p.name: sha256_file(p)
        for p in sorted(out_dir.iterdir())
        if p.is_file() and p.name != "manifest.json" and p.name in _BUNDLE_FILES
    }
    manifest = {
        "format": "nbrdf-default-bundle",
        "version": 1,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "command": command,
        "seed": seed,
        "config": cfg.to_dict(),
        "parameters": model.parameter_counts(),
        "n_materials": len(rows),
        "reference_materials": list(REFERENCE_MATERIALS),
        "reference_render": {"size": REFERENCE_SIZE, "light_theta_deg": 45.0},
        "versions": _versions(),
        "training_report": _short_report(report),
        "inputs_sha256": inputs,
        "latents_sha256": hashlib.sha256(
            np.ascontiguousarray(np.round(latents, 6), dtype=np.float32).tobytes()
        ).hexdigest(),
        "latents_note": "changes whenever the autoencoder is retrained: anything trained on "
        "the latents (importance_sampling.pt) must be retrained then",
        "files": files,
        "note": "materials shown from this bundle are decoded from their latent codes",
    }
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    total = sum(p.stat().st_size for p in out_dir.iterdir() if p.is_file())
    if total > MAX_BUNDLE_BYTES:
        raise ValueError(f"bundle {out_dir} is {total} bytes, over the 5 MB limit")
    if figures_dir is not None:
        colours = np.asarray(albedo_orig, dtype=np.float64)
        plot_maps(
            maps, names, splits, colours / max(colours.max(), 1e-6), figures_dir / "ae_maps.png"
        )
    return manifest


_BUNDLE_FILES = {
    "autoencoder.pt",
    "materials.json",
    "latent_stats.json",
    "split.json",
    "reference_renders.npz",
}


def _ood_threshold(stats: dict, latents: np.ndarray) -> float:
    """max(chi(d) 99.9% quantile, 1.1 x the largest Mahalanobis distance of a training
    material); unseen materials (test, RGL, Nielsen) may lie beyond it."""
    from scipy.stats import chi2

    mean = np.asarray(stats["mean"])
    maha = mahalanobis_distance(latents, mean, np.asarray(stats["cov"]))
    return float(max(np.sqrt(chi2.ppf(0.999, len(mean))), 1.1 * maha.max()))


def _short_report(report: dict | None) -> dict:
    if not report:
        return {}
    return {k: v for k, v in report.items() if k != "history"}
