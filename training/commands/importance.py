"""Importance-sampling commands: ``is-labels``, ``train-is``, ``is-convergence``, ``is-params``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from training.commands import DATA_DIR_HELP, RESULTS_HELP
from training.paths import default_results_dir


def _bundle_dir() -> Path:

    from training.paths import BUNDLE_DIR

    return BUNDLE_DIR


def register(sub: argparse._SubParsersAction) -> None:
    lab = sub.add_parser(
        "is-labels", help="fit Blinn-Phong and GGX sampling parameters of every library material"
    )
    lab.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    lab.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        help="default: training/default_bundle/is_labels.json",
    )
    lab.add_argument("--names", nargs="*", default=None, help="only these materials")
    lab.add_argument("--n-dirs", type=int, default=None, help="proposal directions per view")
    lab.set_defaults(func=cmd_labels)

    tr = sub.add_parser("train-is", help="train the latent -> sampling-parameters predictor")
    tr.add_argument("--labels", type=Path, default=None, help="default: the bundle's table")
    tr.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        help="default: training/default_bundle/importance_sampling.pt",
    )
    tr.add_argument(
        "--report",
        type=Path,
        default=default_results_dir() / "is_predictor.json",
        help="the test-split report (JSON; default in $NBRDF_RESULTS_DIR, else ./results)",
    )
    tr.add_argument("--epochs", type=int, default=None, help="training epochs")
    tr.add_argument("--seed", type=int, default=0, help="seeds the init and the batch order")
    tr.add_argument(
        "--loss",
        choices=("variance", "mse"),
        default="mse",
        help="mse: regress the fitted labels (default); variance: minimise the label objective "
        "of the predicted parameters directly (about 15 min on 2 busy cores, no better on test)",
    )
    tr.add_argument("--no-permutations", action="store_true", help="no RGB-order augmentation")
    tr.add_argument(
        "--extra-data",
        action="store_true",
        help="also train on the RGL and Nielsen materials' labels (as the autoencoder does); "
        "their report rows are then training data",
    )
    tr.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    tr.set_defaults(func=cmd_train)

    cv = sub.add_parser("is-convergence", help="Monte Carlo convergence benchmark of the samplers")
    cv.add_argument(
        "--scene", choices=("sphere-env", "veach", "all"), default="all", help="scenes to render"
    )
    cv.add_argument("--size", type=int, default=32, help="image width in pixels")
    cv.add_argument("--max-spp", type=int, default=1024, help="samples per pixel, at most")
    cv.add_argument(
        "--ref-spp", type=int, default=4096, help="samples per pixel of the reference render"
    )
    cv.add_argument("--materials", nargs="*", default=None, help="default: the 20 test materials")
    cv.add_argument("--out-dir", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    cv.add_argument("--seed", type=int, default=0, help="seeds the sample sequences")
    cv.add_argument(
        "--methods",
        nargs="*",
        default=None,
        help="subset of uniform cosine phong-fitted phong-predicted ggx-fitted ggx-predicted",
    )
    cv.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    cv.set_defaults(func=cmd_convergence)

    pp = sub.add_parser("is-params", help="print the sampling parameters of a material (JSON)")
    pp.add_argument("material", help="library material name")
    pp.add_argument(
        "--model", choices=("phong", "ggx"), default="phong", help="the sampling lobe's model"
    )
    pp.add_argument(
        "--source",
        choices=("auto", "predicted", "fitted"),
        default="auto",
        help="fitted labels or the predictor's output (auto: fitted where the table has them)",
    )
    pp.set_defaults(func=cmd_params)


def cmd_labels(args) -> int:
    import dataclasses

    import numpy as np
    import torch
    from tqdm import tqdm

    from training.formats.errors import atomic_write_text
    from training.importance.labels import LabelConfig, fit_labels
    from training.library import Library

    torch.set_num_threads(2)
    lib = Library(args.data_dir)
    names = args.names or lib.names()
    if not names:
        raise ValueError(f"no materials in {lib.root}; run `nbrdf data fetch`")
    cfg = LabelConfig()
    if args.n_dirs:
        cfg = dataclasses.replace(cfg, n_dirs=int(args.n_dirs))
    flat = np.stack([lib.load(n).flat() for n in names])
    with tqdm(total=len(names), desc="fitting sampling labels", unit="material") as bar:
        labels = fit_labels(flat, names, cfg, progress=bar)
    split = _split_of()
    for n in names:
        labels[n]["database"] = lib.get(n).database
        labels[n]["split"] = split.get(n, "extra")
    out = args.output or _bundle_dir() / "is_labels.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(labels, indent=1, sort_keys=True) + "\n")
    meta = {
        "command": "nbrdf is-labels" + (f" --n-dirs {args.n_dirs}" if args.n_dirs else ""),
        "config": cfg.to_dict(),
        "objective": "mean over views of the relative variance of Y(f_r) cos / pdf "
        "(see training/importance/labels.py)",
        "torch": torch.__version__,
    }
    atomic_write_text(out.with_name(out.stem + "_meta.json"), json.dumps(meta, indent=1) + "\n")
    wins = sum(labels[n]["phong"]["objective"] < labels[n]["cosine_objective"] for n in names)
    print(f"wrote {out}: {len(names)} materials; fitted Phong beats cosine (objective) on {wins}")
    return 0


def _split_of() -> dict[str, str]:
    """name -> 'train' | 'test' from the committed AE split (empty if absent)."""
    from training.autoencoder.data import load_split

    try:
        split = load_split()
    except ValueError:
        return {}
    return {**{n: "train" for n in split["train"]}, **{n: "test" for n in split["test"]}}


def cmd_train(args) -> int:
    from training.importance.train_is import train_command

    return train_command(args)


def cmd_convergence(args) -> int:
    from training.importance.convergence_run import convergence_command

    return convergence_command(args)


def cmd_params(args) -> int:
    from training.importance import sampling_parameters

    doc = sampling_parameters(args.material, args.model, source=args.source)
    json.dump(doc, sys.stdout, indent=2)
    print()
    return 0
