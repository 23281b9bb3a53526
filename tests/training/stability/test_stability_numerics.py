"""Precision experiment (float32/float16 against float64) and the stability report assembly."""

from __future__ import annotations

import json

import numpy as np

from training.stability.numerics import (
    edge_case_directions,
    evaluate_half,
    precision_errors,
    random_directions,
)
from training.stability.report import SECTIONS, build, write_section


def test_edge_cases_cover_the_hard_directions():
    wi, wo, kinds = edge_case_directions()
    assert {"wi = wo", "mirror pair", "theta_i = 90 deg", "normal incidence"} <= set(kinds)
    assert np.any(wi[:, 2] == 0) or np.any(np.abs(wi[:, 2]) < 1e-15)


def test_float32_is_near_float64_and_half_is_worse(blue_acrylic):
    wi, wo = random_directions(2000, seed=1)
    err = precision_errors(blue_acrylic, wi, wo)
    assert err["reference_nonfinite"] == 0 and err["float32"]["nonfinite"] == 0
    assert err["float32"]["rel_err_p99"] < 1e-4
    assert err["float16"]["rel_err_p99"] > 10 * err["float32"]["rel_err_p99"]
    assert err["float16"]["rel_err_p99"] < 0.5


def test_half_evaluation_rounds_to_float16(blue_acrylic):
    from training.conventions import directions_to_network_input

    wi, wo = random_directions(50, seed=2)
    x = directions_to_network_input(wi, wo)
    half = evaluate_half(blue_acrylic, x)
    assert np.all(half == half.astype(np.float16).astype(np.float64))


def test_report_lists_every_section_and_says_what_is_missing(tmp_path):
    write_section(tmp_path, "numerics", "e", "nbrdf stability numerics", "**measured**", None)
    text = build(tmp_path, tmp_path / "stability.md")
    for key in SECTIONS:
        assert f"## ({key})" in text
    assert text.count("Not measured yet.") == len(SECTIONS) - 1
    assert "**measured**" in text and "`nbrdf stability numerics`" in text
    assert json.loads((tmp_path / "stability_numerics.json").read_text())["section"] == "e"
