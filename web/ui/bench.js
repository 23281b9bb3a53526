// @ts-check
/**
 * The Benchmarks page (speed against accuracy, LOD savings, stability charts from
 * GET /api/benchmarks) with a level-of-detail explorer (GET /api/materials/{name}/lod), and a
 * LOD badge under the material view's title: which model the selector picks for that view's
 * resolution. Self-installing: adds its tab to the nav and its section to <main>, so the app
 * only imports this module. The live sphere itself always renders the 675-weight network.
 */

const $ = (/** @type {string} */ id) => /** @type {HTMLElement} */ (document.getElementById(id));

/** @param {string} tag @param {Record<string, any>} [props] @param {(Node | string)[]} [kids] */
function el(tag, props = {}, kids = []) {
  const e = Object.assign(document.createElement(tag), props);
  e.append(...kids);
  return e;
}

/** @param {string} url */
async function getJson(url) {
  const r = await fetch(url);
  const body = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(`${url}: ${body.detail ?? body.error ?? r.statusText} (HTTP ${r.status})`);
  return body;
}

/** @param {number | null | undefined} v @param {number} [digits] */
const fmt = (v, digits = 3) => (v == null ? "–" : Number(v).toPrecision(digits));

/**
 * GET /api/materials/{name}/lod as an object. ``costModel``: "cold" (uniform-block programs,
 * the server's default) or "warm" (baked programs: what this page's WebGL sphere draws).
 * @param {string} name @param {number} pixels @param {number} budget @param {string} lighting @param {string} [costModel]
 */
export function fetchLod(name, pixels, budget, lighting = "all", costModel = "cold") {
  const q = new URLSearchParams({ pixels: String(pixels), budget: String(budget), lighting, cost_model: costModel });
  return getJson(`/api/materials/${encodeURIComponent(name)}/lod?${q}`);
}

/** "median [lo, hi]" of a candidate's GL shading ms. @param {any} c */
const glCell = (c) => (c.gl_ms == null ? "–" : c.gl_ms_ci95 ? `${fmt(c.gl_ms)} [${fmt(c.gl_ms_ci95[0], 2)}, ${fmt(c.gl_ms_ci95[1], 2)}]` : fmt(c.gl_ms));

/** The candidates table of a LOD answer (in the selector's cost order). @param {any} lod */
export function lodTable(lod) {
  const gl = `GL shading ms, ${lod.cost_model ?? "cold"} [95 % interval]`;
  const head = el("tr", {}, ["candidate", "input", "1 − SSIM", "MAE", gl, "bytes", "meets budget"].map((h) => el("th", { textContent: h })));
  const rows = lod.candidates.map((/** @type {any} */ c) => el("tr", { className: c.candidate === lod.choice.candidate ? "lod-chosen" : "" }, [
    el("td", { textContent: c.candidate }), el("td", { textContent: c.input ?? "hd6" }), el("td", { textContent: fmt(c.ssim_loss) }), el("td", { textContent: fmt(c.mae) }),
    el("td", { textContent: glCell(c) }), el("td", { textContent: String(c.memory_bytes) }), el("td", { textContent: c.meets_budget ? "yes" : "no" }),
  ]));
  return el("table", { className: "lod-table" }, [el("thead", {}, [head]), el("tbody", {}, rows)]);
}

function buildSection() {
  const section = el("section", { id: "bench-view", hidden: true });
  section.setAttribute("aria-label", "benchmarks");
  const form = el("form", { id: "lod-form", className: "toolbar" }, [
    el("label", {}, ["Material ", el("input", { id: "lod-material", required: true, value: "alumina-oxide" })]),
    el("label", {}, ["On screen (px) ", el("input", { id: "lod-pixels", type: "number", min: "1", max: "16384", value: "64", required: true })]),
    el("label", {}, ["Budget (largest 1 − SSIM) ", el("input", { id: "lod-budget", type: "number", min: "0", max: "1", step: "any", value: "0.005", required: true })]),
    el("label", {}, ["Lighting ", el("select", { id: "lod-lighting" }, ["all", "directional", "environment"].map((v) => el("option", { value: v, textContent: v })))]),
    el("label", {}, ["Cost model ", el("select", { id: "lod-cost-model" }, [["cold", "cold (uniform block)"], ["warm", "warm (baked)"]].map(([v, t]) => el("option", { value: v, textContent: t })))]),
    el("button", { textContent: "Choose model" }),
  ]);
  /** @type {HTMLInputElement} */ (form.querySelector("#lod-material")).setAttribute("list", "material-names");
  section.append(
    el("h2", { textContent: "Benchmarks" }),
    el("h3", { textContent: "Level of detail: the cheapest model that meets a budget" }),
    form,
    el("p", { id: "lod-reason", className: "note", hidden: true }),
    el("div", { id: "lod-result" }),
    el("h3", { textContent: "LOD savings on the sample scene" }),
    el("div", { id: "bench-savings" }),
    el("h3", { id: "bench-savings-library-title", textContent: "LOD savings on the whole library" }),
    el("div", { id: "bench-savings-library" }),
    el("h3", { textContent: "Charts" }),
    el("div", { id: "bench-charts", className: "bench-charts" }),
  );
  form.addEventListener("submit", (ev) => { ev.preventDefault(); runLod().catch(showLodError); });
  return section;
}

/** @param {unknown} e */
function showLodError(e) {
  const p = $("lod-reason");
  p.hidden = false;
  p.className = "note error";
  p.textContent = String(/** @type {any} */ (e)?.message ?? e);
  $("lod-result").replaceChildren();
}

async function runLod() {
  const name = /** @type {HTMLInputElement} */ ($("lod-material")).value.trim();
  const px = Number(/** @type {HTMLInputElement} */ ($("lod-pixels")).value);
  const budget = Number(/** @type {HTMLInputElement} */ ($("lod-budget")).value);
  const select = (/** @type {string} */ id) => /** @type {HTMLSelectElement} */ ($(id)).value;
  const lod = await fetchLod(name, px, budget, select("lod-lighting"), select("lod-cost-model"));
  const p = $("lod-reason");
  p.hidden = false;
  p.className = "note ok";
  p.textContent = `${lod.material}: ${lod.choice.candidate} — ${lod.reason}`;
  $("lod-result").replaceChildren(lod.candidates.length ? lodTable(lod) : el("p", { className: "muted", textContent: "No candidates measured for this material." }));
}

async function loadBenchmarks() {
  const b = await getJson("/api/benchmarks");
  const charts = b.charts.map((/** @type {any} */ c) => el("figure", {}, [
    el("img", { src: c.url, alt: c.title, loading: "lazy", className: "bench-chart" }), el("figcaption", { textContent: c.title }),
  ]));
  $("bench-charts").replaceChildren(...(charts.length ? charts : [el("p", { className: "muted", textContent: "No charts yet: run `nbrdf bench`." })]));
  const none = () => el("p", { className: "muted", textContent: "Not computed yet: run `nbrdf bench`." });
  $("bench-savings").replaceChildren(b.savings ? savingsTable(b.savings) : none());
  const lib = b.savings_scenes?.library;
  $("bench-savings-library-title").textContent = lib ? `LOD savings on the whole library (${lib.materials} materials)` : "LOD savings on the whole library";
  $("bench-savings-library").replaceChildren(lib ? savingsTable(lib.settings) : none());
}

/** @param {number | null | undefined} v */
const pct = (v) => (v == null ? "–" : `${(100 * v).toFixed(1)} %`);

/** The savings table of one scene (choices: the cold cost order). @param {any[]} settings */
function savingsTable(settings) {
  const head = el("tr", {}, ["pixels", "budget", "GL shading vs 675 weights, cold", "GL shading, warm (baked)", "memory vs 675 weights", "choices"].map((h) => el("th", { textContent: h })));
  const rows = settings.map((/** @type {any} */ r) => el("tr", {}, [
    el("td", { textContent: String(r.pixels) }), el("td", { textContent: String(r.budget) }),
    el("td", { textContent: pct(r.gl_ratio_by_model?.cold ?? r.gl_ratio) }),
    el("td", { textContent: pct(r.gl_ratio_by_model?.warm) }),
    el("td", { textContent: `${(100 * r.memory_ratio).toFixed(1)} %` }),
    el("td", { textContent: Object.entries(r.counts).map(([k, v]) => `${k} ${v}`).join(", ") }),
  ]));
  return el("table", { className: "lod-table" }, [el("thead", {}, [head]), el("tbody", {}, rows)]);
}

const CSS = `
.lod-table { border-collapse: collapse; margin: .4rem 0; font-size: .85rem; }
.lod-table th, .lod-table td { padding: .15rem .6rem; border-bottom: 1px solid #333; text-align: left; }
.lod-table tr.lod-chosen td { background: #1c3326; font-weight: 600; }
.bench-charts figure { margin: .6rem 0; }
.bench-chart { max-width: 100%; background: #fff; }
#lod-form input[type="number"] { width: 7rem; color: inherit; background: #15171a; border: 1px solid #444; }
`;

function install() {
  const nav = document.querySelector('nav[role="tablist"]');
  const main = document.querySelector("main");
  if (!nav || !main || document.getElementById("tab-bench")) return;
  const tab = el("button", { id: "tab-bench", textContent: "Benchmarks", type: "button" });
  tab.setAttribute("role", "tab");
  tab.setAttribute("aria-selected", "false");
  nav.append(tab);
  document.head.append(el("style", { textContent: CSS }));
  const section = buildSection();
  main.append(section);
  let loaded = false;
  tab.addEventListener("click", () => {
    for (const s of main.querySelectorAll(":scope > section")) /** @type {HTMLElement} */ (s).hidden = s !== section;
    for (const t of nav.querySelectorAll('[role="tab"]')) t.setAttribute("aria-selected", String(t === tab));
    if (!loaded) { loaded = true; loadBenchmarks().catch((e) => { loaded = false; showLodError(e); }); }
  });
  for (const t of nav.querySelectorAll('[role="tab"]')) {
    if (t !== tab) t.addEventListener("click", () => { section.hidden = true; tab.setAttribute("aria-selected", "false"); }, { capture: true });
  }
  installBadge();
}

/** The LOD badge of the material view: follows the title and the resolution select. */
function installBadge() {
  const title = document.getElementById("material-title");
  if (!title) return;
  const badge = el("p", { id: "lod-badge", className: "muted mono" });
  title.after(badge);
  let seq = 0;
  const update = async () => {
    // data-name: the material's name where the title is not one ("Generated material")
    const name = (title.dataset.name ?? title.textContent)?.trim();
    if (!name || name === "—") { badge.textContent = ""; return; }
    const res = /** @type {HTMLSelectElement | null} */ (document.getElementById("resolution"));
    const px = Number(res?.value ?? 256);
    const mine = ++seq;
    try {
      const lod = await fetchLod(name, px, 0.005, "all", "warm"); // the live sphere: baked
      if (mine !== seq) return;
      badge.textContent = `LOD at ${px} px, budget 0.005 (warm cost order: baked programs): ${lod.choice.candidate} (${lod.choice.memory_bytes} bytes) — ${lod.reason}. The live sphere renders the 675-weight network.`;
      badge.title = lod.candidates.map((/** @type {any} */ c) => `${c.candidate}: 1-SSIM ${fmt(c.ssim_loss)}`).join("\n");
    } catch (e) {
      if (mine === seq) badge.textContent = `LOD: ${String(/** @type {any} */ (e)?.message ?? e)}`;
    }
  };
  new MutationObserver(() => update()).observe(title, { childList: true, characterData: true, subtree: true, attributes: true, attributeFilter: ["data-name"] });
  document.getElementById("resolution")?.addEventListener("change", () => update());
}

if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", install);
else install();
