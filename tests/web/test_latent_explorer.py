"""The material view's latent explorer in headless Chromium against a real uvicorn: sliders
along principal axes and attribute directions (GET /api/latent-axes) decode through
POST /api/decode and redraw the sphere, Reset restores the material, the decode flags are
shown in plain words, "Random material" / "Similar to this" (POST /api/generate) give a strip
of candidates that open as generated materials; the slider step's time (input event to the
new preview image) is measured. No console errors (the ``open_page`` fixture)."""

from __future__ import annotations

import statistics

import httpx
import numpy as np
import pytest
from pixels import read_canvas
from test_app import rendered

A = "blue-acrylic"
WORDS = {
    "out_of_distribution": "Outside the materials the model was trained on",
    "non_physical": "Reflects more light than it receives",
}

# milliseconds from a slider's input event to the attribute's change on the canvas
STEP_JS = """async ([input, canvas, value, attr]) => {
  const s = document.querySelector(input), c = document.querySelector(canvas);
  const before = c.getAttribute(attr);
  const t0 = performance.now();
  const done = new Promise((res) => {
    const o = new MutationObserver(() => {
      if (c.getAttribute(attr) !== before) { o.disconnect(); res(performance.now() - t0); }
    });
    o.observe(c, {attributes: true, attributeFilter: [attr]});
  });
  s.value = String(value);
  s.dispatchEvent(new Event('input'));
  return await done;
}"""


@pytest.fixture
def explorer(open_page, server):
    """The material view of A, drawn with baked weights, its latent sliders shown."""
    if not httpx.get(server + "/api/health").json()["loaded"].get("bundle"):
        pytest.skip("the latent explorer needs the autoencoder bundle")
    p = open_page()
    p.open(f"/?material={A}", map_ready=False)
    rendered(p.page, "#sphere", A, baked=True)
    p.page.wait_for_selector("#latent-axes-panel:not([hidden]) #latent-pc1")
    return p


def _slide(page, axis: str, u: float) -> None:
    page.evaluate(
        "([id, u]) => { const s = document.getElementById(id); s.value = String(u);"
        " s.dispatchEvent(new Event('input')); }",
        [f"latent-{axis}", u],
    )


def _shows(page, key: str) -> np.ndarray:
    """Wait for the sphere's baked full-resolution draw of ``key``; its pixels."""
    rendered(page, "#sphere", key, baked=True)
    return read_canvas(page, "#sphere").astype(float)


def _flag_text(page) -> list[str]:
    return page.evaluate(
        "(() => { const el = document.getElementById('sphere-flags');"
        " return el.hidden ? [] : [...el.querySelectorAll('li')].map((li) => li.textContent); })()"
    )


def _expected_words(flags: dict) -> list[str]:
    return [w for k, w in WORDS.items() if flags.get(k) is True]


def test_latent_sliders_decode_redraw_and_reset(explorer, server):
    page = explorer.page
    axes = httpx.get(server + "/api/latent-axes").json()
    labels = page.locator("#latent-sliders label > span").all_inner_texts()
    pc1 = axes["principal"][0]
    assert (
        labels[0] == f"Principal axis 1 ({round(pc1['variance_fraction'] * 100)} % of the variance)"
    )
    assert len(labels) == 8 + 3 and labels[8:] == ["Glossier", "Brighter", "More metallic"]
    assert page.get_attribute("#latent-pc1", "min") == "-3"
    assert page.get_attribute("#latent-pc1", "max") == "3"
    original = read_canvas(page, "#sphere").astype(float)
    base = np.array(httpx.get(f"{server}/api/materials/{A}").json()["latent"])
    by_name = {a["name"]: a for a in axes["principal"] + axes["attributes"]}

    for axis, u in (("pc1", 2), ("glossiness", 2.5)):
        _slide(page, axis, u)
        moved = _shows(page, f"{A}~latent:{axis}+{u}")
        assert np.abs(moved - original).mean() > 1, f"{axis}: the sphere did not change"
        # the decoded latent is latent + u * scale * vector
        shown = np.array(page.evaluate("window.nbrdf.material.explorer.shown.latent"))
        a = by_name[axis]
        assert np.allclose(shown, base + u * a["scale"] * np.array(a["vector"]), atol=1e-9)
        # its flags, in plain words (the server's, for the same latent)
        flags = httpx.post(server + "/api/decode", json={"latent": shown.tolist()}).json()["flags"]
        assert _flag_text(page) == _expected_words(flags)
        page.click("#latent-reset")
        back = _shows(page, A)
        assert np.abs(back - original).max() == 0, f"{axis}: Reset did not restore the material"
        assert page.input_value(f"#latent-{axis}") == "0"
        assert _flag_text(page) == []

    # far out along every principal axis: outside the training materials, said in words
    for k in range(1, 9):
        _slide(page, f"pc{k}", 3)
    rendered(page, "#sphere", f"{A}~latent:" + ",".join(f"pc{k}+3" for k in range(1, 9)))
    shown = page.evaluate("window.nbrdf.material.explorer.shown")
    assert shown["flags"]["out_of_distribution"] is True
    assert WORDS["out_of_distribution"] in _flag_text(page)
    assert "_" not in page.inner_text("#sphere-flags")
    explorer.screenshot("latent-explorer")


def _decodes_sent(page) -> int:
    return page.evaluate(
        "performance.getEntriesByType('resource')"
        ".filter((e) => e.name.endsWith('/api/decode')).length"
    )


def _step_times(page, axis: str, values) -> list[float]:
    return [
        page.evaluate(STEP_JS, [f"#latent-{axis}", "#sphere", v, "data-preview"]) for v in values
    ]


def test_latent_slider_step_time(explorer):
    """Input event -> the new (half-resolution preview) image on the canvas: with the slider's
    positions decoded ahead (once it is grabbed), and with a POST /api/decode round trip per
    step; a burst of moves sends at most one decode at a time, ending on the last."""
    page = explorer.page
    ex = "window.nbrdf.material.explorer"
    values = [round(0.2 * k, 1) for k in range(1, 16)]
    page.focus("#latent-brightness")  # grabbing it decodes its 61 positions ahead
    page.wait_for_function(f"{ex}.line.size === 61")
    ahead = _step_times(page, "brightness", values)
    assert _decodes_sent(page) == 0
    page.evaluate(f"() => {{ {ex}._prefetchLine = async () => {{}}; {ex}.line.clear(); }}")
    trip = _step_times(page, "brightness", values[::-1])
    page.evaluate(f"() => {{ delete {ex}._prefetchLine; }}")
    for what, times in (("positions decoded ahead", ahead), ("a decode round trip per step", trip)):
        print(f"\nlatent slider step (input -> preview image), SwiftShader, {what}:"
              f" median {statistics.median(times):.1f} ms, min {min(times):.1f},"
              f" max {max(times):.1f}, n {len(times)}")  # fmt: skip
        assert statistics.median(times) < 1000, (what, times)
    _slide(page, "brightness", 3)
    rendered(page, "#sphere", f"{A}~latent:brightness+3", baked=True)
    page.evaluate(
        "() => { performance.clearResourceTimings();"
        " const s = document.getElementById('latent-pc2'); for (let k = 1; k <= 10; k++) {"
        " s.value = String(k / 5); s.dispatchEvent(new Event('input')); } }"
    )
    rendered(page, "#sphere", f"{A}~latent:brightness+3,pc2+2", baked=True)
    assert 1 <= _decodes_sent(page) <= 2


def _candidates(page, how: str) -> list[list[float]]:
    page.wait_for_function(
        "(how) => { const s = document.getElementById('latent-candidates');"
        " return (s.dataset.how || '').startsWith(how) && s.querySelectorAll('canvas').length === 8"
        " && s.getAttribute('aria-busy') === null; }",
        arg=how,
    )
    for k in range(1, 9):
        img = read_canvas(page, f"#latent-candidates figure:nth-child({k}) canvas").astype(float)
        s = img.shape[0]
        assert img[s // 2 - 20 : s // 2 + 20, s // 2 - 20 : s // 2 + 20].sum() > 0, (how, k)
        assert img[1, 1].sum() == 0, f"{how} {k}: the corner is not black"
        assert np.isfinite(img).all()
    latents = page.evaluate("window.nbrdf.material.explorer.candidates.map((c) => c.latent)")
    assert len(latents) == 8 and len({tuple(z) for z in latents}) == 8
    return latents


def test_random_and_similar_candidates_open(explorer, server):
    page = explorer.page
    base = np.array(httpx.get(f"{server}/api/materials/{A}").json()["latent"])
    page.click("#latent-random")
    random = np.array(_candidates(page, "random"))
    page.evaluate(
        "() => { const s = document.getElementById('latent-spread'); s.value = '0.1';"
        " s.dispatchEvent(new Event('input')); }"
    )
    page.click("#latent-similar")
    similar = np.array(_candidates(page, f"near {A}, spread 0.1"))
    dist = lambda zs: np.linalg.norm(zs - base, axis=1).mean()  # noqa: E731
    assert dist(similar) < dist(random), (dist(similar), dist(random))
    # open the third: a generated material with its flags, the sliders start from its latent
    cand = page.evaluate("window.nbrdf.material.explorer.candidates[2]")
    page.click("#latent-candidates figure:nth-child(3)")
    img = _shows(page, cand["key"])
    assert page.inner_text("#material-title") == "Generated material"
    assert _flag_text(page) == _expected_words(cand["flags"])
    assert img[img.shape[0] // 2, img.shape[1] // 2].sum() > 0
    assert page.evaluate("window.nbrdf.material.explorer.base.latent") == cand["latent"]
    assert page.is_visible("#latent-pc1") and page.is_disabled("#latent-similar")
    assert "current" in (
        page.get_attribute("#latent-candidates figure:nth-child(3)", "class") or ""
    )
    # a slider moves the generated material too, and Reset brings it back
    _slide(page, "metallic", 2)
    moved = _shows(page, f"{cand['key']}~latent:metallic+2")
    assert np.abs(moved - img).mean() > 0.5
    page.click("#latent-reset")
    assert np.abs(_shows(page, cand["key"]) - img).max() == 0
    assert page.inner_text("#material-title") == "Generated material"
    explorer.screenshot("latent-candidates")
