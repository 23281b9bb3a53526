"""The LOD selector: the cheapest candidate whose SSIM loss meets the budget.

Loss of a candidate at ``pixels`` = 1 - SSIM of its sphere render against the reference's
(``training.lod.table``), under the requested lighting ('directional', 'environment' or 'all' =
the worse of the two). Between the measured sizes the next larger measured size is used, and
the loss at a size is the largest loss measured at that size or any smaller one (a running
maximum), so the answer is conservative and monotone: a smaller on-screen size or a looser
budget never picks a more expensive model. Above the largest measured size the largest one is
used and the answer says so.

Cost order: the moderngl shading time per 256 x 256 frame when measured (``lod_gl_timing.json``),
else the candidates' static order (analytic, then networks by size); at equal cost the
isotropic candidate comes first (an ``nbrdf-WxW-aniso`` network has the measured costs of
``nbrdf-WxW``), so ties go to the 6-input isotropic encoding. The material's full network (the
675-weight ``nbrdf-21x21``; ``nbrdf-21x21-aniso`` for an anisotropic material, the entry's
``full``) is always last and is the answer when nothing cheaper meets the budget, or when the
material has no table.

Data decides the input: every measured candidate competes on its loss, so an isotropic
candidate is chosen for a material marked anisotropic when it meets the budget (a nearly
isotropic material), and the anisotropic input is spent only where no isotropic candidate is
good enough. Isotropic materials have no anisotropic candidates in the table.
"""

from __future__ import annotations

import math
from typing import Any

from training.lod.candidates import FULL, every_candidate

LIGHTING_CHOICES = ("all", "directional", "environment")
NO_TABLE = "no LOD table computed for this material: the full 675-weight network is used"


def check_request(pixels: Any, budget: Any, lighting: str = "all") -> tuple[int, float, str]:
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


def candidate_costs(costs: dict | None, gl: dict | None) -> dict[str, dict]:
    """name -> {kind, hidden, input, anisotropic, memory_bytes, mult_adds, gl_ms, gl_frame_ms,
    torch_evals_per_s, costs_of}; ``costs_of``: the candidate whose measured costs are used
    (an anisotropic network gets those of the isotropic one of the same width)."""
    out = {}
    gl_c = (gl or {}).get("candidates", {})
    cpu_c = (costs or {}).get("candidates", {})
    for name, c in every_candidate().items():
        src = name if name in gl_c or name in cpu_c else c.base
        out[name] = {
            "kind": c.kind,
            "hidden": list(c.hidden) if c.hidden else None,
            "input": c.input,
            "anisotropic": c.anisotropic,
            "memory_bytes": c.memory_bytes,
            "mult_adds": c.mult_adds,
            "gl_ms": gl_c.get(src, {}).get("shading_ms"),
            "gl_frame_ms": gl_c.get(src, {}).get("frame_ms"),
            "torch_evals_per_s": cpu_c.get(src, {}).get("evals_per_s"),
            "costs_of": src,
        }
    return out


def cost_order(costs: dict[str, dict], full: str = FULL) -> list[str]:
    """Candidate names, cheapest first (isotropic before anisotropic at equal cost); ``full``
    last."""
    cands = every_candidate()
    static = {n: i for i, n in enumerate(cands)}

    def tie(n: str):
        c = cands.get(n)
        return (static.get(c.base, len(static)), c.anisotropic) if c else (len(static), True)

    def key(n: str):
        ms = costs[n]["gl_ms"]
        return (n == full, ms if ms is not None else math.inf, *tie(n), n)

    if all(costs[n]["gl_ms"] is None for n in costs):
        return sorted(costs, key=lambda n: (n == full, *tie(n), n))
    return sorted(costs, key=key)


def losses_at(scores: dict, pixels: int, lighting: str) -> tuple[float, float, int, bool]:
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
    lighting: str = "all",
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
