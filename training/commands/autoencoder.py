"""Autoencoder commands: ``train-ae``, ``bundle``, ``bench-ae``, ``ae-interp``, ``ae-maps``,
``ae-stability``. Results (JSON + PNG) go to ``--results`` (default
``training.paths.default_results_dir()``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from training.commands import DATA_DIR_HELP, RESULTS_HELP, command_line
from training.paths import default_results_dir

DEFAULT_RUN = Path("runs/autoencoder")
BUNDLE_HELP = "autoencoder bundle folder (default: the shipped training/default_bundle)"


def _widths(text: str) -> tuple[int, ...]:
    try:
        widths = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"widths must be integers like 90,90: {text!r}") from None
    if not widths or min(widths) < 1:
        raise argparse.ArgumentTypeError(f"widths must be positive, got {text!r}")
    return widths


def _add_train_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=DEFAULT_RUN, help="run folder (checkpoint, report)")
    p.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    p.add_argument("--epochs", type=int, default=None, help="epochs (default: AEConfig's)")
    p.add_argument("--lr", type=float, default=None, help="Adam learning rate")
    p.add_argument("--batch-size", type=int, default=None, help="materials per step")
    p.add_argument(
        "--input-noise", type=float, default=None, help="std of the noise added to encoder inputs"
    )
    p.add_argument("--mixup", type=float, default=None, help="fraction of blended networks")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads (default 1)")
    p.add_argument("--grad-clip", type=float, default=None, help="gradient norm clip")
    p.add_argument(
        "--canonical-scale", action="store_true", help="also rescale hidden units (collapses)"
    )
    p.add_argument("--raw-weights", action="store_true", help="no canonical form (paper)")
    p.add_argument(
        "--loss",
        choices=("image", "weights"),
        default=None,
        help="reconstruction loss: rendered images (default) or the weights (the paper)",
    )
    p.add_argument(
        "--encoder-input",
        choices=("weights", "probes"),
        default=None,
        help="what the encoder reads: the weights, or f_r at fixed probe directions",
    )
    p.add_argument(
        "--n-probes", type=int, default=None, help="direction pairs the 'probes' encoder reads"
    )
    p.add_argument("--encoder-hidden", type=_widths, default=None, help="e.g. 256,128")
    p.add_argument(
        "--relative-loss",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="normalise each material's image MSE by its brightness",
    )
    p.add_argument(
        "--highlight-patch",
        type=int,
        default=None,
        help="side (px) of the highlight patch of a 512 px render added to the image loss "
        "(0 = off)",
    )
    p.add_argument(
        "--highlight-patch-weight", type=float, default=None, help="weight of the patch loss"
    )
    p.add_argument(
        "--no-extra-data", action="store_true", help="train on the 80 MERL materials only"
    )
    p.add_argument("--seed", type=int, default=None, help="seeds init, augmentation and order")
    p.add_argument("--no-resume", action="store_true", help="ignore an existing checkpoint")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def register(sub: argparse._SubParsersAction) -> None:
    t = sub.add_parser("train-ae", help="train the NBRDF autoencoder (checkpoint + resume)")
    _add_train_args(t)
    t.add_argument("--bundle-dir", type=Path, default=None, help="then build a bundle here")
    t.set_defaults(func=cmd_train)

    b = sub.add_parser("bundle", help="build the default bundle (trains first if needed)")
    _add_train_args(b)
    b.add_argument("--model", type=Path, default=None, help="default: <--out>/autoencoder.pt")
    b.add_argument("--bundle-dir", type=Path, default=None, help="default: the shipped folder")
    b.set_defaults(func=cmd_bundle)

    e = sub.add_parser("bench-ae", help="Table 2: AE vs PCA image metrics on the test split")
    e.add_argument("--model", type=Path, default=None, help="default: the shipped bundle's AE")
    e.add_argument("--weights-model", type=Path, default=None, help="AE trained on weights")
    e.add_argument("--extra-model", type=Path, default=None, help="AE trained with RGL+Nielsen")
    e.add_argument("--no-pca", action="store_true", help="skip the PCA baseline")
    e.add_argument(
        "--pca-cache",
        type=Path,
        default=Path("runs/pca_cache.npz"),
        help="reuse the PCA renders (same split) from here; computed and saved when absent",
    )
    e.add_argument(
        "--train-report",
        type=Path,
        default=DEFAULT_RUN / "report.json",
        help="train-ae report to include (time, loss curves)",
    )
    e.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    e.add_argument("--results", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    e.set_defaults(func=cmd_bench)

    i = sub.add_parser("ae-interp", help="latent vs direct interpolation strips + smoothness")
    i.add_argument("--steps", type=int, default=9, help="blends per strip, ends included")
    i.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    i.add_argument("--bundle-dir", type=Path, default=None, help=BUNDLE_HELP)
    i.add_argument("--results", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    i.set_defaults(func=cmd_interp)

    m = sub.add_parser("ae-maps", help="t-SNE and PCA maps of the library latents")
    m.add_argument("--seed", type=int, default=0, help="t-SNE seed")
    m.add_argument("--bundle-dir", type=Path, default=None, help=BUNDLE_HELP)
    m.add_argument("--results", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    m.set_defaults(func=cmd_maps)

    s = sub.add_parser("ae-stability", help="decode extrapolations / Gaussian latents, flag")
    s.add_argument("--n", type=int, default=100, help="Gaussian latents per sigma")
    s.add_argument("--bundle-dir", type=Path, default=None, help=BUNDLE_HELP)
    s.add_argument("--results", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    s.set_defaults(func=cmd_stability)


def _config(args):
    from training.autoencoder.config import AEConfig

    cfg = AEConfig()
    for key in (
        "epochs",
        "lr",
        "batch_size",
        "loss",
        "seed",
        "input_noise",
        "mixup",
        "threads",
        "grad_clip",
        "encoder_input",
        "n_probes",
        "relative_loss",
        "encoder_hidden",
        "highlight_patch",
        "highlight_patch_weight",
    ):
        val = getattr(args, key, None)
        if val is not None:
            setattr(cfg, key, val)
    cfg.extra_data = not args.no_extra_data
    cfg.canonical = not args.raw_weights
    cfg.canonical_scale = bool(args.canonical_scale)
    return cfg


def _train(args) -> dict:
    import time

    from training.autoencoder.data import load_data
    from training.autoencoder.train import Trainer

    cfg = _config(args)
    data = load_data(args.data_dir)
    t0 = time.perf_counter()
    report = Trainer(cfg, data, args.out, progress=not args.quiet).run(resume=not args.no_resume)
    report["command"] = command_line(args)
    report["wall_seconds_this_call"] = round(time.perf_counter() - t0, 1)
    (Path(args.out) / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    f = report["final"]
    print(
        f"trained {cfg.epochs} epochs in {report['train_seconds']:.0f} s; "
        f"train image loss {f.get('train_image_loss', float('nan')):.4g}, "
        f"test image loss {f.get('test_image_loss', float('nan')):.4g}; "
        f"decoder {report['parameters']['decoder']} parameters "
        f"({report['parameters']['decoder_in_nbrdfs']} NBRDFs); report {args.out}/report.json"
    )
    return report


def _build(model: Path, bundle_dir: Path | None, args, report: dict | None) -> None:
    from training.autoencoder.bundle_build import build_bundle
    from training.bundle import BUNDLE_DIR

    out = bundle_dir or BUNDLE_DIR
    manifest = build_bundle(
        model,
        out,
        args.data_dir,
        seed=args.seed or 0,
        command=command_line(args),
        report=report,
        figures_dir=default_results_dir(),
    )
    size = sum(p.stat().st_size for p in Path(out).iterdir() if p.is_file())
    print(f"bundle {out}: {manifest['n_materials']} materials, {size / 1e6:.2f} MB")


def cmd_train(args) -> int:
    report = _train(args)
    if args.bundle_dir:
        _build(Path(args.out) / "autoencoder.pt", args.bundle_dir, args, report)
    return 0


def cmd_bundle(args) -> int:
    model = args.model or Path(args.out) / "autoencoder.pt"
    report = None
    if args.model is None:
        report = _train(args)  # resumes / returns at once when the run is complete
    elif (Path(model).parent / "report.json").is_file():
        report = json.loads((Path(model).parent / "report.json").read_text())
    _build(model, args.bundle_dir, args, report)
    return 0


def _bundle_model(bundle_dir: Path | None) -> Path:
    from training.bundle import BUNDLE_DIR

    return Path(bundle_dir or BUNDLE_DIR) / "autoencoder.pt"


def cmd_bench(args) -> int:
    from training.autoencoder.data import load_data
    from training.autoencoder.evaluate import OTHER_VIEWS, plot_comparison, reconstruction_table

    data = load_data(args.data_dir)
    models = {"ae_image_loss": args.model or _bundle_model(None)}
    if args.weights_model:
        models["ae_weight_loss"] = args.weights_model
    if args.extra_model:
        models["ae_image_loss_extra_data"] = args.extra_model
    results, renders, ref = reconstruction_table(
        data,
        models,
        with_pca=not args.no_pca,
        pca_cache=args.pca_cache,
        refined=("ae_image_loss",),
        other_views=OTHER_VIEWS,
    )
    train_res, _, _ = reconstruction_table(
        data,
        {"ae_image_loss": models["ae_image_loss"]},
        False,
        data.split["train"],
        refined=("ae_image_loss",),
    )
    for label in ("ae_image_loss", "ae_image_loss_refined"):
        results[f"train_split_{label}"] = {
            k: v for k, v in train_res[label].items() if k != "per_material"
        }
    results["command"] = command_line(args)
    results["models"] = {k: str(v) for k, v in models.items()}
    args.results.mkdir(parents=True, exist_ok=True)
    reports = {"ae_image_loss": args.train_report}
    if args.weights_model:
        reports["ae_weight_loss"] = Path(args.weights_model).parent / "report.json"
    runs = {k: json.loads(p.read_text()) for k, p in reports.items() if Path(p).is_file()}
    results["training"] = {
        k: {
            "train_seconds": r["train_seconds"],
            "epochs": r["config"]["epochs"],
            "parameters": r["parameters"],
            "n_train_samples": r["n_train_samples"],
            "final": r["final"],
        }
        for k, r in runs.items()
    }
    if runs:
        _plot_training(runs, args.results / "ae_training.png")
    (args.results / "ae_table2.json").write_text(json.dumps(results, indent=1) + "\n")
    plot_comparison(ref, renders, results["materials"], args.results / "ae_table2.png")
    print("| method (test split, 20 MERL) | MAE | RMSE | SSIM |\n|---|---|---|---|")
    for k, v in results.items():
        if isinstance(v, dict) and "ssim" in v:
            print(
                f"| {k} | {v['mae']['mean']:.4f} ± {v['mae']['std']:.4f} | "
                f"{v['rmse']['mean']:.4f} ± {v['rmse']['std']:.4f} | "
                f"{v['ssim']['mean']:.4f} ± {v['ssim']['std']:.4f} |"
            )
    print(f"wrote {args.results / 'ae_table2.json'} and ae_table2.png")
    return 0


def _plot_training(runs: dict, path: Path) -> None:
    """Loss curves (train and test image loss vs epoch) of the train-ae reports."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, rep in runs.items():
        h = [r for r in rep["history"] if "test_image_loss" in r]
        ep = [r["epoch"] for r in h]
        ax.semilogy(ep, [r["train_image_loss"] for r in h], "-", label=f"{label}: train")
        ax.semilogy(ep, [r["test_image_loss"] for r in h], "--", label=f"{label}: test")
    ax.set_xlabel("epoch")
    ax.set_ylabel("image loss (MSE of gamma-tonemapped renders)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cmd_interp(args) -> int:
    from training.autoencoder.data import load_data
    from training.bundle import load_bundle
    from training.interpolation import DEFAULT_PAIRS, interpolate_pair, plot_strips

    bundle = load_bundle(args.bundle_dir)
    data = load_data(args.data_dir)
    results, summary = {}, {}
    for a, b in DEFAULT_PAIRS:
        res = interpolate_pair(bundle, data.flats[a], data.flats[b], args.steps)
        results[(a, b)] = res
        summary[f"{a}->{b}"] = {k: v[2] for k, v in res.items()}
    smoother = sum(
        s["latent"]["max_over_mean"] < s["direct"]["max_over_mean"] for s in summary.values()
    )
    out = {
        "command": command_line(args),
        "steps": args.steps,
        "pairs": summary,
        "latent_smoother_pairs": f"{smoother}/{len(summary)}",
    }
    args.results.mkdir(parents=True, exist_ok=True)
    (args.results / "ae_interpolation.json").write_text(json.dumps(out, indent=1) + "\n")
    plot_strips(results, args.results / "ae_interpolation.png")
    for k, s in summary.items():
        print(
            f"{k}: latent max {s['latent']['max']:.4f} spread {s['latent']['spread']:.2f} | "
            f"direct max {s['direct']['max']:.4f} spread {s['direct']['spread']:.2f}"
        )
    print(f"latent path smoother (max/mean) on {out['latent_smoother_pairs']} pairs")
    return 0


def cmd_maps(args) -> int:
    import numpy as np

    from training.bundle import load_bundle
    from training.embedding import material_maps, plot_maps, write_maps_json

    bundle = load_bundle(args.bundle_dir)
    names = bundle.names()
    splits = [m.split for m in bundle.materials]
    maps = material_maps(np.stack([m.latent for m in bundle.materials]), args.seed)
    colours = np.array([m.albedo_rgb for m in bundle.materials])
    args.results.mkdir(parents=True, exist_ok=True)
    write_maps_json(maps, names, splits, args.results / "ae_maps.json", args.seed)
    plot_maps(maps, names, splits, colours / max(colours.max(), 1e-6), args.results / "ae_maps.png")
    print(f"wrote {args.results / 'ae_maps.json'} and ae_maps.png ({len(names)} materials)")
    return 0


def cmd_stability(args) -> int:
    import numpy as np

    from training.autoencoder.stability import extrapolation_probe, gaussian_probe, plot_stability
    from training.bundle import load_bundle
    from training.interpolation import DEFAULT_PAIRS

    bundle = load_bundle(args.bundle_dir)
    report = {
        "command": command_line(args),
        "ood_mahalanobis": bundle.ood_threshold,
        "extrapolation": extrapolation_probe(
            bundle, list(DEFAULT_PAIRS), np.linspace(-0.5, 1.5, 21)
        ),
        "gaussian": gaussian_probe(bundle, n=args.n),
    }
    args.results.mkdir(parents=True, exist_ok=True)
    (args.results / "ae_stability.json").write_text(json.dumps(report, indent=1) + "\n")
    plot_stability(report, args.results / "ae_stability.png")
    for s, rec in report["gaussian"].items():
        b, a = rec["before_clamp"], rec["after_clamp"]
        print(
            f"{s} sigma: non-physical {b['non_physical']:.2f} (NaN {b['nan']:.2f}, albedo>1 "
            f"{b['albedo_over_1']:.2f}), OOD {b['out_of_distribution']:.2f}; after clamp "
            f"{a['non_physical']:.2f}"
        )
    ex = report["extrapolation"]["per_t"]
    print(
        "extrapolation non-physical fraction by t: "
        + ", ".join(f"{r['t']:.1f}:{r['non_physical']:.2f}" for r in ex)
    )
    return 0
