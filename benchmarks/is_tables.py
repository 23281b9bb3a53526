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


def stability_line(doc: dict) -> str:
    """The per-scene bullet of "### Stability": median ratio and the materials that lose."""
    import numpy as np

    i64 = doc["methods"]["cosine"]["spp"].index(64)

    def per(m: str) -> np.ndarray:
        return np.array([row[i64] for row in doc["methods"][m]["rmse"]["per_material"]])

    cos, pred, fit = per("cosine"), per("phong-predicted"), per("phong-fitted")
    names = doc["materials"]
    worst = names[int(np.argmax(cos))]
    lose_p = [n for n, a, c in zip(names, pred, cos) if a > c]
    lose_f = [n for n, a, c in zip(names, fit, cos) if a > c]
    return (
        f"- {doc['scene']}: median over materials of predicted-Phong / cosine RMSE at 64 spp = "
        f"{np.median(pred / cos):.2f} (the mean is dominated by the materials where cosine is "
        f"worst, e.g. {worst}). Predicted Phong loses to cosine on {len(lose_p)}: "
        f"{', '.join(lose_p) or 'none'}; fitted Phong loses on {len(lose_f)}: "
        f"{', '.join(lose_f) or 'none'}."
    )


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
        line = re.compile(rf"^- {re.escape(doc['scene'])}: median over materials of .*$", re.M)
        text = line.sub(lambda m, d=doc: stability_line(d), text)
        print(f"{path.name}: {'updated' if n else 'section not found'}")
    DOCS.write_text(text)


if __name__ == "__main__":
    main()
