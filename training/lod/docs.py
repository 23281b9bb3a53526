"""The "Speed against accuracy and level of detail" section of ``docs/benchmarks.md``, written
from the saved results by ``nbrdf bench --docs docs/benchmarks.md`` (other sections untouched)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from training.lod.charts import aggregate
from training.lod.selector import COST_MODELS, candidate_costs, cheaper, cost_order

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


def _counts(c: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(c.items(), key=lambda kv: (-kv[1], kv[0])))


def _savings_table(s: dict, what: str, warm: dict | None = None) -> list[str]:
    """``s``: the cold (default) model's report of a scene; ``warm``: the warm model's."""
    lines = [
        "",
        f"LOD savings on {what} ({s['materials']} materials; selector: cheapest candidate "
        "with 1 - SSIM <= budget at that size, in the order of each cost model; totals against "
        "always using the 675-weight network; cold: uniform-block programs, warm: baked "
        "programs):",
        "",
        "| pixels | budget | GL shading, cold | GL shading, warm | memory, cold | memory, warm "
        "| choices (cold order) | choices (warm order) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(s["settings"]):
        w = (warm or {}).get("settings", [None] * (i + 1))[i]
        same = w is not None and w["counts"] == r["counts"]
        lines.append(
            f"| {r['pixels']} | {r['budget']:g} | {_f(r.get('gl_ratio'), '.1%')} | "
            f"{_f(w and w.get('gl_ratio'), '.1%')} | {r['memory_ratio']:.1%} | "
            f"{_f(w and w['memory_ratio'], '.1%')} | {_counts(r['counts'])} | "
            f"{'same' if same else ('-' if w is None else _counts(w['counts']))} |"
        )
    return lines


def _gl_cell(gl: dict | None, model: str, size: int, name: str) -> str:
    """'median [lo, hi]' of a candidate's shading time (ms) under ``model`` at ``size``."""
    if gl and "models" not in gl:  # version 1: the cold model at one size, no interval
        v = gl.get("candidates", {}).get(name) if model == "cold" else None
        return "-" if v is None else _f(v.get("shading_ms"))
    try:
        sh = gl["models"][model]["sizes"][str(size)]["candidates"][name]["shading"]
    except (KeyError, TypeError):
        return "-"
    return f"{sh['median']:.3g} [{sh['ci95'][0]:.3g}, {sh['ci95'][1]:.3g}]"


def _cpu_cell(costs_doc: dict | None, name: str, batch: str | None = None) -> str:
    doc = costs_doc or {}
    if "batches" in doc:
        v = doc["batches"].get(batch or str(doc.get("basis_batch")), {}).get(name)
        if not v:
            return "-"
        e = v["evals_per_s"]
        return f"{e['median']:.3g} [{e['ci95'][0]:.3g}, {e['ci95'][1]:.3g}]"
    v = doc.get("candidates", {}).get(name)
    return "-" if not v else f"{v['evals_per_s']:.3g}"


def _order_text(costs: dict) -> str:
    """'a ~ b < c ...': ``cost_order``, '<' where the left one is measurably cheaper than the
    right one, '~' where the measurement cannot tell them apart (the static order decides);
    then, for each candidate, the first later one it is measurably cheaper than."""
    order = [n for n in cost_order(costs) if costs[n]["gl_ms"] is not None]
    out = order[:1]
    for a, b in zip(order, order[1:]):
        out += ["<" if cheaper(costs, a, b) else "~", b]
    text = " ".join(f"`{x}`" if x not in "<~" else x for x in out)
    firsts = []
    for i, a in enumerate(order):
        b = next((b for b in order[i + 1 :] if cheaper(costs, a, b)), None)
        if b is not None and not (i + 1 < len(order) and order[i + 1] == b):
            firsts.append(f"`{a}` < `{b}`")
    if firsts:
        text += "; measurably cheaper beyond the next: " + ", ".join(firsts)
    return text


def _cost_lines(costs_doc: dict | None, gl_doc: dict | None) -> list[str]:
    gl = gl_doc or {}
    sizes = gl.get("sizes", [gl.get("size", 256)])
    basis = gl.get("basis_size", gl.get("size", 256))
    cpu = costs_doc or {}
    batch = cpu.get("basis_batch")
    lines = [
        f"Costs (moderngl: `{gl.get('renderer', 'not measured')}`, sphere of {basis} px, "
        f"{gl.get('rounds', gl.get('repeats', '-'))} interleaved rounds at "
        f"{' and '.join(map(str, sizes))} px (`{gl.get('command', 'python -m server.lod_gl')}`, "
        f"{gl.get('date', '-')}, {gl.get('wall_s', '-')} s, load average "
        f"{gl.get('load_average_start', '-')} at the start, {gl.get('load_average_end', '-')} "
        "at the end); shading = frame - the empty material's frame of the same round, median "
        "over rounds [95 % bootstrap interval of the median], ms per frame; cold: networks drawn "
        "with the uniform-block program, warm: with their baked program (analytic models: the "
        "same program in both); torch: float32, 1 thread, "
        + (
            f"batch {batch} pairs, {cpu.get('rounds')} interleaved rounds, median "
            f"[95 % interval] (`{cpu.get('command')}`, {cpu.get('date')}, load average "
            f"{cpu.get('load_average_start')} -> {cpu.get('load_average_end')}):"
            if batch
            else "best of 3 passes over 1e6 pairs:"
        ),
        "",
    ]
    head = ["candidate", "bytes", "mult-adds"]
    for m in COST_MODELS:
        head += [f"GL shading ms, {m}, {s} px" for s in sizes]
    head += [f"torch evals/s (batch {batch})" if batch else "torch evals/s"]
    if batch and "batches" in cpu:
        head += [f"torch evals/s (batch {b})" for b in cpu["batches"] if b != str(batch)]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    costs = candidate_costs(costs_doc, gl_doc)
    for n, c in costs.items():
        cells = [n, str(c["memory_bytes"]), _f(c["mult_adds"], "d")]
        for m in COST_MODELS:
            cells += [_gl_cell(gl_doc, m, s, n) for s in sizes]
        cells.append(_cpu_cell(costs_doc, n))
        if batch and "batches" in cpu:
            cells += [_cpu_cell(costs_doc, n, b) for b in cpu["batches"] if b != str(batch)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Cost order of the selector at {basis} px (`training.lod.selector.cost_order`: a "
        "candidate measurably cheaper than another, its interval wholly below the other's, "
        "comes first; elsewhere the static order decides: analytic, then networks by "
        "multiply-adds, isotropic before `hd6-aniso`; `<`: the left one measurably cheaper, "
        "`~`: not distinguishable; the full network is always last):",
        "",
    ]
    for m in COST_MODELS:
        lines.append(f"- {m}: {_order_text(candidate_costs(costs_doc, gl_doc, m))}")
    return lines


def _aniso_lines(doc: dict) -> list[str]:
    lines = [
        "",
        "Anisotropic materials (`nbrdf lod-table --aniso`, `training.lod.aniso`): the reference "
        "is the analytic `aniso-ggx` truth; candidates: the analytic isotropic fits, isotropic "
        "NBRDFs (`hd6` input; phi_h sampled uniformly and dropped at the input) of the table's "
        "widths and 21x21 on the table's pairs, and anisotropic NBRDFs (`hd6-aniso`, "
        f"`FitConfig(anisotropic=True)`) of the same widths on {doc.get('aniso_factor', 5)}x as "
        "many pairs, all fitted to the truth with the table's recipe otherwise. The "
        "`nbrdf-WxW-aniso` networks' costs are measured (costs table above); where they cannot "
        "be told apart from those of `nbrdf-WxW`, the isotropic one is preferred.",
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
        "Choices of the selector (1 - SSIM, worse of directional and environment; cold cost "
        "order, the warm one's named where it differs):",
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
            + " | ".join(
                f"{c['choice']} ({c['input']})"
                + (
                    f"; warm: {c['choice_warm']} ({c['input_warm']})"
                    if c.get("choice_warm", c["choice"]) != c["choice"]
                    else ""
                )
                for c in m["choices"]
            )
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
        "`flock /tmp/nbrdf-heavy.lock python -m server.lod_gl` (moderngl frame times of both "
        "cost models at 256 and 512 px, `benchmarks/results/lod_gl_timing.json`), "
        "`flock /tmp/nbrdf-heavy.lock nbrdf bench --run` (torch CPU costs, "
        "`lod_costs.json`, then every chart from the saved results; `nbrdf bench` alone only "
        "redraws; `--docs docs/benchmarks.md` rewrites this section).",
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
    lines += _cost_lines(costs_doc, gl_doc)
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
        warm = s.get("cost_models", {}).get("warm", {}).get("scenes", {})
        lines += _savings_table(scenes["sample"], "the sample scene", warm.get("sample"))
        if "library" in scenes:
            lines += _savings_table(scenes["library"], "the whole library", warm.get("library"))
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
