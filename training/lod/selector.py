"""The LOD selector: the cheapest candidate whose SSIM loss meets the budget.

Loss of a candidate at ``pixels`` = 1 - SSIM of its sphere render against the reference's
(``training.lod.table``), under the requested lighting ('directional', 'environment' or 'all' =
the worse of the two). Between the measured sizes the next larger measured size is used, and
the loss at a size is the largest loss measured at that size or any smaller one (a running
maximum), so the answer is conservative and monotone: a smaller on-screen size or a looser
budget never picks a more expensive model. Above the largest measured size the largest one is
used and the answer says so.

Cost order (``cost_order``): by the moderngl shading time per 256 x 256 frame of the chosen
cost model (``lod_gl_timing.json``, ``benchmarks.gl_costs``): ``cold`` (the default, what the API
answered before the choice existed), networks drawn with the uniform-block program (a
material's first renders in the server), or ``warm``, with the material's baked program
(weights as constants: the server's steady state and the browser's). Measured costs carry a
95 % interval of their median; a candidate is measurably cheaper than another when its
interval lies wholly below the other's, and then always comes first. Everywhere else (the
intervals overlap: the measurement cannot tell them apart) the static order decides: analytic
models, then networks by size, i.e. by multiply-adds, the isotropic network before the
``hd6-aniso`` one of the same width. Without measured costs the static order alone is used
(with costs but no intervals, as in a version-1 file, by the shading time itself). An
``nbrdf-WxW-aniso`` network has its own measured costs where the file has them (``costs_of``:
itself), else those of ``nbrdf-WxW``. The material's full network (the 675-weight
``nbrdf-21x21``; ``nbrdf-21x21-aniso`` for an anisotropic material, the entry's
``full``) is always last and is the answer when nothing cheaper meets the budget, or when the
material has no table.

Data decides the input: every measured candidate competes on its loss, so an isotropic
candidate is chosen for a material marked anisotropic when it meets the budget (a nearly
isotropic material), and the anisotropic input is spent only where no isotropic candidate is
good enough. Isotropic materials have no anisotropic candidates in the table.
"""

from __future__ import annotations

import math
from typing import Any, Literal, get_args

from training.lod.candidates import FULL, every_candidate

Lighting = Literal["all", "directional", "environment"]
"""the lighting a loss is measured under; 'all': the worse of the two"""
LIGHTING_CHOICES: tuple[Lighting, ...] = get_args(Lighting)
NO_TABLE = "no LOD table computed for this material: the full 675-weight network is used"


def check_request(
    pixels: Any, budget: Any, lighting: Lighting = "all"
) -> tuple[int, float, Lighting]:
    """Validated (pixels, budget, lighting); ValueError naming the bad value."""
    if isinstance(pixels, bool) or not isinstance(pixels, int | float) or pixels != int(pixels):
        raise ValueError(f"pixels must be an integer, got {pixels!r}")
    if not 1 <= int(pixels) <= 16384:
        raise ValueError(f"pixels must be in [1, 16384], got {pixels}")
    if isinstance(budget, bool) or not isinstance(budget, int | float) or not math.isfinite(budget):
        raise ValueError(f"budget must be a finite number, got {budget!r}")
    if not 0 <= budget <= 1:
        raise ValueError(f"budget (largest SSIM loss, 1 - SSIM) must be in [0, 1], got {budget}")
    if lighting not in LIGHTING_CHOICES:
        raise ValueError(f"lighting must be one of {', '.join(LIGHTING_CHOICES)}, got {lighting!r}")
    return int(pixels), float(budget), lighting


CostModel = Literal["cold", "warm"]
COST_MODELS: tuple[CostModel, ...] = get_args(CostModel)
"""cold: networks drawn with the uniform-block program; warm: with the material's baked
program (``benchmarks.gl_costs.COST_MODELS``)"""
DEFAULT_COST_MODEL: CostModel = "cold"


def check_cost_model(cost_model: CostModel) -> CostModel:
    if cost_model not in COST_MODELS:
        raise ValueError(f"cost_model must be one of {', '.join(COST_MODELS)}, got {cost_model!r}")
    return cost_model


def gl_candidates(gl: dict | None, cost_model: CostModel = DEFAULT_COST_MODEL) -> dict:
    """name -> {shading_ms, frame_ms, shading: {median, ci95, ...}} of ``cost_model`` at the
    file's basis size; a version-1 file (top-level ``candidates`` only) is the cold model."""
    check_cost_model(cost_model)
    if not gl:
        return {}
    if "models" in gl:
        m = gl["models"].get(cost_model)
        if not m:
            return {}
        basis = str(m.get("basis_size", gl.get("basis_size", 256)))
        return m.get("sizes", {}).get(basis, {}).get("candidates", {})
    return gl.get("candidates", {}) if cost_model == "cold" else {}


def candidate_costs(
    costs: dict | None, gl: dict | None, cost_model: CostModel = DEFAULT_COST_MODEL
) -> dict[str, dict]:
    """name -> {kind, hidden, input, anisotropic, memory_bytes, mult_adds, gl_ms, gl_ms_ci95,
    gl_frame_ms, cost_model, torch_evals_per_s, costs_of}; ``gl_ms``: the shading time of
    ``cost_model``; ``costs_of``: the candidate whose measured GL costs are used (an
    anisotropic network without its own measurement gets those of the isotropic one of the
    same width)."""
    out = {}
    gl_c = gl_candidates(gl, cost_model)
    cpu_c = (costs or {}).get("candidates", {})
    for name, c in every_candidate().items():
        src = name if name in gl_c or (not gl_c and name in cpu_c) else c.base
        g = gl_c.get(src, {})
        ci = (g.get("shading") or {}).get("ci95")
        cpu = cpu_c.get(name) or cpu_c.get(c.base, {})
        out[name] = {
            "kind": c.kind,
            "hidden": list(c.hidden) if c.hidden else None,
            "input": c.input,
            "anisotropic": c.anisotropic,
            "memory_bytes": c.memory_bytes,
            "mult_adds": c.mult_adds,
            "gl_ms": g.get("shading_ms"),
            "gl_ms_ci95": list(ci) if ci else None,
            "gl_frame_ms": g.get("frame_ms"),
            "cost_model": cost_model,
            "torch_evals_per_s": cpu.get("evals_per_s"),
            "costs_of": src,
        }
    return out


def static_rank(n: str) -> tuple:
    """The static order: analytic models, then networks by size (multiply-adds), the
    isotropic network before the ``hd6-aniso`` one of the same width."""
    cands = every_candidate()
    static = {m: i for i, m in enumerate(cands)}
    c = cands.get(n)
    return (static.get(c.base, len(static)), c.anisotropic, n) if c else (len(static), True, n)


def _interval(c: dict) -> tuple[float, float]:
    ms = c["gl_ms"]
    ci = c.get("gl_ms_ci95")
    return (min(ci[0], ms), max(ci[1], ms)) if ci else (ms, ms)


def cheaper(costs: dict[str, dict], a: str, b: str) -> bool:
    """``a`` is measurably cheaper than ``b``: the upper end of ``a``'s interval lies below the
    lower end of ``b``'s (without intervals: a smaller shading time)."""
    return _interval(costs[a])[1] < _interval(costs[b])[0]


def cost_order(costs: dict[str, dict], full: str = FULL) -> list[str]:
    """Candidate names, cheapest first, ``full`` last: the measured candidates in the static
    order, except that a candidate measurably cheaper than another (``cheaper``) always comes
    before it (the static order decides wherever the measurement cannot); then candidates
    without a measured cost (static order)."""
    measured = sorted(
        (n for n in costs if n != full and costs[n]["gl_ms"] is not None), key=static_rank
    )
    out: list[str] = []
    while measured:  # the first in static order that nothing left is measurably cheaper than
        n = next(n for n in measured if not any(cheaper(costs, m, n) for m in measured))
        out.append(n)
        measured.remove(n)
    rest = sorted((n for n in costs if n not in out and n != full), key=static_rank)
    return out + rest + ([full] if full in costs else [])


def losses_at(scores: dict, pixels: int, lighting: Lighting) -> tuple[float, float, int, bool]:
    """(SSIM loss, MAE, table size used, extrapolated) of one candidate's ``scores``."""
    sizes = sorted(int(s) for s in scores)
    use = next((s for s in sizes if s >= pixels), sizes[-1])
    lights = ("directional", "environment") if lighting == "all" else (lighting,)
    loss, mae = 0.0, 0.0
    for s in sizes:
        if s > use:
            break
        for li in lights:
            loss = max(loss, 1.0 - scores[str(s)][li]["ssim"])
            mae = max(mae, scores[str(s)][li]["mae"])
    return loss, mae, use, pixels > sizes[-1]


def choose(
    name: str,
    entry: dict | None,
    pixels: int,
    budget: float,
    lighting: Lighting = "all",
    costs: dict[str, dict] | None = None,
) -> dict:
    """The choice for one material and why: every candidate's loss, cost and verdict."""
    pixels, budget, lighting = check_request(pixels, budget, lighting)
    costs = costs or candidate_costs(None, None)
    base = {
        "material": name,
        "pixels": pixels,
        "budget": budget,
        "lighting": lighting,
        "cost_model": costs[FULL].get("cost_model", DEFAULT_COST_MODEL),
        "input": "hd6",
        "anisotropic": False,
    }
    if entry is None:
        full = {"candidate": FULL, **costs[FULL]}
        return {**base, "choice": full, "reason": NO_TABLE, "table": False, "candidates": []}
    aniso = bool(entry.get("anisotropic", False))
    full = entry.get("full", FULL)
    full_text = "the full 675-weight network" + ("" if full == FULL else f" ({full})")
    base.update(anisotropic=aniso, reference=entry.get("reference"), full=full)
    rows, pick = [], None
    for n in cost_order(costs, full):
        cand = entry["candidates"].get(n)
        if cand is None or n not in costs:
            continue
        loss, mae, used, extra = losses_at(cand["scores"], pixels, lighting)
        ok = loss <= budget
        rows.append(
            {"candidate": n, **costs[n], "ssim_loss": loss, "mae": mae, "meets_budget": bool(ok)}
        )
        if ok and pick is None:
            pick = rows[-1]
    table_px = used if rows else None
    if pick is None:
        pick = next((r for r in rows if r["candidate"] == full), {"candidate": full, **costs[full]})
        why = (
            f"no cheaper candidate has SSIM loss <= {budget:g} at {table_px} px "
            f"({lighting}); {full_text} is used"
        )
    elif pick["candidate"] == full:
        why = (
            f"only {full_text} has SSIM loss <= {budget:g} at {table_px} px "
            f"({lighting}): {pick['ssim_loss']:.4g}"
        )
    else:
        why = (
            f"{pick['candidate']} is the cheapest candidate with SSIM loss <= {budget:g} at "
            f"{table_px} px ({lighting}): {pick['ssim_loss']:.4g}"
        )
    if rows and extra:
        why += f"; {pixels} px is above the largest measured size, scores of {table_px} px used"
    base["input"] = pick.get("input", "hd6")
    return {
        **base,
        "choice": pick,
        "reason": why,
        "table": True,
        "table_pixels": table_px,
        "candidates": rows,
    }
