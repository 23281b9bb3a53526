"""``python -m benchmarks fit WHICH`` (also ``nbrdf bench-fit WHICH``): the fitting
benchmarks, written as JSON + PNG to ``benchmarks/results/fit_<which>.json`` by default.

speed: our recipe against the paper's on the RGL measurements; accuracy: every method against
the measurements; merl: the MERL-format proxy; batch: fit-batch throughput; sizes: accuracy
against network size and evaluation cost.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks import RESULTS
from benchmarks.fitting import accuracy, merl, sizes, speed
from training.commands.fit import _positive_int, recipe_overrides


def build_parser() -> argparse.ArgumentParser:
    bench = argparse.ArgumentParser(prog="python -m benchmarks fit", description=__doc__)
    bench.add_argument("which", choices=["speed", "accuracy", "merl", "batch", "sizes"])
    bench.add_argument(
        "--materials",
        nargs="*",
        default=None,
        help="RGL .bsdf files (speed, accuracy) or released network names (merl: of the "
        "--teachers set, default the fixed 10 MERL names, or 'all'; batch: MERL names)",
    )
    bench.add_argument(
        "--teachers",
        choices=["merl", "rgl", "nielsen"],
        default="merl",
        help="merl: the released networks to tabulate and refit (default merl; rgl and nielsen "
        "are materials the recipe was not tuned on)",
    )
    bench.add_argument(
        "--methods",
        default=None,
        help="accuracy: comma-separated methods (ours, ours-rusinkiewicz, released, ggx, "
        "blinn-phong, cook-torrance, abc, sgd, dupuy, npf; default all)",
    )
    bench.add_argument(
        "--paper-epochs",
        type=_positive_int,
        default=100,
        help="speed: epochs of the paper recipe actually run (extrapolated)",
    )
    bench.add_argument("--epochs", type=_positive_int, default=10, help="batch: fixed epochs")
    bench.add_argument("--size", type=_positive_int, default=128, help="render size")
    bench.add_argument(
        "--seed",
        type=int,
        default=0,
        help="speed: seed of both recipes (pairs, held-out set, init, batch order); accuracy: "
        "seed of the network fits (not 0: give --out)",
    )
    bench.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=[0],
        help="merl: refit each table once per seed (the JSON rows keep every seed's SSIM)",
    )
    bench.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="merl, accuracy: change one field of the recommended recipe "
        "(training.fit.config.FitConfig), e.g. --set lr=5e-3 --set haze_eps=1e-4; recorded in "
        "the JSON's recipe (accuracy: give --out)",
    )
    bench.add_argument(
        "--resume",
        action="store_true",
        help="merl: keep the materials already in --out (same recipe, seeds and protocol) "
        "and fit the rest",
    )
    bench.add_argument("--out", type=Path, default=None, help="JSON path (PNG beside it)")
    bench.add_argument(
        "--threads", type=_positive_int, default=2, help="torch threads (accuracy, merl, sizes)"
    )
    bench.add_argument(
        "--layers",
        type=int,
        nargs="+",
        choices=[1, 2],
        default=[1, 2],
        help="sizes: hidden layer counts to run (results merge into the JSON)",
    )
    bench.add_argument(
        "--widths",
        type=_positive_int,
        nargs="+",
        default=None,
        help="sizes: hidden widths (default 4 8 12 16 21 32)",
    )
    bench.add_argument(
        "--costs-only",
        action="store_true",
        help="sizes: re-time the stored sweep's networks and baselines together (interleaved "
        "rounds) without refitting",
    )
    bench.add_argument("--data-dir", type=Path, default=None)
    return bench


def cmd_bench(args) -> int:
    from training.commands import command_line
    from training.data import default_data_dir
    from training.evaluate import ProtocolConfig
    from training.fit.config import FitConfig

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    results = RESULTS
    out = args.out or results / f"fit_{args.which}.json"
    proto = ProtocolConfig(size=args.size)
    rgl = args.materials or [str(p) for p in sorted((data_dir / "rgl-measured").glob("*.bsdf"))]
    if args.which == "speed":
        speed.run(rgl, out, args.paper_epochs, seed=args.seed, command=command_line(args))
    elif args.which == "accuracy":
        methods = args.methods.split(",") if args.methods else accuracy.METHODS_DEFAULT
        overrides = recipe_overrides(args.set)
        if (overrides or args.seed != 0) and not args.out:
            raise ValueError(
                "bench-fit accuracy with --set or --seed is a probe of another recipe: give "
                "--out (the default file holds the recommended recipe's rows)"
            )
        cfg = FitConfig(
            **{"progress": False, "threads": args.threads, "seed": args.seed, **overrides}
        ).validate()
        accuracy.run([Path(p) for p in rgl], data_dir, out, methods, cfg, proto, command_line(args))
    elif args.which in ("merl", "batch"):
        names = args.materials or list(merl.DEFAULT_MERL)
        if args.which == "merl":
            if names == ["all"] or (not args.materials and args.teachers != "merl"):
                names = merl.teacher_names(data_dir, args.teachers)
            overrides = recipe_overrides(args.set)
            cfg = FitConfig(**{"progress": False, "threads": args.threads, **overrides}).validate()
            merl.run_proxy(
                names,
                data_dir,
                out,
                proto,
                cfg,
                args.seeds,
                args.resume,
                args.teachers,
                command_line(args),
            )
        else:
            merl.run_batch(names[:6], data_dir, out, args.epochs, FitConfig(progress=False))
    else:
        if args.costs_only:
            sizes.remeasure(out, args.threads)
            print(f"wrote {out}")
            return 0
        sizes.run(
            [Path(p) for p in rgl],
            data_dir,
            out,
            proto,
            layers=tuple(args.layers),
            widths=tuple(args.widths or sizes.WIDTHS),
            threads=args.threads,
            command=command_line(args),
        )
    print(f"wrote {out}")
    return 0


def main(argv: list[str]) -> int:
    """Run ``nbrdf bench-fit ARGV``; the command is recorded in the result files as such."""
    from training.commands import format_command

    args = build_parser().parse_args(argv)
    args.command_line = format_command(["bench-fit", *argv])
    return cmd_bench(args)
