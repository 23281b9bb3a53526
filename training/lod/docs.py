"""The "Speed against accuracy and level of detail" section of ``docs/benchmarks.md``, written
from the saved results by ``nbrdf bench --docs docs/benchmarks.md`` (other sections untouched)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from training.lod.charts import aggregate
from training.lod.selector import candidate_costs, cost_order

HEADING = "## Speed against accuracy and level of detail"


def _f(v, fmt: str = ".3g") -> str:
    return "-" if v is None else format(v, fmt)


def section(table: dict, costs_doc, gl_doc, res: Path) -> str:
    costs = candidate_costs(costs_doc, gl_doc)
    order = cost_order(costs)
    cfg = table.get("config", {})
    live = {m.get("run") for m in table["materials"].values()}
    runs = [r for r in table.get("runs", []) if r.get("id") in live or None in live]
    n_mat = len(table["materials"])
    n_rgl = sum(m["reference"] == "rgl-measured" for m in table["materials"].values())
    lines = [
        HEADING,
        "",
        f"Scene: {n_mat} materials ({n_mat - n_rgl} of the autoencoder's test split, scored "
        f"against their released 675-weight network; {n_rgl} RGL measurements, scored against "
        "the measured `.bsdf` ground truth). Candidates per material: Blinn-Phong, GGX and "
        "Cook-Torrance (each with Lambert diffuse; `training.baselines.fit_baseline`), NBRDFs of "
        "hidden widths 4, 8, 12, 16 (two layers) distilled from the 675-weight network with "
        "`fit_sets` on a reduced recipe, and the 675-weight network itself. Accuracy: "
        "display-space SSIM and MAE of sphere renders at "
        f"{', '.join(map(str, cfg.get('pixels', [])))} px, directional lights at "
        f"{', '.join(f'{t:g}' for t in cfg.get('light_thetas_deg', []))} deg and the "
        f"procedural environment ({cfg.get('env_samples')} samples/pixel). Distillation: "
        f"{cfg.get('samples')} pairs ({cfg.get('sampling', 'hemisphere')} sampling), "
        f"{cfg.get('max_epochs')} epochs, batch {cfg.get('batch_size')}, lr {cfg.get('lr')} "
        "one-cycle"
        + (", straight-through gradient at the output clamp" if cfg.get("straight_through") else "")
        + f"; analytic fits on "
        f"{cfg.get('analytic_samples')} pairs, {cfg.get('analytic_steps')} Adam steps per start.",
        "",
        "Reproduce: `nbrdf lod-table` (the table: `benchmarks/results/lod_table.json`, "
        "`lod_weights.npz`), `python -m server.lod_gl` (moderngl frame times), "
        "`nbrdf bench --run` (torch CPU costs, then every chart from the saved results; "
        "`nbrdf bench` alone only redraws).",
        "",
    ]
    if runs:
        lines += [
            "Table runs: "
            + "; ".join(
                f"`{r['command']}` ({r['date']}, "
                f"{sum(r['timing_s'].values()):.0f} s for {len(r['materials'])} materials)"
                for r in runs
            ),
            "",
        ]
    gl_name = (gl_doc or {}).get("renderer", "not measured")
    lines += [
        f"Costs (moderngl: `{gl_name}`, 256x256 sphere, median of "
        f"{(gl_doc or {}).get('repeats', '-')} frames; shading = frame - the frame of an empty "
        "material; torch: float32, 1 thread, 1e6 pairs):",
        "",
        "| candidate | bytes | mult-adds | GL shading ms | GL frame ms | torch evals/s |",
        "|---|---|---|---|---|---|",
    ]
    for n in order:
        c = costs[n]
        lines.append(
            f"| {n} | {c['memory_bytes']} | {_f(c['mult_adds'], 'd')} | {_f(c['gl_ms'])} | "
            f"{_f(c['gl_frame_ms'])} | {_f(c['torch_evals_per_s'], '.3g')} |"
        )
    agg = aggregate(table, costs)
    lines += [
        "",
        "Accuracy at 256 px (median over materials, worse of directional and "
        "environment lighting):",
        "",
        "| candidate | 1 - SSIM vs teacher | MAE vs teacher | 1 - SSIM vs RGL data | "
        "MAE vs RGL data |",
        "|---|---|---|---|---|",
    ]
    for n in order:
        t, r = agg.get("teacher", {}).get(n), agg.get("rgl-measured", {}).get(n)
        lines.append(
            f"| {n} | {_f(t and t['ssim_loss']['median'], '.4f')} | "
            f"{_f(t and t['mae']['median'], '.4f')} | {_f(r and r['ssim_loss']['median'], '.4f')}"
            f" | {_f(r and r['mae']['median'], '.4f')} |"
        )
    sav = res / "lod_savings.json"
    if sav.is_file():
        s = json.loads(sav.read_text())
        lines += [
            "",
            f"LOD savings on the {s['materials']}-material scene (selector: cheapest "
            "candidate with 1 - SSIM <= budget at that size; totals against always using "
            "the 675-weight network):",
            "",
            "| pixels | budget | shading time | memory | choices |",
            "|---|---|---|---|---|",
        ]
        for r in s["settings"]:
            ch = ", ".join(
                f"{k} {v}" for k, v in sorted(r["counts"].items(), key=lambda kv: -kv[1])
            )
            lines.append(
                f"| {r['pixels']} | {r['budget']:g} | {_f(r.get('gl_ratio'), '.1%')} | "
                f"{r['memory_ratio']:.1%} | {ch} |"
            )
    lines += [
        "",
        "Charts: `benchmarks/results/speed_accuracy.png` (aggregated), "
        "`speed_accuracy_materials.png` (per material), `lod_savings.png`; also on the web app's "
        "Benchmarks page. Design and limits: `docs/lod.md`.",
        "",
    ]
    return "\n".join(lines)


def update_section(path: Path, table: dict, costs_doc, gl_doc, res: Path) -> None:
    from training.formats.errors import atomic_write_text

    text = path.read_text() if path.is_file() else "# Benchmarks\n"
    new = section(table, costs_doc, gl_doc, res)
    pat = re.compile(rf"^{re.escape(HEADING)}\n.*?(?=^## |\Z)", re.S | re.M)
    if pat.search(text):
        text = pat.sub(lambda _: new + "\n", text, count=1)
    else:
        text = text.rstrip("\n") + "\n\n\n" + new
    atomic_write_text(path, text)
