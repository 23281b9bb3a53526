"""Add autoencoder runs to ``benchmarks/results/ae_ablation.json`` (test and train split
metrics, the protocol of ``ae_table2.json``), keeping the rows already there.

    .venv/bin/python benchmarks/ae_ablation.py "LABEL=runs/<run>/autoencoder.pt" ...

LABEL should name the ``nbrdf train-ae`` options of the run; each run's report.json (epochs,
train seconds, command) is stored with it when present.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

OUT = Path("benchmarks/results/ae_ablation.json")


def main() -> int:
    from training.autoencoder.data import load_data
    from training.autoencoder.evaluate import reconstruction_table

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="LABEL=path/to/autoencoder.pt")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    doc = json.loads(args.out.read_text()) if args.out.is_file() else {"runs": {}}
    data = load_data(None)
    for spec in args.runs:
        label, sep, path = spec.partition("=")
        if not sep or not Path(path).is_file():
            raise SystemExit(f"expected LABEL=existing/autoencoder.pt, got {spec!r}")
        row: dict = {}
        for split in ("test", "train"):
            res, _, _ = reconstruction_table(data, {"ae": Path(path)}, False, data.split[split])
            row[split] = {k: v for k, v in res["ae"].items() if k != "per_material"}
            if split == "test":
                row["test_per_material_ssim"] = {
                    n: v["ssim"] for n, v in res["ae"]["per_material"].items()
                }
        report = Path(path).parent / "report.json"
        if report.is_file():
            rep = json.loads(report.read_text())
            row["train_seconds"] = rep.get("train_seconds")
            row["command"] = rep.get("command")
            row["config"] = rep.get("config")
        doc["runs"][label] = row
        t, tr = row["test"], row["train"]
        print(
            f"{label}: test SSIM {t['ssim']['mean']:.4f} MAE {t['mae']['mean']:.4f} "
            f"RMSE {t['rmse']['mean']:.4f}; train SSIM {tr['ssim']['mean']:.4f}"
        )
        args.out.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
