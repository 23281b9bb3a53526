"""Regenerate the convergence tables of docs/benchmarks.md ("### Convergence, <scene>") from
benchmarks/results/is_convergence_<scene>.json. Usage: python benchmarks/is_tables.py"""

from __future__ import annotations

import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs" / "benchmarks.md"


def table(doc: dict) -> str:
    s = doc["summary"]
    rmse64, rmse_eq = dict(s["rmse_at_64spp"]), dict(s["rmse_at_equal_time"])
    i64 = doc["methods"]["cosine"]["spp"].index(64)
    rows = [
        "| method | RMSE at 64 spp | RMSE at equal time (cosine's 64-spp time) | PSNR at 64 spp "
        "| materials losing to cosine at 64 spp |",
        "|---|---|---|---|---|",
    ]
    for m in doc["methods"]:
        psnr = doc["methods"][m]["psnr"]["mean"][i64]
        lose = s.get(f"materials_where_{m}_loses_to_cosine", "")
        rows.append(f"| {m} | {rmse64[m]:.4f} | {rmse_eq[m]:.4f} | {psnr:.1f} | {lose} |")
    a, b = s["phong_predicted_over_cosine_64spp"], s["phong_predicted_over_fitted_64spp"]
    rows += [
        "",
        f"Goal: predicted-Phong / cosine RMSE at 64 spp = {a:.3f} (<= 0.5: "
        f"{'met' if a <= 0.5 else 'NOT met'}); predicted / fitted Phong = {b:.3f} (<= 1.10: "
        f"{'met' if b <= 1.10 else 'NOT met'}); at equal time predicted / cosine = "
        f"{s['phong_predicted_over_cosine_equal_time']:.3f}.",
    ]
    return "\n".join(rows)


def main() -> None:
    text = DOCS.read_text()
    for path in sorted((REPO / "benchmarks" / "results").glob("is_convergence_*.json")):
        doc = json.loads(path.read_text())
        pattern = re.compile(
            rf"(### Convergence, {re.escape(doc['scene'])}.*?)\| method \| RMSE at 64 spp.*?"
            r"at equal time predicted / cosine = [0-9.]+\.",
            re.S,
        )
        text, n = pattern.subn(lambda m, d=doc: m.group(1) + table(d), text)
        print(f"{path.name}: {'updated' if n else 'section not found'}")
    DOCS.write_text(text)


if __name__ == "__main__":
    main()
