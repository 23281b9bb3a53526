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


def _short(command: str, most: int = 8) -> str:
    """A command with a long list of material names shown as '<N names>'."""
    parts = command.split()
    names = [i for i, a in enumerate(parts[2:], 2) if not a.startswith("-")]
    flags = [i for i, a in enumerate(parts) if a.startswith("-")]
    if len(names) <= most:
        return command
    first_flag = min(flags) if flags else len(parts)
    lead = [a for i, a in enumerate(parts[:first_flag]) if i < 2 or i not in names]
    n = sum(1 for i in names if i < first_flag)
    return " ".join([*lead, f"<{n} names>", *parts[first_flag:]])


def _savings_table(s: dict, what: str) -> list[str]:
    lines = [
        "",
        f"LOD savings on {what} ({s['materials']} materials; selector: cheapest candidate "
        "with 1 - SSIM <= budget at that size; totals against always using the 675-weight "
        "network):",
        "",
        "| pixels | budget | shading time | memory | choices |",
        "|---|---|---|---|---|",
    ]
    for r in s["settings"]:
        ch = ", ".join(f"{k} {v}" for k, v in sorted(r["counts"].items(), key=lambda kv: -kv[1]))
        lines.append(
            f"| {r['pixels']} | {r['budget']:g} | {_f(r.get('gl_ratio'), '.1%')} | "
            f"{r['memory_ratio']:.1%} | {ch} |"
        )
    return lines


def _aniso_lines(doc: dict) -> list[str]:
    lines = [
        "",
        "Anisotropic materials (`nbrdf lod-table --aniso`, `training.lod.aniso`): the reference "
        "is the analytic `aniso-ggx` truth; candidates: the analytic isotropic fits, isotropic "
        "NBRDFs (`hd6` input; phi_h sampled uniformly and dropped at the input) of the table's "
        "widths and 21x21 on the table's pairs, and anisotropic NBRDFs (`hd6-aniso`, "
        f"`FitConfig(anisotropic=True)`) of the same widths on {doc.get('aniso_factor', 5)}x as "
        "many pairs, all fitted to the truth with the table's recipe otherwise. An "
        "`nbrdf-WxW-aniso` network is given the measured costs of `nbrdf-WxW` (not measured "
        "separately: same weights and multiply-adds; its shader differs only in the input "
        "encoding); at equal cost the isotropic one is preferred.",
        "",
        "| material | pixels | best analytic | best hd6 NBRDF | best hd6-aniso NBRDF |",
        "|---|---|---|---|---|",
    ]
    for name, m in doc["materials"].items():
        for px, per in m["sizes"].items():
            cells = [
                "-" if per[k] is None else f"{per[k][0]} {per[k][1]:.4f}"
                for k in ("best_analytic", "best_isotropic_nbrdf", "best_anisotropic_nbrdf")
            ]
            lines.append(f"| {name} | {px} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Choices of the selector (1 - SSIM, worse of directional and environment):",
        "",
        "| material | "
        + " | ".join(
            f"{c['pixels']} px <= {c['budget']:g}"
            for c in next(iter(doc["materials"].values()))["choices"]
        )
        + " |",
        "|---|" + "---|" * len(next(iter(doc["materials"].values()))["choices"]),
    ]
    for name, m in doc["materials"].items():
        lines.append(
            f"| {name} (`{m['spec'].split(':', 1)[1]}`) | "
            + " | ".join(f"{c['choice']} ({c['input']})" for c in m["choices"])
            + " |"
        )
    return lines


def section(table: dict, costs_doc, gl_doc, res: Path) -> str:
    costs = candidate_costs(costs_doc, gl_doc)
    order = [n for n in cost_order(costs) if not costs[n]["anisotropic"]]
    cfg = table.get("config", {})
    live = {m.get("run") for m in table["materials"].values()}
    runs = [r for r in table.get("runs", []) if r.get("id") in live or None in live]
    mats = table["materials"]
    n_rgl = sum(m["reference"] == "rgl-measured" for m in mats.values())
    n_teach = sum(m["reference"] == "teacher" for m in mats.values())
    n_ana = sum(m["reference"] == "analytic" for m in mats.values())
    lines = [
        HEADING,
        "",
        f"Table: {n_teach + n_rgl} library materials ({n_teach} scored against their released "
        f"675-weight network, the teacher; {n_rgl} RGL measurements, scored against the "
        "measured `.bsdf` ground truth)"
        + (
            f" and {n_ana} anisotropic analytic materials (scored against the analytic "
            "`aniso-ggx` truth; below)"
            if n_ana
            else ""
        )
        + ". Candidates per library material: Blinn-Phong, GGX and "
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
        "Reproduce: `nbrdf lod-table` (the sample scene; the table: "
        "`benchmarks/results/lod_table.json`, `lod_weights.npz`), `nbrdf lod-table NAMES... "
        "--max-materials 30` (the rest of the library in chunks; skips materials already in the "
        "table), `nbrdf lod-table --aniso` (the anisotropic materials), "
        "`python -m server.lod_gl` (moderngl frame times), "
        "`nbrdf bench --run` (torch CPU costs, then every chart from the saved results; "
        "`nbrdf bench` alone only redraws).",
        "",
    ]
    if runs:
        lines += [
            "Table runs: "
            + "; ".join(
                f"`{_short(r['command'])}` ({r['date']}, "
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
        "Accuracy at 256 px (median over the library materials of the table: "
        f"{n_teach} against their teacher, {n_rgl} against RGL data; worse of directional and "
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
        scenes = s.get("scenes", {"sample": s})
        lines += _savings_table(scenes["sample"], "the sample scene")
        if "library" in scenes:
            lines += _savings_table(scenes["library"], "the whole library")
    ani = res / "lod_aniso.json"
    if ani.is_file() and json.loads(ani.read_text()).get("materials"):
        lines += _aniso_lines(json.loads(ani.read_text()))
    lines += [
        "",
        "Charts: `benchmarks/results/speed_accuracy.png` (aggregated), "
        "`speed_accuracy_materials.png` (per material of the sample scene and the anisotropic "
        "materials), `speed_accuracy_library.png` (spread over every library material), "
        "`lod_savings.png` (sample scene), `lod_savings_library.png` (library), `lod_aniso.png` "
        "(anisotropic materials); also on the web app's Benchmarks page. Design and limits: "
        "`docs/lod.md`.",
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
