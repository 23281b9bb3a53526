"""``nbrdf lod-table`` (the per-material LOD candidate table) and ``nbrdf bench`` (every
speed-against-accuracy and LOD chart, regenerated from the saved results; ``--run`` re-measures
the torch CPU costs first). The moderngl frame times come from ``nbrdf bench-gl`` (server
package, since ``training`` never imports moderngl)."""

from __future__ import annotations

import argparse
from pathlib import Path

from training.commands import DATA_DIR_HELP, command_line
from training.lod import COSTS_PATH, GL_PATH, TABLE_PATH, WEIGHTS_PATH
from training.paths import LOD_DIR


def register(sub: argparse._SubParsersAction) -> None:
    t = sub.add_parser("lod-table", help="fit, render and score the LOD candidates of a scene")
    t.add_argument(
        "materials",
        nargs="*",
        help="library names (default: the sample scene); with --aniso, names of "
        "training.lod.aniso.ANISO_MATERIALS (default: all of them)",
    )
    t.add_argument(
        "--aniso",
        action="store_true",
        help="the anisotropic analytic materials (aniso-ggx truth as reference; isotropic and "
        "hd6-aniso candidates fitted to it, training.lod.aniso)",
    )
    t.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    t.add_argument(
        "--out", type=Path, default=TABLE_PATH, help="the table (default: the shipped one)"
    )
    t.add_argument(
        "--weights", type=Path, default=WEIGHTS_PATH, help="the distilled networks (npz)"
    )
    t.add_argument(
        "--max-materials",
        type=int,
        default=None,
        help="do at most this many materials not yet in the table (split long runs)",
    )
    t.add_argument("--force", action="store_true", help="redo materials already in the table")
    t.add_argument("--samples", type=int, default=None, help="distillation pairs per material")
    t.add_argument("--epochs", type=int, default=None, help="distillation epochs")
    t.add_argument(
        "--analytic-steps", type=int, default=None, help="optimiser steps of the analytic fits"
    )
    t.add_argument(
        "--pixels", type=int, nargs="+", default=None, help="on-screen sizes scored (px)"
    )
    t.add_argument("--widths", type=int, nargs="+", default=None, help="hidden widths (tests)")
    t.set_defaults(func=cmd_table)

    b = sub.add_parser("bench", help="regenerate the speed/accuracy and LOD charts (JSON + PNG)")
    b.add_argument(
        "--results",
        type=Path,
        default=LOD_DIR,
        help="folder of the table, costs and charts (default: the shipped training/default_lod, "
        "whose manifest.json is updated)",
    )
    b.add_argument("--table", type=Path, default=None, help="default: RESULTS/lod_table.json")
    b.add_argument("--run", action="store_true", help="re-measure torch CPU evaluations/s first")
    b.add_argument(
        "--stability",
        type=Path,
        default=None,
        metavar="DIR",
        help="also measure stability sections a (grazing) and b (analytic starts) into DIR",
    )
    b.add_argument(
        "--gallery-from",
        type=Path,
        default=None,
        metavar="DIR",
        help="copy the benchmark page's other charts (size sweep, stability) from DIR",
    )
    b.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    b.set_defaults(func=cmd_bench)


def cmd_table(args) -> int:
    import dataclasses
    import json

    from training.lod.scene import SceneMaterial, sample_scene
    from training.lod.table import TableConfig, build

    if args.aniso:
        from training.lod.aniso import ANISO_MATERIALS

        bad = [n for n in args.materials if n not in ANISO_MATERIALS]
        if bad:
            raise ValueError(
                f"unknown anisotropic material(s) {bad}; known: {list(ANISO_MATERIALS)}"
            )
        scene = [SceneMaterial(n, n) for n in (args.materials or ANISO_MATERIALS)]
    else:
        scene = sample_scene(args.data_dir)
    if args.materials and not args.aniso:
        known = {m.name: m for m in scene}
        scene = [known.get(n, SceneMaterial(n, n)) for n in args.materials]
    done = set()
    if args.out.is_file() and not args.force:
        done = set(json.loads(args.out.read_text()).get("materials", {}))
    todo = [m for m in scene if m.name not in done]
    if args.max_materials is not None:
        todo = todo[: args.max_materials]
    if not todo:
        print(f"every material is already in {args.out} (use --force to redo)")
        return 0
    over = {
        "samples": args.samples,
        "max_epochs": args.epochs,
        "analytic_steps": args.analytic_steps,
        "pixels": tuple(args.pixels) if args.pixels else None,
        "widths": tuple(args.widths) if args.widths else None,
    }
    cfg = dataclasses.replace(TableConfig(), **{k: v for k, v in over.items() if v is not None})
    if any(p < 8 or p > 1024 for p in cfg.pixels):
        raise ValueError("pixels must be in [8, 1024]")
    print(f"{len(todo)} materials: {', '.join(m.name for m in todo)}", flush=True)
    if args.aniso:
        from training.lod.aniso import build_aniso

        doc = build_aniso([m.name for m in todo], cfg, args.out, args.weights, command_line(args))
    else:
        doc = build(todo, cfg, args.out, args.weights, command_line(args), args.data_dir)
    _record(Path(args.out).parent, [args.out, args.weights], command_line(args))
    print(f"wrote {args.out} ({len(doc['materials'])} materials) and {args.weights}")
    print("timing (s):", doc["runs"][-1]["timing_s"])
    return 0


def cmd_bench(args) -> int:
    import json

    from training.lod import aniso, charts, savings

    res = args.results
    table_path = args.table or res / TABLE_PATH.name
    if not table_path.is_file():
        raise FileNotFoundError(f"{table_path}: no LOD table (run `nbrdf lod-table` first)")
    table = json.loads(table_path.read_text())
    costs_path, gl_path = res / COSTS_PATH.name, res / GL_PATH.name
    if args.run:
        from training.lod.costs import measure_torch

        measure_torch(costs_path, command_line(args))
    costs = json.loads(costs_path.read_text()) if costs_path.is_file() else None
    gl = json.loads(gl_path.read_text()) if gl_path.is_file() else None
    if gl is None:
        print(f"note: {gl_path} missing; run `nbrdf bench-gl` for moderngl frame times")
    written = charts.write_all(table, costs, gl, res, args.data_dir)
    written += aniso.write(table, costs, gl, res)
    written += savings.write(table, costs, gl, res, args.data_dir)
    if args.stability:
        from training.lod import stability

        written += stability.write_sections(args.stability, args.data_dir, table)
    if args.gallery_from:
        written += _copy_gallery(args.gallery_from, res)
    _record(res, written, command_line(args))
    for p in written:
        print("wrote", p)
    return 0


def _record(folder: Path, written: list[Path], command: str) -> None:
    """Update the manifest when ``folder`` is the shipped LOD data."""
    if Path(folder).resolve() == LOD_DIR.resolve():
        from training.lod import manifest

        manifest.update(LOD_DIR, written, command)


def _copy_gallery(source: Path, res: Path) -> list[Path]:
    """Copy the gallery charts that ``nbrdf bench`` does not draw itself from ``source``."""
    from training.formats.errors import atomic_write_bytes
    from training.lod import GALLERY

    drawn_here = ("speed_accuracy", "lod_")
    return [
        atomic_write_bytes(res / name, (source / name).read_bytes())
        for name, _ in GALLERY
        if not name.startswith(drawn_here) and (source / name).is_file()
    ]
