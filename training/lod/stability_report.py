"""Markdown summaries of stability sections (a) and (b) from their measured numbers."""

from __future__ import annotations

import numpy as np


def grazing_summary(maps: dict[str, np.ndarray], mirror: list[dict], recipe: str = "") -> str:
    lines = [
        "Released 675-weight NBRDFs against the measured RGL data (Mitsuba 3 `.bsdf`), paper "
        "Eq. 1 error per pair on 200k uniform hemisphere pairs, binned by theta_i and theta_o "
        "(10 degree bins; figure: one map per material).",
        "",
        "| material | mean error | theta_i < 60 | theta_i >= 80 | theta_o >= 80 | worst bin |",
        "|---|---|---|---|---|---|",
    ]
    for name, m in maps.items():
        worst = np.unravel_index(np.nanargmax(m), m.shape)
        lines.append(
            f"| {name} | {np.nanmean(m):.4f} | {np.nanmean(m[:6]):.4f} | "
            f"{np.nanmean(m[8:]):.4f} | {np.nanmean(m[:, 8:]):.4f} | "
            f"theta_i {worst[0] * 10}-{worst[0] * 10 + 10}, theta_o {worst[1] * 10}-"
            f"{worst[1] * 10 + 10}: {np.nanmax(m):.4f} |"
        )
    lines += [
        "",
        "Mirror-like materials: analytic GGX (kd 0.02, ks 0.9) at shrinking roughness, fitted by "
        f"a 675-weight NBRDF with the LOD table's reduced recipe ({recipe}); the peak ratio is "
        "fit / truth at the mirror direction for theta_i = 0, 30, 60, 75 degrees. A ratio far "
        "below 1 means the fit misses the mirror peak: sharp lobes need a longer fit than this.",
        "",
        "| GGX alpha | held-out Eq. 1 | error, theta_i >= 80 | error, all | peak fit/true |",
        "|---|---|---|---|---|",
    ]
    for r in mirror:
        peaks = ", ".join(f"{v:.3g}" for v in r["peak_ratio"])
        lines.append(
            f"| {r['alpha']:g} | {r['heldout_loss']:.4f} | {r['grazing_error']:.4f} | "
            f"{r['overall_error']:.4f} | {peaks} |"
        )
    return "\n".join(lines)


def analytic_summary(rows: dict[str, dict[str, list]]) -> str:
    lines = [
        "Analytic fits to the measured RGL data from random starts (roughness / exponent drawn "
        "log-uniformly over its whole range, colours at the default start), 100 Adam steps of "
        "the `training.baselines.fit` recipe (lr 0.05, cosine) on 8k pairs each, no L-BFGS. "
        "Spread = (worst - best) / best final loss; a failure is a non-finite loss or one "
        "more than 25 % above the best start.",
        "",
        "| material | model | best | worst | spread | failures |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in rows.items():
        for m, v in r.items():
            ok = [x for x in v if x is not None]
            if not ok:
                lines.append(f"| {name} | {m} | - | - | - | {len(v)} of {len(v)} |")
                continue
            best, worst = min(ok), max(ok)
            fail = sum(x is None or x > 1.25 * best for x in v)
            lines.append(
                f"| {name} | {m} | {best:.4f} | {worst:.4f} | {(worst - best) / best:.2f} | "
                f"{fail} of {len(v)} |"
            )
    return "\n".join(lines)
