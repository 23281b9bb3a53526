"""The Benchmarks page and the LOD badge in headless Chromium against a real uvicorn: the tab
shows the charts the server lists, the LOD form shows the selector's choice and every
candidate, and the material view names the model its resolution would use."""

from __future__ import annotations

import httpx
from conftest import WIDE


def test_benchmarks_page_and_lod_form(open_page, server):
    listed = httpx.get(server + "/api/benchmarks").json()
    p = open_page(WIDE)
    p.open("/", map_ready=False)
    p.page.click("#tab-bench")
    assert p.page.locator("#bench-view").is_visible()
    assert not p.page.locator("#map-view").is_visible()
    p.page.wait_for_function("document.querySelector('#bench-charts').children.length > 0")
    imgs = p.page.locator("#bench-charts img").count()
    assert imgs == len(listed["charts"])
    p.page.fill("#lod-material", "alumina-oxide")
    p.page.fill("#lod-pixels", "32")
    p.page.fill("#lod-budget", "0.05")
    p.page.click("#lod-form button")
    p.page.wait_for_function("!document.querySelector('#lod-reason').hidden")
    want = httpx.get(
        server + "/api/materials/alumina-oxide/lod", params={"pixels": 32, "budget": 0.05}
    ).json()
    text = p.page.locator("#lod-reason").inner_text()
    assert want["choice"]["candidate"] in text and want["reason"] in text
    assert p.page.locator("#lod-result tbody tr").count() == len(want["candidates"])
    # the cost model select: warm orders by the baked programs' costs
    p.page.select_option("#lod-cost-model", "warm")
    p.page.click("#lod-form button")
    p.page.wait_for_function(
        "document.querySelector('#lod-result thead').textContent.includes('warm')"
    )
    want = httpx.get(
        server + "/api/materials/alumina-oxide/lod",
        params={"pixels": 32, "budget": 0.05, "cost_model": "warm"},
    ).json()
    assert want["choice"]["candidate"] in p.page.locator("#lod-reason").inner_text()
    first = p.page.locator("#lod-result tbody tr").first.inner_text()
    assert first.startswith(want["candidates"][0]["candidate"])
    p.page.select_option("#lod-cost-model", "cold")
    lib = (listed.get("savings_scenes") or {}).get("library")
    if lib:
        rows = p.page.locator("#bench-savings-library tbody tr").count()
        assert rows == len(lib["settings"])
        assert str(lib["materials"]) in p.page.locator("#bench-savings-library-title").inner_text()
    if "aniso-ggx-strong" in ((listed.get("lod_table") or {}).get("materials") or []):
        # an analytic anisotropic entry (not a catalog material): its candidates and inputs
        p.page.fill("#lod-material", "aniso-ggx-strong")
        p.page.fill("#lod-budget", "0.005")
        p.page.click("#lod-form button")
        p.page.wait_for_function(
            "document.querySelector('#lod-reason').textContent.startsWith('aniso-ggx-strong')"
        )
        want = httpx.get(
            server + "/api/materials/aniso-ggx-strong/lod", params={"pixels": 32, "budget": 0.005}
        ).json()
        assert want["choice"]["candidate"] in p.page.locator("#lod-reason").inner_text()
        assert p.page.locator("#lod-result tbody tr").count() == len(want["candidates"])
        assert "hd6-aniso" in p.page.locator("#lod-result").inner_text()
    p.screenshot("benchmarks")
    p.page.click("#tab-map")
    assert not p.page.locator("#bench-view").is_visible()


def test_material_view_shows_lod_badge(open_page, server):
    p = open_page(WIDE)
    p.open("/?material=alumina-oxide", map_ready=False)
    p.page.wait_for_function(
        "(document.querySelector('#lod-badge')?.textContent || '').startsWith('LOD at')"
    )
    want = httpx.get(
        server + "/api/materials/alumina-oxide/lod",
        params={"pixels": 256, "budget": 0.005, "cost_model": "warm"},
    ).json()
    badge = p.page.locator("#lod-badge").inner_text()
    assert want["choice"]["candidate"] in badge and "warm" in badge
