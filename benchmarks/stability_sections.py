"""Stability report sections (c) autoencoder and (d) sampling, written from the results of
`nbrdf ae-stability` and `nbrdf is-convergence`; then run `nbrdf stability report`.
Usage: python benchmarks/stability_sections.py"""

from __future__ import annotations

import json
from pathlib import Path

from training.stability.report import write_section

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def autoencoder() -> None:
    d = json.loads((RESULTS / "ae_stability.json").read_text())
    rows = [
        "| latents | NaN | negative | albedo > 1 | after clamping | out of distribution |",
        "|---|---|---|---|---|---|",
    ]
    for sigma, g in d["gaussian"].items():
        b, a = g["before_clamp"], g["after_clamp"]
        rows.append(
            f"| Gaussian, {sigma} sigma ({b['n']}) | {b['nan']:.0%} | {b['negative']:.0%} "
            f"| {b['albedo_over_1']:.0%} | {a['non_physical']:.0%} non-physical "
            f"| {b['out_of_distribution']:.0%} |"
        )
    ext = d["extrapolation"]["per_t"]
    worst = max(ext, key=lambda r: r["non_physical"])
    summary = (
        "Decoded materials from latents outside the training hull (directional albedo above 1 "
        "by a Monte Carlo check at several incidence angles; NaN; negative values):\n\n"
        + "\n".join(rows)
        + "\n\nExtrapolation t in [-0.5, 1.5] between library pairs: "
        + (
            f"at most {worst['non_physical']:.0%} non-physical (t = {worst['t']:.1f})."
            if worst["non_physical"] > 0
            else "no non-physical decode at any t."
        )
        + " The API flags latents "
        f"whose Mahalanobis distance exceeds {d['ood_mahalanobis']:.1f} (a threshold set from "
        "the training latents) as out of distribution and clamps non-physical ones towards the "
        "training mean (`Bundle.flags`, `clamp_latents`). Details: docs/results.md, "
        "Autoencoder."
    )
    write_section(
        RESULTS, "autoencoder", "c", d["command"], summary, "benchmarks/results/ae_stability.png"
    )


def sampling() -> None:
    parts, commands = [], []
    for scene in ("sphere-env", "veach"):
        p = RESULTS / f"is_convergence_{scene}.json"
        if not p.exists():
            continue
        doc = json.loads(p.read_text())
        commands.append(doc["command"])
        s = doc["summary"]
        parts.append(
            f"- {scene}: at 64 spp, of the 20 test materials fitted Phong loses to cosine "
            f"sampling on {s['materials_where_phong-fitted_loses_to_cosine']}, predicted Phong on "
            f"{s['materials_where_phong-predicted_loses_to_cosine']}, predicted GGX on "
            f"{s['materials_where_ggx-predicted_loses_to_cosine']}; mean RMSE predicted Phong / "
            f"cosine {s['phong_predicted_over_cosine_64spp']:.2f}."
        )
    summary = (
        "\n".join(parts)
        + "\n- The losers are the diffuse, multi-lobe and sheen-like materials (fabrics, rubbers, "
        "polyethylene, delrin): cosine is near-optimal there and a half-vector lobe takes samples "
        "away from it; the defensive cosine share (>= 1 %) bounds the variance. Out-of-"
        "distribution latents drive the predictor to its clip bounds (valid, unbiased, arbitrary) "
        "and are flagged. Details and per-material lists: docs/results.md, Importance sampling."
    )
    write_section(
        RESULTS,
        "sampling",
        "d",
        "; ".join(commands),
        summary,
        "benchmarks/results/is_convergence_sphere-env.png",
    )


def main() -> None:
    autoencoder()
    sampling()


if __name__ == "__main__":
    main()
