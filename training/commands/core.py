"""Core commands: ``data fetch``, ``materials``, ``convert``, ``info``, ``vectors``."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from training.commands import DATA_DIR_HELP

NPY_FOLDER_HELP = (
    ".nbrdf.json, .nbrdf.bin, .h5, .binary (a MERL table of the network), "
    "or a folder ending in / for the npy files"
)


def register(sub: argparse._SubParsersAction) -> None:
    data = sub.add_parser("data", help="fetch the input data")
    data_sub = data.add_subparsers(dest="data_command", metavar="SUBCOMMAND", required=True)
    fetch = data_sub.add_parser(
        "fetch", help="download released NBRDFs and RGL measurements into the data dir"
    )
    fetch.add_argument(
        "--from",
        dest="source",
        default=None,
        metavar="PATH_OR_URL",
        help="local folder or http(s) base URL laid out like shared/data (default: public sources)",
    )
    fetch.add_argument(
        "--data-dir", type=Path, default=None, help="default: $NBRDF_DATA_DIR or ./data"
    )
    fetch.set_defaults(func=cmd_fetch)

    mats = sub.add_parser("materials", help="list the material library")
    mats.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    mats.add_argument("--json", action="store_true", help="machine-readable output")
    mats.set_defaults(func=cmd_materials)

    conv = sub.add_parser("convert", help="convert NBRDF weights between formats (by suffix)")
    conv.add_argument("input", help=".h5, .nbrdf.json, .nbrdf.bin, or a library material name")
    conv.add_argument(
        "-o",
        "--output",
        required=True,
        help=NPY_FOLDER_HELP + " (the suffix decides)",
    )
    conv.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    conv.set_defaults(func=cmd_convert)

    info = sub.add_parser(
        "info", help="describe a weights file, a library material, a MERL or an RGL file"
    )
    info.add_argument(
        "input", help=".nbrdf.json, .nbrdf.bin, .h5, .binary, .bsdf, or a library material name"
    )
    info.add_argument("--data-dir", type=Path, default=None, help=DATA_DIR_HELP)
    info.set_defaults(func=cmd_info)

    vec = sub.add_parser("vectors", help="regenerate (or --check) the golden MLP vectors")
    vec.add_argument("--check", action="store_true", help="fail if the committed file differs")
    vec.add_argument(
        "-o", "--output", type=Path, default=None, help="default: training/golden_vectors.json"
    )
    vec.set_defaults(func=cmd_vectors)

    sch = sub.add_parser("schemas", help="write (or --check) the JSON Schemas of the documents")
    sch.add_argument(
        "-o", "--output", type=Path, default=None, help="folder (default: the repo's docs/schemas)"
    )
    sch.add_argument("--check", action="store_true", help="fail if the files there differ")
    sch.set_defaults(func=cmd_schemas)


def _data_dir(args) -> Path:
    from training.data import default_data_dir

    return Path(args.data_dir) if args.data_dir else default_data_dir()


def load_any(spec: str, data_dir: Path):
    """A weights file path, or the name of a library material -> NetworkWeights."""
    from training.formats import load_weights

    if Path(spec).suffix or "/" in spec:
        return load_weights(spec)
    from training.library import Library

    return Library(data_dir).load(spec)


def cmd_fetch(args) -> int:
    from training.data import fetch

    dest = _data_dir(args)
    report = fetch(dest, args.source)
    print(report)
    return 0


def cmd_materials(args) -> int:
    from training.library import Library

    lib = Library(_data_dir(args))
    rows = [{"name": m.name, "database": m.database} for m in lib]
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        print()
    else:
        for r in rows:
            print(f"{r['database']:8s} {r['name']}")
        print(f"{len(rows)} materials")
    return 0


def cmd_convert(args) -> int:
    from training.formats import FormatError, mitsuba_npy, save_weights, weight_format

    out = str(args.output)
    to_folder = out.endswith(("/", os.sep))
    to_merl = not to_folder and out.lower().endswith(".binary")
    if not (to_folder or to_merl):
        try:
            weight_format(out)
        except FormatError:
            if not Path(out).is_dir():
                raise FormatError(out, f"unknown output format (give {NPY_FOLDER_HELP})") from None
            to_folder = True
    weights = load_any(args.input, _data_dir(args))
    if to_merl:
        return _convert_to_merl(weights, out)
    if to_folder:
        mitsuba_npy.write(weights, out, weights.name or "material")
    else:
        save_weights(weights, out)
    print(f"wrote {out} ({weights.n_weights} weights, hidden {list(weights.hidden)})")
    return 0


def _convert_to_merl(weights, out: str) -> int:
    """Tabulate the network as a MERL ``.binary`` (reciprocal mean at every bin), atomically."""
    import time

    from training.formats import merl
    from training.formats.errors import check_writable

    check_writable(out)  # before the tabulation, not after
    start = time.perf_counter()
    table = merl.from_network(weights)
    seconds = time.perf_counter() - start
    table.write(out)
    print(
        f"wrote {out} (MERL table {merl.N_TH} x {merl.N_TD} x {merl.N_PD}, reciprocal mean of "
        f"the network, {int(table.valid.sum())} valid bins, tabulated in {seconds:.1f} s)"
    )
    return 0


def _describe_data(path: Path) -> dict | None:
    """A MERL ``.binary`` or RGL ``.bsdf`` file -> what it holds; None for other files."""
    low = path.name.lower()
    if low.endswith(".binary"):
        from training.formats import merl

        table = merl.read(path)
        return {
            "name": table.name,
            "kind": "MERL table",
            "bins": [merl.N_TH, merl.N_TD, merl.N_PD],
            "valid_entries": int(table.valid.sum()),
            "bytes": path.stat().st_size,
        }
    if low.endswith(".bsdf"):
        from training.formats import tensor_file
        from training.formats.rgl import check_measured

        fields = check_measured(tensor_file.read(path), str(path))
        text = fields.get("description")
        return {
            "name": path.name.removesuffix(".bsdf"),
            "kind": "RGL measured BSDF (Mitsuba tensor file)",
            "description": bytes(text.array).decode("utf-8", "replace") if text else "",
            "incidence_angles": int(fields["theta_i"].array.size),
            "colour": "rgb" if "rgb" in fields else "spectra",
            "fields": {n: list(f.array.shape) for n, f in fields.items()},
            "bytes": path.stat().st_size,
        }
    return None


def cmd_info(args) -> int:
    described = _describe_data(Path(args.input))
    if described is not None:
        print(json.dumps(described, indent=1))
        return 0
    weights = load_any(args.input, _data_dir(args))
    info = {
        "name": weights.name,
        "source": weights.source,
        "input": weights.input_kind,
        "hidden": list(weights.hidden),
        "n_weights": weights.n_weights,
        "bytes_float32": 4 * weights.n_weights,
    }
    print(json.dumps(info, indent=1))
    return 0


def cmd_vectors(args) -> int:
    from training import golden

    path = args.output or golden.GOLDEN_PATH
    doc = golden.make()
    if args.check:
        try:
            diffs = golden.differences(doc, json.loads(Path(path).read_text()))
        except (OSError, json.JSONDecodeError) as exc:
            diffs = [f"unreadable ({exc})"]
        if diffs:
            shown = "; ".join(diffs[:3]) + (
                f"; and {len(diffs) - 3} more" if len(diffs) > 3 else ""
            )
            print(f"{path} is out of date ({shown}): run 'nbrdf vectors'", file=sys.stderr)
            return 1
        print(f"{path} is up to date (numbers to 1e-12 relative)")
        return 0
    text = golden.dumps(doc)
    from training.formats.errors import atomic_write_text

    atomic_write_text(path, text)
    print(f"wrote {path}")
    return 0


def cmd_schemas(args) -> int:
    from training.formats.errors import atomic_write_text
    from training.formats.json_schema import SCHEMAS, dumps
    from training.paths import REPO

    folder = args.output or REPO / "docs" / "schemas"
    stale = []
    for name, build in SCHEMAS.items():
        path, text = folder / name, dumps(build())
        if args.check:
            if not path.is_file() or path.read_text() != text:
                stale.append(name)
        else:
            atomic_write_text(path, text)
            print(f"wrote {path}")
    if stale:
        print(f"{folder}: out of date: {', '.join(stale)} (run 'nbrdf schemas')", file=sys.stderr)
        return 1
    if args.check:
        print(f"{folder}: up to date")
    return 0
