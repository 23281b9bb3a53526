"""The LOD selector: cheapest candidate meeting the budget, the full network otherwise, and
monotone in budget and on-screen size (on random tables and on the committed one)."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from training.lod import TABLE_PATH
from training.lod.candidates import FULL, all_candidates, aniso_candidates, every_candidate
from training.lod.selector import (
    NO_TABLE,
    candidate_costs,
    cheaper,
    check_cost_model,
    check_request,
    choose,
    cost_order,
)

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
    # every candidate of the entry, in cost order (the anisotropic ones are not in this entry)
    assert [c["candidate"] for c in r["candidates"]] == [n for n in order if n in losses]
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


def assert_monotone_choices(raw, costs, order, px, b1, b2):
    """A looser budget or a smaller object never gets a candidate later in ``order``."""
    rank = {n: i for i, n in enumerate(order)}
    e = entry_from({n: dict(zip(SIZES, v)) for n, v in raw.items()})
    lo, hi = sorted((b1, b2))
    tight = choose("m", e, px, lo, costs=costs)["choice"]["candidate"]
    loose = choose("m", e, px, hi, costs=costs)["choice"]["candidate"]
    assert rank[loose] <= rank[tight]
    smaller = choose("m", e, max(1, px // 2), lo, costs=costs)["choice"]["candidate"]
    assert rank[smaller] <= rank[tight]


@settings(max_examples=60, deadline=None)
@given(
    st.fixed_dictionaries({n: st.tuples(*[loss_st] * 4) for n in all_candidates()}),
    st.sampled_from(SIZES + (20, 50, 300)),
    st.floats(0.0, 0.2),
    st.floats(0.0, 0.2),
)
def test_monotone_in_budget_and_pixels(raw, px, b1, b2):
    costs = gl_costs()
    assert_monotone_choices(raw, costs, cost_order(costs), px, b1, b2)


def test_committed_table_is_monotone():
    if not TABLE_PATH.is_file():
        pytest.skip("no committed LOD table")
    table = json.loads(TABLE_PATH.read_text())
    costs = candidate_costs(None, None)
    budgets = (0.0005, 0.002, 0.005, 0.01, 0.05)
    for name, e in table["materials"].items():
        rank = {n: i for i, n in enumerate(cost_order(costs, e.get("full", FULL)))}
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


FULL_ANISO = "nbrdf-21x21-aniso"


def aniso_entry(losses: dict[str, float]) -> dict:
    e = entry_from({n: dict.fromkeys(SIZES, v) for n, v in losses.items()})
    return {**e, "reference": "analytic", "anisotropic": True, "full": FULL_ANISO}


def test_aniso_networks_cost_like_the_iso_network_of_their_width_ties_go_to_iso():
    costs = gl_costs()
    for n in aniso_candidates():
        base = n.removesuffix("-aniso")
        assert costs[n]["costs_of"] == base and costs[n]["input"] == "hd6-aniso"
        for k in ("gl_ms", "memory_bytes", "mult_adds"):
            assert costs[n][k] == costs[base][k]
    order = cost_order(costs, FULL_ANISO)
    assert order[-1] == FULL_ANISO
    for n in aniso_candidates():
        assert order.index(n.removesuffix("-aniso")) < order.index(n)
    assert cost_order(costs)[-1] == FULL  # isotropic materials: the 675-weight hd6 network


def test_data_decides_the_input_of_an_anisotropic_material():
    costs = gl_costs()
    all_iso = {n: 0.3 for n in all_candidates()}
    # nearly isotropic: an isotropic candidate meets the budget, so it is chosen (was refused)
    e = aniso_entry({**all_iso, "ggx": 0.001, "nbrdf-8x8-aniso": 0.001, FULL_ANISO: 0.0})
    r = choose("a", e, 64, 0.005, costs=costs)
    assert r["choice"]["candidate"] == "ggx" and r["input"] == "hd6" and r["anisotropic"]
    # strongly anisotropic: only the hd6-aniso networks are good enough
    e = aniso_entry({**all_iso, "nbrdf-8x8-aniso": 0.004, FULL_ANISO: 0.001})
    r = choose("a", e, 64, 0.005, costs=costs)
    assert r["choice"]["candidate"] == "nbrdf-8x8-aniso" and r["input"] == "hd6-aniso"
    assert choose("a", e, 64, 0.002, costs=costs)["choice"]["candidate"] == FULL_ANISO
    # equal loss at equal cost: the isotropic input wins
    e = aniso_entry({**all_iso, "nbrdf-8x8": 0.004, "nbrdf-8x8-aniso": 0.004, FULL_ANISO: 0.0})
    assert choose("a", e, 64, 0.005, costs=costs)["choice"]["candidate"] == "nbrdf-8x8"
    # nothing meets the budget: the full anisotropic network, named in the reason
    e = aniso_entry({**all_iso, FULL_ANISO: 0.01, FULL: 0.02})
    r = choose("a", e, 64, 0.005, costs=costs)
    assert r["choice"]["candidate"] == FULL_ANISO and FULL_ANISO in r["reason"]
    assert r["input"] == "hd6-aniso" and r["candidates"][-1]["candidate"] == FULL_ANISO
    # the isotropic 21x21 costs as much as the anisotropic one and comes first
    e = aniso_entry({**all_iso, FULL: 0.001, FULL_ANISO: 0.001})
    assert choose("a", e, 64, 0.005, costs=costs)["choice"]["candidate"] == FULL


def test_committed_aniso_entries_need_aniso_input_only_where_anisotropic():
    """The committed table: the nearly isotropic truth never needs the anisotropic input at
    the savings settings; the strongly anisotropic one needs it at the tight ones."""
    if not TABLE_PATH.is_file():
        pytest.skip("no committed LOD table")
    from training.lod.aniso import ANISO_MATERIALS
    from training.lod.savings import SETTINGS

    mats = json.loads(TABLE_PATH.read_text())["materials"]
    if not all(n in mats for n in ANISO_MATERIALS):
        pytest.skip("no anisotropic entries in the committed table")
    costs = candidate_costs(None, None)
    near = [choose("n", mats["aniso-ggx-near-iso"], p, b, costs=costs) for p, b in SETTINGS]
    strong = [choose("s", mats["aniso-ggx-strong"], p, b, costs=costs) for p, b in SETTINGS]
    assert all(r["input"] == "hd6" for r in near[:-1]), [r["choice"]["candidate"] for r in near]
    assert sum(r["input"] == "hd6-aniso" for r in strong) > sum(
        r["input"] == "hd6-aniso" for r in near
    )


def gl_doc_v2(cold: dict[str, tuple], warm: dict[str, tuple]) -> dict:
    """A version-2 ``lod_gl_timing.json``: per model, name -> (median, lo, hi) shading ms at
    256 px; names not given get a large cost."""

    def cands(v: dict):
        out = {}
        for i, n in enumerate(every_candidate()):
            med, lo, hi = v.get(n, (100.0 + i, 100.0 + i, 100.0 + i))
            sh = {"median": med, "ci95": [lo, hi]}
            out[n] = {"shading_ms": max(med, 0.0), "frame_ms": med + 1, "shading": sh}
        return out

    return {
        "version": 2,
        "basis_size": 256,
        "models": {
            m: {"basis_size": 256, "sizes": {"256": {"candidates": cands(v)}}}
            for m, v in (("cold", cold), ("warm", warm))
        },
    }


def test_cost_model_changes_the_ordering_basis():
    # cold: ggx measurably cheaper than nbrdf-4x4; warm: the other way round
    doc = gl_doc_v2(
        {"ggx": (0.5, 0.4, 0.6), "nbrdf-4x4": (2.0, 1.8, 2.2)},
        {"ggx": (0.9, 0.8, 1.0), "nbrdf-4x4": (0.3, 0.2, 0.4)},
    )
    cold, warm = candidate_costs(None, doc, "cold"), candidate_costs(None, doc, "warm")
    assert cold["ggx"]["cost_model"] == "cold" and warm["ggx"]["cost_model"] == "warm"
    assert cold["nbrdf-4x4"]["gl_ms"] == 2.0 and warm["nbrdf-4x4"]["gl_ms"] == 0.3
    assert warm["nbrdf-4x4"]["gl_ms_ci95"] == [0.2, 0.4]
    oc, ow = cost_order(cold), cost_order(warm)
    assert oc.index("ggx") < oc.index("nbrdf-4x4") and ow.index("nbrdf-4x4") < ow.index("ggx")
    e = entry_from(
        {n: dict.fromkeys(SIZES, 0.5) for n in all_candidates()}
        | {"ggx": dict.fromkeys(SIZES, 0.001), "nbrdf-4x4": dict.fromkeys(SIZES, 0.001)}
    )
    assert choose("m", e, 64, 0.005, costs=cold)["choice"]["candidate"] == "ggx"
    r = choose("m", e, 64, 0.005, costs=warm)
    assert r["choice"]["candidate"] == "nbrdf-4x4" and r["cost_model"] == "warm"


def test_costs_within_noise_fall_back_to_the_static_order():
    # 16x16's median is below 8x8's but their intervals overlap: static order (8x8 first);
    # 12x12 is measurably cheaper than ggx: it comes first
    doc = gl_doc_v2(
        {
            "ggx": (1.0, 0.9, 1.1),
            "nbrdf-8x8": (3.0, 2.0, 4.0),
            "nbrdf-16x16": (2.9, 2.5, 3.5),
            "nbrdf-12x12": (0.5, 0.45, 0.55),
            "nbrdf-8x8-aniso": (2.0, 1.5, 2.5),
        },
        {},
    )
    order = cost_order(candidate_costs(None, doc))
    assert order.index("nbrdf-8x8") < order.index("nbrdf-16x16")
    assert order.index("nbrdf-12x12") < order.index("ggx")
    # measurably cheaper than ggx? no (overlap with 8x8 only): after ggx, before 16x16
    assert order.index("ggx") < order.index("nbrdf-8x8-aniso")
    # no interval (version-1 file): the median decides, ties static
    flat = candidate_costs(None, {"candidates": {"ggx": {"shading_ms": 2.0}, FULL: {}}})
    assert flat["ggx"]["gl_ms_ci95"] is None
    assert cost_order(flat)[0] == "ggx" and cost_order(flat)[-1] == FULL


def test_version1_file_is_the_cold_model_and_bad_models_are_refused():
    v1 = {"candidates": {n: {"shading_ms": 1.0 + i} for i, n in enumerate(all_candidates())}}
    assert candidate_costs(None, v1)["ggx"]["gl_ms"] == 2.0
    warm = candidate_costs(None, v1, "warm")
    assert all(c["gl_ms"] is None for c in warm.values())
    assert cost_order(warm)[:4] == ["blinn-phong", "ggx", "cook-torrance", "nbrdf-4x4"]
    for bad in ("hot", "", "COLD"):
        with pytest.raises(ValueError):
            check_cost_model(bad)
        with pytest.raises(ValueError):
            candidate_costs(None, v1, bad)


interval_st = st.tuples(st.floats(0.0, 5.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0))


@settings(max_examples=40, deadline=None)
@given(
    st.fixed_dictionaries({n: interval_st for n in every_candidate()}),
    st.fixed_dictionaries({n: st.tuples(*[loss_st] * 4) for n in all_candidates()}),
    st.sampled_from(("cold", "warm")),
    st.sampled_from(SIZES + (20, 300)),
    st.floats(0.0, 0.2),
    st.floats(0.0, 0.2),
)
def test_monotone_with_noisy_costs(iv, raw, model, px, b1, b2):
    """With random medians and intervals: the order respects every measurable difference, and
    the choice stays monotone in budget and size."""
    spec = {n: (m, m - lo, m + hi) for n, (m, lo, hi) in iv.items()}
    costs = candidate_costs(None, gl_doc_v2(spec, spec), model)
    order = cost_order(costs)
    assert order[-1] == FULL and sorted(order) == sorted(costs)
    for i, a in enumerate(order[:-1]):
        for b in order[i + 1 : -1]:
            assert not cheaper(costs, b, a), (b, a)
    assert_monotone_choices(raw, costs, order, px, b1, b2)


def test_committed_gl_costs_measure_every_candidate_under_both_models():
    from training.lod import GL_PATH

    if not GL_PATH.is_file():
        pytest.skip("no committed GL costs")
    doc = json.loads(GL_PATH.read_text())
    if "models" not in doc:
        pytest.skip("version-1 GL costs")
    for model in ("cold", "warm"):
        costs = candidate_costs(None, doc, model)
        for n, c in costs.items():
            assert c["gl_ms"] is not None and c["gl_ms_ci95"] is not None, (model, n)
            assert c["costs_of"] == n  # the anisotropic networks are measured themselves
        order = cost_order(costs)
        for i, a in enumerate(order[:-1]):
            assert not any(cheaper(costs, b, a) for b in order[i + 1 : -1])
    # the baked program is cheaper than the uniform block for every network
    cold, warm = candidate_costs(None, doc, "cold"), candidate_costs(None, doc, "warm")
    for n, c in cold.items():
        if c["kind"] == "nbrdf":
            assert warm[n]["gl_ms"] < c["gl_ms"], n
