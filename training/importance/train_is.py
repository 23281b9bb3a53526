"""``nbrdf train-is``: train the predictor on the AE training split, report on the test split.

Report (JSON, ``--report``, by default ``is_predictor.json`` in the results folder): per test
material the fitted and predicted parameters, the parameter errors (|delta log10 exponent|,
|delta weight|, |delta log10 alpha|) and, what matters for rendering, the label objective J
(relative variance of f cos / pdf, ``training.importance.labels``) at the predicted parameters
against the fitted ones and against cosine sampling; the same for two baselines (the
training-set mean and the nearest training latent) so the network's value is visible.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch

from training.importance.labels import FastPdf, LabelConfig, build_viewset
from training.importance.predictor import (
    Predictor,
    PredictorConfig,
    labels_to_targets,
    targets_to_params,
    train,
    train_variance,
)


def _objective(fast: FastPdf, vs, k: int, model: str, shape: float, weight: float) -> float:
    g = vs.g[k]
    mean = (g / vs.q).mean(-1)
    ok = mean > 1e-10
    p = fast.mixture(model, torch.tensor([shape]).double(), torch.tensor([weight]).double())[0, 0]
    second = (g * g / vs.q / p.clamp(min=1e-300)).mean(-1)
    rv = second / mean.clamp(min=1e-10) ** 2 - 1
    return float((rv * ok).sum() / ok.sum().clamp(min=1))


def evaluate(params: list[dict], names: list[str], labels: dict, flat: np.ndarray) -> dict:
    """Parameter errors and objective ratios of predicted ``params`` on ``names``."""
    vs = build_viewset(flat, LabelConfig())
    fast = FastPdf(vs)
    rows = []
    for k, (n, p) in enumerate(zip(names, params)):
        lab = labels[n]
        row = {
            "name": n,
            "predicted": p,
            "fitted": {
                m: {kk: lab[m][kk] for kk in lab[m] if kk in ("exponent", "alpha", "weight")}
                for m in ("phong", "ggx")
            },
        }
        row["err_log10_exponent"] = abs(
            np.log10(p["phong"]["exponent"]) - np.log10(lab["phong"]["exponent"])
        )
        row["err_phong_weight"] = abs(p["phong"]["weight"] - lab["phong"]["weight"])
        row["err_log10_alpha"] = abs(np.log10(p["ggx"]["alpha"]) - np.log10(lab["ggx"]["alpha"]))
        row["err_ggx_weight"] = abs(p["ggx"]["weight"] - lab["ggx"]["weight"])
        for m, key in (("phong", "exponent"), ("ggx", "alpha")):
            jp = _objective(fast, vs, k, m, p[m][key], p[m]["weight"])
            jf = _objective(fast, vs, k, m, lab[m][key], lab[m]["weight"])
            row[f"J_{m}_predicted"], row[f"J_{m}_fitted"] = jp, jf
        row["J_cosine"] = lab["cosine_objective"]
        rows.append(row)
    summary = {}
    for key in ("err_log10_exponent", "err_phong_weight", "err_log10_alpha", "err_ggx_weight"):
        summary[f"mean_{key}"] = float(np.mean([r[key] for r in rows]))
    for m in ("phong", "ggx"):
        ratio = [r[f"J_{m}_predicted"] / max(r[f"J_{m}_fitted"], 1e-12) for r in rows]
        summary[f"median_J_{m}_predicted_over_fitted"] = float(np.median(ratio))
        summary[f"geomean_J_{m}_predicted_over_fitted"] = float(np.exp(np.mean(np.log(ratio))))
        summary[f"n_J_{m}_predicted_below_cosine"] = int(
            sum(r[f"J_{m}_predicted"] < r["J_cosine"] for r in rows)
        )
    return {"summary": summary, "materials": rows}


def ood_probe(pred: Predictor, z_train: np.ndarray, z_test: np.ndarray) -> list[dict]:
    """What the predictor does off the training distribution: test latents pushed away from
    the training mean by factors 1..16, and random Gaussian latents of growing norm."""
    from training.bundle import load_bundle

    bundle = load_bundle()
    mean = z_train.mean(0)
    rows = []
    rng = np.random.default_rng(0)
    for factor in (1.0, 2.0, 4.0, 8.0, 16.0):
        z = (mean + (z_test - mean) * factor).astype(np.float32)
        p = pred.predict(z)
        maha = bundle.mahalanobis(z)
        rand = (mean + rng.normal(size=z_test.shape) * z_train.std(0) * factor).astype(np.float32)
        pr = pred.predict(rand)
        rows.append(
            {
                "factor": factor,
                "median_mahalanobis": float(np.median(maha)),
                "fraction_out_of_distribution": float(np.mean(maha > bundle.ood_threshold)),
                "phong_exponent_range": [
                    min(q["phong"]["exponent"] for q in p),
                    max(q["phong"]["exponent"] for q in p),
                ],
                "phong_weight_range": [
                    min(q["phong"]["weight"] for q in p),
                    max(q["phong"]["weight"] for q in p),
                ],
                "ggx_alpha_range": [
                    min(q["ggx"]["alpha"] for q in p),
                    max(q["ggx"]["alpha"] for q in p),
                ],
                "random_latents_phong_exponent_range": [
                    min(q["phong"]["exponent"] for q in pr),
                    max(q["phong"]["exponent"] for q in pr),
                ],
                "random_latents_median_mahalanobis": float(np.median(bundle.mahalanobis(rand))),
            }
        )
    return rows


def bundle_latents(names: list[str]) -> tuple[np.ndarray, str]:
    """Latents (K, 32) of library materials from the default bundle, and its manifest hash."""
    from training.bundle import load_bundle
    from training.importance import bundle_tag

    bundle = load_bundle()
    z = np.stack([np.asarray(bundle.material(n).latent, dtype=np.float32) for n in names])
    return z, bundle_tag(bundle)


def _train_on_variance(train_names, z_train, labels, cfg, args) -> dict:
    """Training set: the train materials and (unless --no-permutations) their 5 other RGB
    channel orders, encoded by the bundle's autoencoder (the AE trains on the same
    augmentation); labels anchor the original orders only."""
    from training.autoencoder.data import PERMUTATIONS, permute_flat
    from training.bundle import load_bundle
    from training.importance.labels import integrand, proposal_directions
    from training.library import Library

    lib = Library(args.data_dir)
    base = np.stack([lib.load(n).flat() for n in train_names]).astype(np.float32)
    flats, zs = [base], [z_train]
    anchor = [labels_to_targets(labels, train_names)]
    if not getattr(args, "no_permutations", False):
        bundle = load_bundle()
        for perm in PERMUTATIONS[1:]:
            pf = permute_flat(base, perm)
            flats.append(pf)
            zs.append(bundle.encode(pf))
            anchor.append(np.full_like(anchor[0], np.nan))
    flat = np.concatenate(flats)
    cfg_l = LabelConfig()
    wo, wi, q = proposal_directions(cfg_l)
    g = integrand(flat, wo, wi).numpy()
    vs = build_viewset(flat[:1], cfg_l)
    return train_variance(np.concatenate(zs), g, FastPdf(vs), q, np.concatenate(anchor), cfg)


def train_command(args) -> int:
    from training.autoencoder.data import load_split
    from training.formats.errors import atomic_write_text
    from training.importance.labels import LabelConfig  # noqa: F401
    from training.library import Library

    torch.set_num_threads(2)
    from training.paths import BUNDLE_DIR

    labels_path = args.labels or BUNDLE_DIR / "is_labels.json"
    if not Path(labels_path).is_file():
        raise FileNotFoundError(f"no labels at {labels_path}; run `nbrdf is-labels` first")
    labels = json.loads(Path(labels_path).read_text())
    split = load_split()
    train_names = [n for n in split["train"] if n in labels]
    test_names = [n for n in split["test"] if n in labels]
    extra_train = getattr(args, "extra_data", False)
    if extra_train:
        train_names += [n for n in labels if labels[n].get("split") == "extra"]
    if len(train_names) < 10 or not test_names:
        raise ValueError(f"labels cover {len(train_names)} train / {len(test_names)} test names")
    names = train_names + test_names
    z, bundle_tag = bundle_latents(names)
    z_train, z_test = z[: len(train_names)], z[len(train_names) :]
    cfg = PredictorConfig(seed=args.seed)
    if args.epochs:
        cfg.epochs = int(args.epochs)
    t0 = time.perf_counter()
    if getattr(args, "loss", "mse") == "mse":
        state = train(z_train, labels_to_targets(labels, train_names), cfg)
    else:
        state = _train_on_variance(train_names, z_train, labels, cfg, args)
    seconds = time.perf_counter() - t0
    state.update(
        train_names=train_names,
        test_names=test_names,
        bundle=bundle_tag,
        labels_file=str(Path(labels_path).name),
    )
    pred = Predictor(state)
    lib = Library(args.data_dir)
    flat_test = np.stack([lib.load(n).flat() for n in test_names])
    report = {
        "command": "nbrdf train-is"
        + (f" --epochs {args.epochs}" if args.epochs else "")
        + (f" --loss {args.loss}" if getattr(args, "loss", "mse") != "mse" else "")
        + (" --extra-data" if extra_train else ""),
        "loss": getattr(args, "loss", "mse"),
        "config": cfg.to_dict(),
        "train_seconds": seconds,
        "n_train": len(train_names),
        "n_test": len(test_names),
        "bundle": bundle_tag,
    }
    report["test"] = evaluate(pred.predict(z_test), test_names, labels, flat_test)
    mean_t = labels_to_targets(labels, train_names).mean(0, keepdims=True)
    report["baseline_train_mean"] = evaluate(
        targets_to_params(np.repeat(mean_t, len(test_names), 0)), test_names, labels, flat_test
    )["summary"]
    dist = ((z_test[:, None] - z_train[None]) ** 2).sum(-1)
    nn_t = labels_to_targets(labels, train_names)[dist.argmin(1)]
    report["baseline_nearest_latent"] = evaluate(
        targets_to_params(nn_t), test_names, labels, flat_test
    )["summary"]
    flat_train = np.stack([lib.load(n).flat() for n in train_names])
    report["train"] = evaluate(pred.predict(z_train), train_names, labels, flat_train)["summary"]
    report["ood_probe"] = ood_probe(pred, z_train, z_test)
    extra = [n for n in labels if labels[n].get("split") == "extra" and n in lib]
    if extra:
        z_extra, _ = bundle_latents(extra)
        flat_extra = np.stack([lib.load(n).flat() for n in extra])
        ev = evaluate(pred.predict(z_extra), extra, labels, flat_extra)
        from training.bundle import load_bundle

        maha = load_bundle().mahalanobis(z_extra)
        for row, m in zip(ev["materials"], maha):
            row["mahalanobis"] = float(m)
        ev["trained_on"] = bool(extra_train)
        report["extra"] = ev
    out = Path(args.output or BUNDLE_DIR / "importance_sampling.pt")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    torch.save(state, tmp)
    tmp.replace(out)
    rep = Path(args.report)
    rep.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(rep, json.dumps(report, indent=1) + "\n")
    s = report["test"]["summary"]
    print(
        f"wrote {out} and {rep}; test: |dlog10 n| {s['mean_err_log10_exponent']:.3f}, "
        f"|dw| {s['mean_err_phong_weight']:.3f}, median J_pred/J_fit Phong "
        f"{s['median_J_phong_predicted_over_fitted']:.3f} GGX "
        f"{s['median_J_ggx_predicted_over_fitted']:.3f}"
    )
    return 0
