"""The LOD selector: cheapest candidate meeting the budget, the full network otherwise, and
monotone in budget and on-screen size (on random tables and on the committed one)."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from training.lod import TABLE_PATH
from training.lod.candidates import FULL, all_candidates
from training.lod.selector import NO_TABLE, candidate_costs, check_request, choose, cost_order

SIZES = (32, 64, 128, 256)


def entry_from(losses: dict[str, dict[int, float]]) -> dict:
    """A table entry whose candidates have the given SSIM losses (both lightings)."""
    cands = {}
    for n, by_px in losses.items():
        sc = {}
        for px, loss in by_px.items():
            m = {"ssim": 1.0 - loss, "mae": loss / 3}
            sc[str(px)] = {"directional": m, "environment": m}
        cands[n] = {"scores": sc}
    return {"reference": "teacher", "anisotropic": False, "candidates": cands}


def gl_costs() -> dict:
    """Costs with measured GL shading times in the static order (and 21x21 the dearest)."""
    gl = {
        "candidates": {
            n: {"shading_ms": 0.1 * (i + 1), "frame_ms": 1.0 + 0.1 * i}
            for i, n in enumerate(all_candidates())
        }
    }
    return candidate_costs(None, gl)


def test_cheapest_meeting_budget_is_chosen():
    costs = gl_costs()
    order = cost_order(costs)
    assert order[-1] == FULL
    losses = {n: dict.fromkeys(SIZES, 0.1) for n in order}
    losses["nbrdf-8x8"] = dict.fromkeys(SIZES, 0.004)
    losses["nbrdf-16x16"] = dict.fromkeys(SIZES, 0.001)
    losses[FULL] = dict.fromkeys(SIZES, 0.0)
    e = entry_from(losses)
    r = choose("m", e, 64, 0.005, "all", costs)
    assert r["choice"]["candidate"] == "nbrdf-8x8"
    assert abs(r["choice"]["ssim_loss"] - 0.004) < 1e-12
    assert "cheapest" in r["reason"] and len(r["candidates"]) == len(order)
    assert [c["candidate"] for c in r["candidates"]] == order  # every candidate, cost order
    assert choose("m", e, 64, 0.002, "all", costs)["choice"]["candidate"] == "nbrdf-16x16"
    # nothing cheaper than the full network meets a zero budget...
    losses[FULL] = dict.fromkeys(SIZES, 0.01)
    r = choose("m", entry_from(losses), 64, 0.0, "all", costs)
    assert r["choice"]["candidate"] == FULL and "no cheaper candidate" in r["reason"]
    assert not any(c["meets_budget"] for c in r["candidates"])


def test_no_table_gives_full_network_with_reason():
    r = choose("m", None, 64, 0.005)
    assert r["choice"]["candidate"] == FULL and r["reason"] == NO_TABLE and not r["table"]


def test_between_and_beyond_measured_sizes_is_conservative():
    costs = gl_costs()
    losses = {n: dict.fromkeys(SIZES, 0.5) for n in all_candidates()}
    losses["ggx"] = {32: 0.001, 64: 0.02, 128: 0.003, 256: 0.004}
    e = entry_from(losses)
    assert choose("m", e, 32, 0.005, costs=costs)["choice"]["candidate"] == "ggx"
    # 40 px uses 64 px scores; 128 px takes the running max (0.02 at 64 px)
    assert choose("m", e, 40, 0.005, costs=costs)["choice"]["candidate"] == FULL
    assert choose("m", e, 128, 0.005, costs=costs)["choice"]["candidate"] == FULL
    r = choose("m", e, 1000, 0.05, costs=costs)
    assert r["choice"]["candidate"] == "ggx" and "above the largest measured size" in r["reason"]


@pytest.mark.parametrize(
    "pixels, budget, lighting",
    [
        (0, 0.1, "all"),
        (64, math.nan, "all"),
        (64, -0.1, "all"),
        (64, 1.5, "all"),
        (64, math.inf, "all"),
        (64.5, 0.1, "all"),
        (64, 0.1, "sunset"),
        (True, 0.1, "all"),
    ],
)
def test_bad_requests_are_refused(pixels, budget, lighting):
    with pytest.raises(ValueError):
        check_request(pixels, budget, lighting)


loss_st = st.floats(0.0, 0.2, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    st.fixed_dictionaries({n: st.tuples(*[loss_st] * 4) for n in all_candidates()}),
    st.sampled_from(SIZES + (20, 50, 300)),
    st.floats(0.0, 0.2),
    st.floats(0.0, 0.2),
)
def test_monotone_in_budget_and_pixels(raw, px, b1, b2):
    costs = gl_costs()
    rank = {n: i for i, n in enumerate(cost_order(costs))}
    e = entry_from({n: dict(zip(SIZES, v)) for n, v in raw.items()})
    lo, hi = sorted((b1, b2))
    tight = choose("m", e, px, lo, costs=costs)["choice"]["candidate"]
    loose = choose("m", e, px, hi, costs=costs)["choice"]["candidate"]
    assert rank[loose] <= rank[tight]
    smaller = choose("m", e, max(1, px // 2), lo, costs=costs)["choice"]["candidate"]
    assert rank[smaller] <= rank[tight]


def test_committed_table_is_monotone():
    if not TABLE_PATH.is_file():
        pytest.skip("no committed LOD table")
    table = json.loads(TABLE_PATH.read_text())
    costs = candidate_costs(None, None)
    rank = {n: i for i, n in enumerate(cost_order(costs))}
    budgets = (0.0005, 0.002, 0.005, 0.01, 0.05)
    for name, e in table["materials"].items():
        for px in (16, 32, 64, 128, 256, 512):
            picks = [
                rank[choose(name, e, px, b, costs=costs)["choice"]["candidate"]] for b in budgets
            ]
            assert picks == sorted(picks, reverse=True), (name, px, picks)
        for b in budgets:
            picks = [
                rank[choose(name, e, px, b, costs=costs)["choice"]["candidate"]]
                for px in (16, 32, 64, 128, 256, 512)
            ]
            assert picks == sorted(picks), (name, b, picks)
