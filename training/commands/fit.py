"""Fitting and scoring commands: ``fit``, ``fit-batch``, ``eval``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from training.commands import DATA_DIR_HELP


def _hidden(text: str) -> tuple[int, ...]:
    try:
        widths = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--hidden wants widths like 21,21, got {text!r}"
        ) from None
    if not widths or any(w < 1 or w > 512 for w in widths) or len(widths) > 4:
        raise argparse.ArgumentTypeError("--hidden: 1 to 4 widths, each in 1..512")
    return widths


def _positive_int(text: str) -> int:
    try:
        v = int(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1 or v != float(text):
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


RECIPE_OPTIONS = {
    "max_epochs": (dict(type=_positive_int), "epoch limit"),
    "batch_size": (dict(type=_positive_int), "pairs per step"),
    "lr": (dict(type=float), "Adam (peak) learning rate"),
    "schedule": (dict(choices=["constant", "onecycle", "cosine"]), "learning-rate schedule"),
    "patience": (dict(type=_positive_int), "early stopping: epochs without held-out gain"),
    "init": (dict(choices=["torch", "glorot"]), "weight init"),
    "adam_beta2": (dict(type=float), "Adam's second-moment decay"),
}
"""the options that --recipe sets: FitConfig field -> (argparse keywords, what it is)"""


def _add_fit_options(p: argparse.ArgumentParser) -> None:
    from training.fit.config import PAPER_RECIPE, FitConfig

    d = FitConfig()
    p.add_argument(
        "--sampling",
        choices=["rusinkiewicz", "hemisphere", "mixed"],
        default=d.sampling,
        help="training directions: uniform Rusinkiewicz angles (the paper's adaptive "
        "sampling, default), uniform on both hemispheres, or 'mixed' (half of each)",
    )
    p.add_argument(
        "--haze-eps",
        default="default",
        help=f"add the haze term w * |log(eps + f_true cos) - log(eps + f_pred cos)| to Eq. 1 "
        f"(default eps {d.haze_eps}); 'none' for the paper's Eq. 1 alone",
    )
    p.add_argument(
        "--haze-weight",
        type=float,
        default=None,
        help=f"weight w of the haze term (default {d.haze_weight}; dim materials "
        f"--dim-haze-weight); an explicit value holds for every material",
    )
    p.add_argument(
        "--dim-threshold",
        default=None,
        help="dim-material rule: a material whose median f_true cos theta_i is below this "
        f"trains at --dim-lr, with --dim-haze-eps, --dim-haze-weight and revival through "
        f"{d.dim_revive_until} "
        f"(default {d.dim_threshold}; 'none': off, as with --recipe paper or an explicit --lr)",
    )
    p.add_argument(
        "--dim-lr", type=float, default=d.dim_lr, help=f"peak lr of dim materials ({d.dim_lr})"
    )
    p.add_argument(
        "--dim-haze-eps",
        default=None,
        help=f"haze eps of dim materials under --dim-threshold (default {d.dim_haze_eps}; "
        "'none': --haze-eps for all, as with an explicit --haze-eps)",
    )
    p.add_argument(
        "--dim-haze-weight",
        default=None,
        help=f"haze weight of dim materials under --dim-threshold (default {d.dim_haze_weight}; "
        "'none': --haze-weight for all, as with an explicit --haze-weight)",
    )
    p.add_argument(
        "--revive",
        default=None,
        help="revive dead hidden units and dead regions after each epoch within this fraction "
        f"of the epochs (default {d.revive_until}; paper recipe none); 'none': off",
    )
    p.add_argument(
        "--samples",
        type=_positive_int,
        default=None,
        help=f"training pairs (default {d.samples}; 5x that with --anisotropic)",
    )
    p.add_argument("--hidden", type=_hidden, default=d.hidden, help="hidden widths (default 21,21)")
    p.add_argument("--anisotropic", action="store_true", help="fit phi_h too (hd6-aniso input)")
    for key, (kw, what) in RECIPE_OPTIONS.items():
        ours, paper = getattr(d, key), PAPER_RECIPE[key]
        p.add_argument(
            "--" + key.replace("_", "-"),
            default=None,  # so that --recipe can fill it and an explicit value wins
            help=f"{what} (default {'none' if ours is None else ours}; paper recipe "
            f"{'none' if paper is None else paper})",
            **kw,
        )
    p.add_argument(
        "--recipe",
        choices=["recommended", "paper"],
        default="recommended",
        help="defaults of the seven options above: 'recommended' or 'paper' (Sztrajman et "
        "al.'s); options given explicitly win",
    )
    p.add_argument(
        "--straight-through",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="let gradients through the output clamp (revives dead output channels; "
        "default on, off in --recipe paper)",
    )
    p.add_argument(
        "--seed", type=int, default=d.seed, help="seeds the pairs, the init and the batch order"
    )
    p.add_argument("--device", default=d.device, help="torch device (cpu, cuda)")
    p.add_argument("--threads", type=_positive_int, default=d.threads, help="torch CPU threads")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--data-dir", type=Path, default=None, help="for library material names")


_NOT_SETTABLE = ("extra", "progress", "seed")
"""FitConfig fields --set refuses (the seed: use --seeds)"""


def recipe_overrides(pairs: list[str]) -> dict:
    """['lr=5e-3', 'haze_eps=none', ...] -> FitConfig field values; ValueError naming the bad
    pair (unknown field, missing '=', or a value of the wrong type)."""
    import dataclasses

    from training.fit.config import FitConfig

    fields = {f.name: f for f in dataclasses.fields(FitConfig)}
    out: dict = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or name not in fields or name in _NOT_SETTABLE:
            raise ValueError(
                f"--set {pair!r}: want FIELD=VALUE with FIELD one of "
                + ", ".join(n for n in fields if n not in _NOT_SETTABLE)
            )
        kind = str(fields[name].type)  # "int | None", "float", "bool", "tuple[int, ...]"
        try:
            if text.lower() == "none" and "None" in kind:
                value = None
            elif name == "hidden":
                value = _hidden(text)
            elif kind == "bool":
                if text.lower() not in ("true", "false", "1", "0"):
                    raise ValueError(text)
                value = text.lower() in ("true", "1")
            elif kind.startswith("int"):
                value = int(text)
            elif kind.startswith("float"):
                value = float(text)
            else:
                value = text
        except (ValueError, argparse.ArgumentTypeError):
            raise ValueError(f"--set {pair!r}: {text!r} is not a valid {name}") from None
        out[name] = value
    return out


def _number_or_none(text: str, option: str) -> float | None:
    """A number or 'none' (``option`` names the flag in the error)."""
    if text.lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{option} wants a number or 'none', got {text!r}") from None


def _haze(text: str) -> float | None:
    """--haze-eps: a number, 'none', or 'default' (the recommended eps)."""
    from training.fit.config import FitConfig

    return FitConfig().haze_eps if text == "default" else _number_or_none(text, "--haze-eps")


def config_from_args(args):
    from training.fit.config import PAPER_RECIPE, FitConfig

    samples = args.samples or (FitConfig().samples * (5 if args.anisotropic else 1))
    kw = dict(
        sampling=args.sampling,
        samples=samples,
        holdout=min(50_000, max(2_000, samples // 4)),
        hidden=tuple(args.hidden),
        haze_eps=_haze(args.haze_eps),
        anisotropic=args.anisotropic,
        seed=args.seed,
        device=args.device,
        threads=args.threads,
        progress=not args.quiet,
    )
    if args.recipe == "paper":
        kw.update(PAPER_RECIPE)
    if args.lr is not None:  # an explicit learning rate holds for every material
        kw["dim_threshold"] = None
    if args.dim_threshold is not None:
        kw["dim_threshold"] = _number_or_none(args.dim_threshold, "--dim-threshold")
    kw["dim_lr"] = args.dim_lr
    if args.haze_eps != "default":  # an explicit eps holds for every material
        kw["dim_haze_eps"] = None
    if args.dim_haze_eps is not None:
        kw["dim_haze_eps"] = _number_or_none(args.dim_haze_eps, "--dim-haze-eps")
    if args.haze_weight is not None:  # an explicit weight holds for every material
        kw["haze_weight"] = args.haze_weight
        kw["dim_haze_weight"] = None
    if args.dim_haze_weight is not None:
        kw["dim_haze_weight"] = _number_or_none(args.dim_haze_weight, "--dim-haze-weight")
    if args.revive is not None:
        kw["revive_until"] = kw["dim_revive_until"] = _number_or_none(args.revive, "--revive")
    if args.straight_through is not None:
        kw["straight_through"] = args.straight_through
    for key in RECIPE_OPTIONS:
        if getattr(args, key) is not None:
            kw[key] = getattr(args, key)
    if args.device != "cpu":
        import torch

        try:
            torch.empty(1, device=args.device)
        except Exception as e:
            raise ValueError(f"--device {args.device!r} is not usable here ({e})") from None
    cfg = FitConfig(**kw).validate()
    steps = -(-cfg.samples // cfg.batch_size)
    if steps < 20:
        print(
            f"warning: {cfg.samples} pairs at batch {cfg.batch_size} give {steps} optimiser "
            f"step(s) per epoch (the default recipe is tuned for {FitConfig().samples} pairs: "
            f"{-(-FitConfig().samples // FitConfig().batch_size)} steps); a smaller --batch-size "
            "fits small sets better",
            file=sys.stderr,
        )
    return cfg


def register(sub: argparse._SubParsersAction) -> None:
    fit = sub.add_parser(
        "fit", help="fit an NBRDF to a measured, tabulated, neural or analytic BRDF"
    )
    fit.add_argument(
        "source",
        help="MERL .binary, RGL .bsdf, NBRDF .h5/.nbrdf.json/.nbrdf.bin, "
        "analytic spec (ggx:alpha=0.1,kd=0.2,ks=0.8) or library material name",
    )
    fit.add_argument(
        "-o",
        "--output",
        required=True,
        help=".nbrdf.json, .nbrdf.bin or .h5; the report goes beside it as <name>.fit.json",
    )
    _add_fit_options(fit)
    fit.set_defaults(func=cmd_fit)

    batch = sub.add_parser("fit-batch", help="fit several materials at once (stacked networks)")
    batch.add_argument("sources", nargs="+", help="the SOURCEs to fit, as for nbrdf fit")
    batch.add_argument("-o", "--output", required=True, type=Path, help="folder for the results")
    batch.add_argument(
        "--format",
        choices=["nbrdf.json", "nbrdf.bin", "h5"],
        default="nbrdf.json",
        help="weights format of the outputs",
    )
    _add_fit_options(batch)
    batch.set_defaults(func=cmd_fit_batch)

    ev = sub.add_parser("eval", help="score a model against a reference with the paper's metrics")
    ev.add_argument("model", help="the model: weights file, library name, any SOURCE")
    ev.add_argument("--reference", required=True, help="the ground truth SOURCE")
    ev.add_argument("--json", action="store_true", help="print the full result as JSON")
    ev.add_argument("--size", type=_positive_int, default=None, help="render size (default 128)")
    ev.add_argument(
        "--plots",
        type=Path,
        default=None,
        help="write polar lobe plots and renders (PNG) into this folder",
    )
    ev.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    ev.set_defaults(func=cmd_eval)


def cmd_fit(args) -> int:
    from training.fit.outputs import check_output, report_path
    from training.fit.sources import open_source

    cfg = config_from_args(args).validate()
    check_output(args.output, cfg)
    source = open_source(args.source, args.data_dir)  # bad input fails before torch loads
    from training.fit.run import fit_to_file

    report = fit_to_file(source, args.output, cfg)
    print(
        f"wrote {args.output} and {report_path(args.output)}: {report['epochs']} epochs "
        f"({report['stopped']}), {report['seconds']:.1f} s, held-out loss "
        f"{report['heldout_loss']:.5f}"
    )
    return 0


def cmd_fit_batch(args) -> int:
    from training.fit.batch import fit_batch_to_dir

    cfg = config_from_args(args)
    reports = fit_batch_to_dir(args.sources, args.output, cfg, args.format, args.data_dir)
    for r in reports:
        print(f"{r['output']}: held-out loss {r['heldout_loss']:.5f}")
    print(f"{len(reports)} materials in {reports[0]['seconds']:.1f} s")
    return 0


def cmd_eval(args) -> int:
    from training.evaluate import ProtocolConfig, evaluate_sources

    proto = ProtocolConfig() if args.size is None else ProtocolConfig(size=args.size)
    result = evaluate_sources(args.model, args.reference, proto, args.data_dir, args.plots)
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        print()
        return 0
    s = result["summary"]
    print(f"model {args.model} vs reference {args.reference}")
    for view, m in result["images"].items():
        print(f"  {view:14s} MAE {m['mae']:.5f}  RMSE {m['rmse']:.5f}  SSIM {m['ssim']:.5f}")
    print(f"  {'mean':14s} MAE {s['mae']:.5f}  RMSE {s['rmse']:.5f}  SSIM {s['ssim']:.5f}")
    print(f"  BRDF-space log-L1 (Eq. 1, fresh samples): {s['log_l1']:.5f}")
    if args.plots:
        print(f"  plots in {args.plots}")
    return 0
