"""The golden MLP vectors: up to date, and matched by the numpy and torch implementations.
(The GLSL and JS implementations are tested against the same file in their own tests.)"""

from __future__ import annotations

import numpy as np
import torch

from training import golden
from training.cli import main
from training.conventions import directions_to_network_input
from training.formats import nbrdf_json
from training.model import NBRDF


def test_committed_file_is_up_to_date(capsys):
    assert main(["vectors", "--check"]) == 0


def test_file_has_the_required_cases():
    doc = golden.load()
    kinds = [c["kind"] for c in doc["cases"]]
    assert len(kinds) >= 256
    for k in (
        "normal incidence, wi = wo",
        "wi = wo",
        "grazing wi, normal wo",
        "both grazing",
        "wo below the horizon",
    ):
        assert k in kinds


def test_numpy_and_torch_match_golden():
    doc = golden.load()
    weights = nbrdf_json.from_document(doc["nbrdf"])
    wi = np.array([c["wi"] for c in doc["cases"]])
    wo = np.array([c["wo"] for c in doc["cases"]])
    expected_x = np.array([c["input"] for c in doc["cases"]])
    expected_fr = np.array([c["fr"] for c in doc["cases"]])
    np.testing.assert_allclose(directions_to_network_input(wi, wo), expected_x, atol=1e-12)
    np.testing.assert_allclose(weights.fr(wi, wo), expected_fr, rtol=1e-5, atol=1e-6)
    model = NBRDF.from_weights(weights)
    fr_t = model.fr(torch.tensor(wi, dtype=torch.float32), torch.tensor(wo, dtype=torch.float32))
    np.testing.assert_allclose(fr_t.detach().numpy(), expected_fr, rtol=1e-4, atol=1e-5)


def test_check_allows_last_bit_rounding_and_nothing_more(tmp_path, capsys):
    """``vectors --check`` accepts another numpy's last-bit rounding of the float64 forward pass
    (seen between numpy releases), and refuses any real change, naming where it is."""
    import json

    doc = golden.make()
    fr = doc["cases"][0]["fr"]
    ulp = json.loads(json.dumps(doc))
    ulp["cases"][0]["fr"][0] = float(np.nextafter(fr[0], np.inf))
    assert golden.differences(doc, ulp) == []
    for change, expect in (
        (lambda d: d["cases"][0]["fr"].__setitem__(0, fr[0] * (1 + 1e-9)), "/cases/0/fr/0"),
        (lambda d: d["cases"].pop(), "/cases: length"),
        (lambda d: d["cases"][3].__setitem__("kind", "other"), "/cases/3/kind"),
        (lambda d: d["cases"][3].__setitem__("upper_hemisphere", 1), "/cases/3/upper_hemisphere"),
        (lambda d: d.pop("cases"), "keys"),
    ):
        bad = json.loads(json.dumps(doc))
        change(bad)
        diffs = golden.differences(doc, bad)
        assert diffs and expect in diffs[0]
        path = tmp_path / "g.json"
        path.write_text(json.dumps(bad))
        assert main(["vectors", "--check", "--output", str(path)]) == 1
        assert expect in capsys.readouterr().err
    path.write_text("{not json")
    assert main(["vectors", "--check", "--output", str(path)]) == 1
    assert "unreadable" in capsys.readouterr().err
