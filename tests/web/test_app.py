"""The explorer in headless Chromium against a real uvicorn: the map lists every material,
opening one renders the sphere, the interpolation slider moves the image between its
endpoints, deep links, compare against the server's render, saving; no console errors
(checked by the ``open_page`` fixture). Screenshots in ``test-artifacts/web/``."""

from __future__ import annotations

import httpx
import numpy as np
import pytest
from conftest import NARROW, WIDE
from pixels import read_canvas, webgl_render
from playwright.sync_api import TimeoutError as PlaywrightTimeout

A, B = "blue-acrylic", "gold-metallic-paint"


def rendered(page, selector: str, key_prefix: str, baked: bool = False) -> None:
    """Wait until the canvas shows a draw of ``key_prefix`` (and, if asked, with baked weights)."""
    cond = f"(c => c && (c.dataset.rendered || '').startsWith({key_prefix!r} + '#')"
    cond += " && c.dataset.variant === 'baked')" if baked else ")"
    try:
        page.wait_for_function(f"{cond}(document.querySelector({selector!r}))")
    except PlaywrightTimeout:
        # say what the page was doing, so that a failure can be read (this state showed the
        # cause of the slider tests' old intermittent hang: data-preview newer than
        # data-rendered, see test_bake_due_before_the_preview_frame_...)
        state = page.evaluate(
            "(sel) => { const c = document.querySelector(sel); const i = window.nbrdf?.interp;"
            " return { dataset: c ? {...c.dataset} : null, visibility: document.visibilityState,"
            " interp: i ? { busy: i.decodes.busy, next: i.decodes.next && i.decodes.next.t,"
            " seq: i.seq, shownSeq: i.shownSeq, shown: i.shown, grid: i.grid.size } : null,"
            " requests: performance.getEntriesByType('resource')"
            ".filter((e) => e.name.includes('/api/')).slice(-6)"
            ".map((e) => [e.name.split('/api/')[1], Math.round(e.startTime),"
            " Math.round(e.responseEnd)]) }; }",
            selector,
        )
        raise AssertionError(
            f"{selector} never showed {key_prefix!r} (baked={baked}): {state}"
        ) from None


def test_map_shows_every_material(open_page, server):
    n = httpx.get(server + "/api/materials").json()["count"]
    for viewport, tag in ((WIDE, "wide"), (NARROW, "narrow")):
        p = open_page(viewport)
        p.open("/")
        assert p.page.locator("#map-view").is_visible()
        p.page.wait_for_function(f"document.querySelector('#map-canvas').dataset.points === '{n}'")
        assert p.page.locator("#map-count").inner_text() == f"{n} materials"
        p.page.fill("#map-search", "gold")
        hits = p.page.locator("#map-results button").all_inner_texts()
        assert hits and all("gold" in h for h in hits)
        # hovering a dot previews that material: the most isolated dot of this view (t-SNE can
        # place two materials a pixel apart on a narrow screen, where either is a right answer)
        name, x, y = p.page.evaluate(
            "() => { const m = window.nbrdf.map; const tf = m._transform();"
            " const xy = m.points.map(q => tf(q)); let best = null, bestD = -1;"
            " m.points.forEach((q, i) => { const [x, y] = xy[i];"
            "   if (x < 20 || y < 20 || x > m.canvas.clientWidth - 20"
            "       || y > m.canvas.clientHeight - 20) return;"
            "   const d = Math.min(...xy.filter((_, j) => j !== i)"
            "     .map(([u, v]) => Math.hypot(u - x, v - y)));"
            "   if (d > bestD) { bestD = d; best = [q.name, x, y]; } });"
            " return best; }"
        )
        p.page.locator("#map-canvas").hover(position={"x": x, "y": y})
        p.page.wait_for_function(
            f"!document.querySelector('#map-tip').hidden"
            f" && document.querySelector('#map-tip').innerText.includes({name!r})"
        )
        p.screenshot(f"map-{tag}")


def test_open_material_renders_sphere(open_page):
    p = open_page()
    p.open("/")
    p.page.fill("#map-search", A)
    p.page.locator("#map-results button", has_text=A).first.click()
    rendered(p.page, "#sphere", A, baked=True)
    assert p.page.evaluate("location.search") == f"?material={A}"
    img = read_canvas(p.page, "#sphere").astype(float)
    s = img.shape[0]
    assert img[s // 2, s // 2].sum() > 30, "centre of the sphere is black"
    assert img[2, 2].sum() == 0, "corner (outside the sphere) is not black"
    # the lobe and slice plots are drawn
    assert float(p.page.evaluate("document.querySelector('#lobe').dataset.peak")) > 0
    # moving the light with the keyboard changes the image
    p.page.focus("#sphere")
    for _ in range(10):
        p.page.keyboard.press("ArrowDown")
    p.page.wait_for_function("document.querySelector('#light-theta').value === '65'")
    p.page.wait_for_timeout(300)
    moved = read_canvas(p.page, "#sphere").astype(float)
    assert np.abs(moved - img).mean() > 1
    p.screenshot("material-wide")
    p.page.set_viewport_size(NARROW)
    p.page.wait_for_timeout(200)
    p.screenshot("material-narrow")


def _slider_image(p, t: float, canvas: str = "#interp-weights", suffix: str = ":weights"):
    """Move the slider to t; wait for the canvas's new full-resolution image (not the preview)."""
    before = p.page.evaluate(f"document.querySelector({canvas!r}).dataset.rendered")
    p.page.evaluate(
        "t => { const s = document.querySelector('#interp-t'); s.value = String(t);"
        " s.dispatchEvent(new Event('input')); }",
        t,
    )
    p.page.wait_for_function(
        "([sel, key, before]) => { const r = document.querySelector(sel).dataset.rendered;"
        " return r !== before && (r || '').startsWith(key); }",
        arg=[canvas, f"{A}~{B}@{t}{suffix}#", before],
    )
    return read_canvas(p.page, canvas).astype(float)


_weights_image = _slider_image


def test_interpolation_slider_moves_between_endpoints(open_page, server):
    p = open_page()
    p.open(f"/?a={A}&b={B}&t=0", map_ready=False)
    if not p.page.is_checked("#interp-show-weights"):  # the toggle beside the latent view
        p.page.check("#interp-show-weights")
    size = p.page.evaluate("document.querySelector('#interp-weights').width")
    end_a = webgl_render(p.page, A, size, "texture").astype(float)
    end_b = webgl_render(p.page, B, size, "texture").astype(float)
    at0, at1 = _weights_image(p, 0), _weights_image(p, 1)
    assert np.abs(at0 - end_a).max() <= 1 and np.abs(at1 - end_b).max() <= 1
    assert np.abs(end_a - end_b).mean() > 5
    # direct weight interpolation is not smooth in image space far from the ends (that is what
    # the latent space is for), but near each end the image is near that end's
    near_a, mid, near_b = (_weights_image(p, t) for t in (0.02, 0.5, 0.98))
    dist = lambda x, y: np.abs(x - y).mean()  # noqa: E731
    assert dist(near_a, end_a) < dist(near_a, end_b)
    assert dist(near_b, end_b) < dist(near_b, end_a)
    assert dist(mid, end_a) > 1 and dist(mid, end_b) > 1
    # and t = 0.5 shows exactly (1 - t) A + t B, rendered independently
    want = webgl_render(p.page, A, size, "texture", blend=(B, 0.5))
    assert np.abs(mid - want).max() <= 1
    # keyboard: End moves t to 1
    p.page.focus("#interp-t")
    p.page.keyboard.press("End")
    rendered(p.page, "#interp-weights", f"{A}~{B}@1:weights")
    p.page.wait_for_function("location.search.includes('t=1')")  # once the slider rests
    p.page.wait_for_function("document.querySelectorAll('#interp-strip canvas').length === 7")
    bundle = httpx.get(server + "/api/health").json()["loaded"].get("bundle")
    if bundle:  # latent space: the decoded ends resemble their materials
        lat0 = _slider_image(p, 0, "#interp-latent", "")
        lat1 = _slider_image(p, 1, "#interp-latent", "")
        assert dist(lat0, end_a) < dist(lat0, end_b) and dist(lat1, end_b) < dist(lat1, end_a)
        lat_mid = _slider_image(p, 0.5, "#interp-latent", "")
        assert dist(lat_mid, lat0) > 1 and dist(lat_mid, lat1) > 1
    else:  # latent interpolation needs the autoencoder bundle: the page says so
        assert "latent interpolation unavailable" in p.page.inner_text("#interp-latent-note")
    p.screenshot("interpolate-wide")
    p.page.set_viewport_size(NARROW)
    p.page.wait_for_timeout(200)
    p.screenshot("interpolate-narrow")


def _drag_to_one(page) -> int:
    """Ten slider moves in one go (t = 0.1 .. 1); the ``/api/interpolate`` requests they sent."""
    page.evaluate(
        "() => { performance.clearResourceTimings(); const s = document.querySelector('#interp-t');"
        " for (let k = 1; k <= 10; k++) {"
        " s.value = String(k / 10); s.dispatchEvent(new Event('input')); } }"
    )
    rendered(page, "#interp-latent", f"{A}~{B}@1", baked=True)
    assert page.evaluate("window.nbrdf.interp.shown.latent") == 1
    return page.evaluate(
        "performance.getEntriesByType('resource')"
        ".filter((e) => e.name.endsWith('/api/interpolate')).length"
    )


def _latent_pair_loaded(open_page, server):
    """The interpolation view of A~B at t = 0 with its strip drawn and its 101 slider
    positions decoded (skips without the autoencoder bundle)."""
    if not httpx.get(server + "/api/health").json()["loaded"].get("bundle"):
        pytest.skip("latent interpolation needs the autoencoder bundle")
    p = open_page()
    p.open(f"/?a={A}&b={B}&t=0", map_ready=False)
    rendered(p.page, "#interp-latent", f"{A}~{B}@0")
    p.page.wait_for_function("document.querySelectorAll('#interp-strip canvas').length === 7")
    p.page.wait_for_function("window.nbrdf.interp.grid.size === 101")
    return p


def test_slider_drag_sends_one_latent_request_at_a_time(open_page, server):
    """Slider positions not decoded ahead: one ``/api/interpolate`` in flight, the last move
    waits for it (the ones between are dropped) and is what the latent view ends on, at full
    resolution."""
    p = _latent_pair_loaded(open_page, server)
    p.page.evaluate("window.nbrdf.interp.grid.clear()")  # as before the positions arrive
    assert _drag_to_one(p.page) == 2


def test_slider_positions_are_decoded_ahead(open_page, server):
    """Once a pair is loaded its 101 slider positions come from batched ``/api/interpolate``
    requests: a drag then sends none and ends on the server's decode of that t."""
    p = _latent_pair_loaded(open_page, server)
    assert _drag_to_one(p.page) == 0
    shown = p.page.evaluate(
        "(() => { const m = window.nbrdf.interp.latentView.renderer.material;"
        " return m.layers.map((l) => [Array.from(l.W), Array.from(l.b)]); })()"
    )
    one = httpx.post(
        server + "/api/interpolate", json={"a": A, "b": B, "t": 1.0, "space": "latent"}
    ).json()["nbrdf"][0]
    for (w, b), layer in zip(shown, one["layers"], strict=True):
        assert np.allclose(np.ravel(w), np.ravel(layer["weight"]), rtol=1e-5, atol=1e-6)
        assert np.allclose(b, layer["bias"], rtol=1e-5, atol=1e-6)


def test_bake_due_before_the_preview_frame_still_ends_at_full_resolution(open_page, server):
    """A loaded machine can run the bake timer before the preview's animation frame: the bake
    must still end on a full-resolution baked draw, not on the preview (the intermittent hang
    of the slider tests)."""
    p = _latent_pair_loaded(open_page, server)
    p.page.evaluate(
        "() => { const v = window.nbrdf.interp.latentView;"
        " v.setMaterial(v.renderer.material, 'bake-race', { preview: true });"
        " clearTimeout(v.bakeTimer); v._bake(); }"  # the timer fires first, as under load
    )
    rendered(p.page, "#interp-latent", "bake-race", baked=True)
    size = p.page.evaluate("document.querySelector('#interp-latent').width")
    assert size == p.page.evaluate("window.nbrdf.interp.latentView.targetSize")


def test_deep_links(open_page):
    p = open_page()
    p.open(f"/?material={B}", map_ready=False)
    assert p.page.locator("#material-view").is_visible()
    assert p.page.inner_text("#material-title") == B
    rendered(p.page, "#sphere", B)
    p.open(f"/?a={A}&b={B}&t=0.3", map_ready=False)
    assert p.page.locator("#interp-view").is_visible()
    assert p.page.input_value("#interp-t") == "0.3"
    assert p.page.inner_text("#interp-t-out") == "0.30"
    if not p.page.is_checked("#interp-show-weights"):
        p.page.check("#interp-show-weights")
    rendered(p.page, "#interp-weights", f"{A}~{B}@0.3:weights")
    # three materials, barycentric: s = 1 is all C
    c = "bluebook"
    p.open(f"/?a={A}&b={B}&t=0.3&c={c}&s=1", map_ready=False)
    assert p.page.locator("#interp-s").is_visible()
    assert "C 1.00" in p.page.inner_text("#interp-bary")
    if not p.page.is_checked("#interp-show-weights"):
        p.page.check("#interp-show-weights")
    rendered(p.page, "#interp-weights", f"{A}~{B}@0.3~{c}@1:weights")
    size = p.page.evaluate("document.querySelector('#interp-weights').width")
    got = read_canvas(p.page, "#interp-weights").astype(float)
    assert np.abs(got - webgl_render(p.page, c, size, "texture")).max() <= 1
    assert "c=bluebook" in p.page.evaluate("location.search")
    # an unknown material: the error is shown in the page, nothing crashes
    p.page.goto(p.server + "/?material=no-such-material", wait_until="commit")
    p.page.wait_for_function("document.body.dataset.ready === '1'")
    assert "no-such-material" in p.page.inner_text("#material-note")
    # Chromium itself logs the 404 of the weights request; nothing else may be logged
    p.errors[:] = [e for e in p.errors if "404 (Not Found)" not in e]


def test_compare_with_server_render(open_page):
    p = open_page()
    p.open(f"/?view=compare&material={A}", map_ready=False)
    p.page.wait_for_function(f"document.querySelector('#cmp-view').dataset.compared === '{A}'")
    mean = float(p.page.evaluate("document.querySelector('#cmp-diff').dataset.mean"))
    worst = float(p.page.evaluate("document.querySelector('#cmp-diff').dataset.max"))
    assert mean <= 0.05 and worst <= 2, (mean, worst)
    spec = p.page.evaluate("document.querySelector('#cmp-fit').dataset.spec")
    assert spec.startswith("ggx:alpha="), spec
    fit = read_canvas(p.page, "#cmp-fit").astype(float)
    assert fit[fit.shape[0] // 2, fit.shape[1] // 2].sum() > 30  # the GGX fit is rendered
    p.screenshot("compare-wide")


def test_save_to_library_appears_in_map(open_page, server):
    p = open_page()
    p.open(f"/?material={A}")
    rendered(p.page, "#sphere", A)
    n = httpx.get(server + "/api/materials").json()["count"]
    p.page.fill("#save-name", "my-blue-copy")
    p.page.click("#save-form button")
    p.page.wait_for_function("document.querySelector('#save-note').className.includes('ok')")
    names = [m["name"] for m in httpx.get(server + "/api/materials").json()["materials"]]
    assert "my-blue-copy" in names and len(names) == n + 1
    p.page.wait_for_function(
        f"document.querySelector('#map-count').textContent === '{n + 1} materials'"
    )
    p.page.click("#copy-glsl")
    snippet = p.page.input_value("#glsl-snippet")
    assert "nbrdf_fr" in snippet and "uniform NBRDFWeights" not in snippet
