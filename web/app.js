// @ts-check
/**
 * nbrdf-explorer in the browser: loads the shared GLSL forward pass and the material list,
 * wires the four views (map, material, interpolate, compare) and keeps the URL in step:
 * /?material=NAME opens a material, /?a=NAME&b=NAME&t=0.3 an interpolation, /?view=compare&material=NAME.
 * `window.nbrdf` exposes the views; `document.body.dataset.ready` is "1" once the app is up.
 */
import * as api from "./api.js";
import { fetchMlpSource } from "./gl/sphere.js";
import { MapView } from "./ui/map.js";
import { MaterialView } from "./ui/material.js";
import { InterpolateView } from "./ui/interpolate.js";
import { CompareView } from "./ui/compare.js";
import { colorOf, cssColor, signature, pca2 } from "./ui/appearance.js";
import { showError, message } from "./ui/status.js";

/** @typedef {"map" | "material" | "interpolate" | "compare"} ViewName */

window.addEventListener("error", (ev) => showError(ev.error ?? ev.message, "unexpected error"));
window.addEventListener("unhandledrejection", (ev) => showError(ev.reason, "unexpected error"));

/** @param {string} id */
const $ = (id) => /** @type {any} */ (document.getElementById(id));

/** @type {Record<string, any>} */
const app = { ready: false, features: { bundle: true, importance: true, why: "" } };
/** @type {any} */ (window).nbrdf = app;

/** @param {ViewName} name */
function showView(name) {
  for (const v of ["map", "material", "interpolate", "compare"]) {
    $(`${v === "interpolate" ? "interp" : v === "compare" ? "cmp" : v}-view`).hidden = v !== name;
    const tab = $(`tab-${v}`);
    tab.setAttribute("aria-selected", String(v === name));
  }
  app.view = name;
  if (name === "map") app.map?.draw();
}

/** Write the current state into the URL (replace, so Back leaves the app's history tidy). */
function syncUrl() {
  const q = new URLSearchParams();
  if (app.view === "material" && app.material?.name) q.set("material", app.material.name);
  if (app.view === "compare" && app.compare.name) { q.set("view", "compare"); q.set("material", app.compare.name); }
  if (app.view === "interpolate") {
    const { a, b, c } = app.interp.names;
    if (a && b) { q.set("a", a); q.set("b", b); q.set("t", String(app.interp.t)); }
    if (a && b && c) { q.set("c", c); q.set("s", String(app.interp.s)); }
  }
  const url = q.size ? `/?${q}` : "/";
  if (url !== location.pathname + location.search) history.replaceState(null, "", url);
}

/** URL_DELAY_MS after the last call, syncUrl once: a slider drag changes the state on every
 * input event, and each history.replaceState delayed the slider's next preview (timed in the
 * page on SwiftShader, docs/results.md, Web), so the URL follows once the slider rests. */
const URL_DELAY_MS = 250;
/** @type {ReturnType<typeof setTimeout> | undefined} */
let urlTimer;
function syncUrlSoon() {
  clearTimeout(urlTimer);
  urlTimer = setTimeout(syncUrl, URL_DELAY_MS);
}

/** @param {string} name */
async function openMaterial(name) {
  showView("material");
  await app.material.open(name);
  syncUrl();
}

/** @param {string} a @param {string} b @param {number} t @param {string} [c] @param {number} [s] */
async function openInterpolation(a, b, t, c = "", s = 0) {
  showView("interpolate");
  await app.interp.load(a, b, t, c, s);
  syncUrl();
}

/** @param {string} name */
async function openCompare(name) {
  showView("compare");
  await app.compare.open(name, app.material.sphere.view);
  syncUrl();
}

/** Map coordinates: the server's embedding, else the in-browser appearance PCA. @param {"tsne" | "pca"} method */
async function loadMap(method) {
  const mats = app.materials;
  const own = mats.filter((/** @type {any} */ m) => m[method]).map((/** @type {any} */ m) => ({ name: m.name, x: m[method][0], y: m[method][1] }));
  if (own.length === mats.length) return app.map.setPoints(own, `${method === "tsne" ? "t-SNE" : "PCA"} of the autoencoder latents`);
  try {
    if (!app.features.bundle) throw new Error(app.features.why);
    const pts = await api.embedding(method);
    app.map.setPoints(pts, `${method === "tsne" ? "t-SNE" : "PCA"} of the autoencoder latents${pts.some((p) => p.approximate) ? " (some placed approximately)" : ""}`);
  } catch (e) {
    $("map-note").textContent = `The server has no ${method === "tsne" ? "t-SNE" : "PCA"} embedding (${message(e)}). Showing a PCA of each material's appearance, computed here from its weights.`;
    $("map-note").hidden = false;
    const nets = await Promise.all(mats.map((/** @type {any} */ m) => api.weights(m.name).catch(() => null)));
    const ok = mats.filter((/** @type {any} */ _m, /** @type {number} */ k) => nets[k]);
    const xy = pca2(nets.filter(Boolean).map((nb) => signature(/** @type {any} */ (nb))));
    app.map.setPoints(ok.map((/** @type {any} */ m, /** @type {number} */ k) => ({ name: m.name, x: xy[k][0], y: xy[k][1], approximate: true })), "PCA of appearance (log f_r at 24 direction pairs), computed in the browser");
  }
}

/** Colours: the server's albedo where given, else computed from the weights (a few at a time). */
async function loadColors() {
  const todo = app.materials.filter((/** @type {any} */ m) => {
    if (m.albedo) app.map.setColor(m.name, cssColor(m.albedo));
    return !m.albedo;
  });
  const worker = async () => {
    for (let m = todo.shift(); m; m = todo.shift()) {
      try { app.map.setColor(m.name, colorOf(await api.weights(m.name))); } catch { /* shown grey */ }
    }
  };
  await Promise.all(Array.from({ length: 6 }, worker));
}

async function loadMaterials() {
  app.materials = await api.materials();
  app.map.setMaterials(app.materials);
  $("material-names").replaceChildren(...app.materials.map((/** @type {any} */ m) => Object.assign(document.createElement("option"), { value: m.name })));
  $("map-count").textContent = `${app.materials.length} materials`;
  await Promise.all([loadMap(/** @type {any} */ (document.querySelector('input[name="map-method"]:checked')).value), loadColors()]);
}

async function route() {
  const q = new URLSearchParams(location.search);
  const t = Number(q.get("t") ?? 0.5);
  const s = Number(q.get("s") ?? 0);
  if (q.get("a") && q.get("b")) {
    await openInterpolation(/** @type {string} */ (q.get("a")), /** @type {string} */ (q.get("b")), Number.isFinite(t) ? t : 0.5, q.get("c") ?? "", Number.isFinite(s) ? s : 0);
  }
  else if (q.get("material") && q.get("view") === "compare") await openCompare(/** @type {string} */ (q.get("material")));
  else if (q.get("material")) await openMaterial(/** @type {string} */ (q.get("material")));
  else showView("map");
}

async function main() {
  let mlp;
  try {
    mlp = await fetchMlpSource();
  } catch (e) {
    showError(e, "loading the GLSL forward pass");
    return;
  }
  try {
    const h = await api.health();
    const loaded = h.loaded ?? {};
    app.features = {
      bundle: loaded.bundle !== false,
      importance: loaded.importance_sampling !== false && loaded.bundle !== false,
      why: loaded.bundle === false ? `the server has no autoencoder bundle: ${loaded.bundle_error ?? "not loaded"}` : "",
    };
  } catch (e) {
    showError(e, "asking the server what it serves");
  }
  app.map = new MapView($("map-view"), { onOpen: openMaterial, onMethod: (m) => loadMap(m).catch((e) => showError(e, "map")) });
  try {
    app.material = new MaterialView(mlp, { onChange: syncUrl, features: app.features });
  } catch (e) {
    showError(e, "starting WebGL2");
  }
  // the other views create their WebGL contexts when first shown
  let interp = null, compare = null;
  Object.defineProperty(app, "interp", {
    get: () => (interp ??= new InterpolateView(mlp, { features: app.features, onChange: syncUrlSoon, onOpen: (nb, name, latent) => { showView("material"); app.material.show(nb, name, latent); } })),
  });
  Object.defineProperty(app, "compare", { get: () => (compare ??= new CompareView(mlp)) });
  $("tab-map").addEventListener("click", () => { showView("map"); syncUrl(); });
  $("tab-material").addEventListener("click", () => { showView("material"); if (!app.material.name && app.materials?.length) openMaterial(app.materials[0].name); syncUrl(); });
  $("tab-interpolate").addEventListener("click", () => {
    showView("interpolate");
    if (!app.interp.a && app.materials?.length > 1) openInterpolation(app.material.name || app.materials[0].name, app.materials[1].name, 0.5);
    syncUrl();
  });
  $("tab-compare").addEventListener("click", () => openCompare(app.material.name || app.materials?.[0]?.name));
  $("to-interp").addEventListener("click", () => openInterpolation(app.material.name, app.materials.find((/** @type {any} */ m) => m.name !== app.material.name)?.name, 0.5));
  $("to-compare").addEventListener("click", () => openCompare(app.material.name));
  document.addEventListener("library-changed", () => loadMaterials().catch((e) => showError(e, "reloading the materials")));
  window.addEventListener("popstate", () => route());
  const listed = loadMaterials().catch((e) => showError(e, "loading the materials"));
  await route().catch((e) => showError(e));
  app.ready = true;
  document.body.dataset.ready = "1";
  await listed;
  document.body.dataset.mapReady = "1";
}

main();
