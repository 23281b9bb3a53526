"""``nbrdf stability numerics`` (float32/float16 against float64) and ``nbrdf stability report``
(assembles ``docs/stability.md`` from the section files)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from training.commands import DATA_DIR_HELP, RESULTS_HELP
from training.paths import REPO, default_results_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("stability", help="stability experiments and docs/stability.md")
    s = p.add_subparsers(dest="stability_command", metavar="SUBCOMMAND", required=True)
    num = s.add_parser("numerics", help="float32/float16 vs float64 evaluation of every material")
    num.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    num.add_argument("--results", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    num.set_defaults(func=cmd_numerics)
    rep = s.add_parser("report", help="assemble docs/stability.md from the section files")
    rep.add_argument("--results", type=Path, default=default_results_dir(), help=RESULTS_HELP)
    rep.add_argument(
        "-o",
        "--output",
        type=Path,
        default=REPO / "docs" / "stability.md",
        help="the report (default: the repo's docs/stability.md)",
    )
    rep.set_defaults(func=cmd_report)


def cmd_numerics(args) -> int:
    import numpy as np
    from tqdm import tqdm

    from training.data import default_data_dir
    from training.library import Library
    from training.stability.numerics import (
        edge_case_directions,
        precision_errors,
        random_directions,
    )
    from training.stability.report import write_section

    lib = Library(args.data_dir or default_data_dir())
    edge_wi, edge_wo, _ = edge_case_directions()
    rnd_wi, rnd_wo = random_directions()
    rows = []
    for m in tqdm(list(lib), desc="materials"):
        w = m.load()
        rows.append(
            {
                "name": m.name,
                "database": m.database,
                "edge": precision_errors(w, edge_wi, edge_wo),
                "random": precision_errors(w, rnd_wi, rnd_wo),
            }
        )
    args.results.mkdir(parents=True, exist_ok=True)
    from training.formats.errors import atomic_write_text

    atomic_write_text(args.results / "numerics_per_material.json", json.dumps(rows, indent=1))

    def stat(kind, prec, key):
        return np.array([r[kind][prec][key] for r in rows])

    nonfinite = {
        (k, p): int(stat(k, p, "nonfinite").sum())
        for k in ("edge", "random")
        for p in ("float32", "float16")
    }
    ref_nonfinite = sum(r[k]["reference_nonfinite"] for r in rows for k in ("edge", "random"))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for prec, color in (("float32", "C0"), ("float16", "C3")):
        v = np.maximum(stat("random", prec, "rel_err_p99"), 1e-9)
        ax.hist(np.log10(v), bins=40, alpha=0.7, color=color, label=f"{prec} (p99 per material)")
    ax.set_xlabel("log10 relative error of f_r vs float64 (99th percentile over directions)")
    ax.set_ylabel("materials")
    ax.legend()
    fig.tight_layout()
    fig_path = args.results / "stability_numerics.png"
    fig.savefig(fig_path, dpi=110)
    f16 = stat("random", "float16", "rel_err_p99")
    f16_edge = stat("edge", "float16", "rel_err_max")
    worst = rows[int(np.argmax(f16))]["name"]
    overflow = [r["name"] for r in rows if r["edge"]["float16"]["nonfinite"] > 0]
    peak = {r["name"]: r["edge"]["reference_max"] for r in rows}
    header = (
        "| precision | NaN/Inf (edge / random) | median of per-material p99 rel. error "
        "| worst p99 | worst edge-case error |\n|---|---|---|---|---|\n"
    )
    summary = (
        f"All {len(rows)} library networks, {len(rnd_wi)} random direction pairs and "
        f"{len(edge_wi)} edge cases (wi = wo, normal incidence, exactly grazing, mirror pairs, "
        f"opposite grazing).\n\n"
        + header
        + f"| float64 (reference) | {ref_nonfinite} | - | - | - |\n"
        f"| float32 | {nonfinite[('edge', 'float32')]} / {nonfinite[('random', 'float32')]} | "
        f"{np.median(stat('random', 'float32', 'rel_err_p99')):.2e} | "
        f"{stat('random', 'float32', 'rel_err_p99').max():.2e} | "
        f"{stat('edge', 'float32', 'rel_err_max').max():.2e} |\n"
        f"| float16 (half ALU) | {nonfinite[('edge', 'float16')]} / "
        f"{nonfinite[('random', 'float16')]} | {np.median(f16):.2e} | {f16.max():.2e} "
        f"({worst}) | {np.nanmax(np.where(np.isfinite(f16_edge), f16_edge, np.nan)):.2e} "
        f"(finite cases) |\n\n"
        f"float64 and float32 give no NaN or Inf anywhere, edge cases included. In half "
        f"precision {len(overflow)} materials overflow (f_r above the float16 maximum 65504 at "
        f"their mirror peak: "
        + ", ".join(f"{n} ({peak[n]:.3g})" for n in overflow)
        + "), and the median material loses about "
        f"{100 * np.median(f16):.1f}% at the 99th percentile. The shaders therefore use `highp` "
        "(float32), which matches float64 to display precision."
    )
    write_section(
        args.results,
        "numerics",
        "e",
        "nbrdf stability numerics",
        summary,
        str(fig_path.relative_to(REPO)) if fig_path.is_relative_to(REPO) else None,
    )
    print(summary)
    return 0


def cmd_report(args) -> int:
    from training.stability.report import build

    build(args.results, args.output)
    print(f"wrote {args.output}")
    return 0
