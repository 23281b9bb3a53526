// @ts-check
/**
 * Exploring the latent space from the material view: sliders along the first 8 principal axes
 * and the glossiness / brightness / metallic directions of GET /api/latent-axes, in standard
 * deviations of the training latents (latent' = latent + sum_k u_k * scale_k * vector_k, see
 * docs/latent.md), each move decoded by POST /api/decode and drawn on the material's sphere
 * (half-resolution preview, then baked, as the interpolation slider); one decode in flight, the
 * latest move waiting replaces any older one. Reset shows the material itself again.
 * When a slider is grabbed (pointer, focus or its first move) its 2 * SLIDER_RANGE / SLIDER_STEP
 * + 1 positions, the others held where they are, are decoded ahead in one POST /api/interpolate
 * between its two ends (latent space is linear along the line), so a drag then shows server
 * decodes without a round trip per step.
 * "Random material" and "Similar to this" (POST /api/generate, `near` = this material) show a
 * strip of candidates; clicking one opens it as a generated material.
 * The decode flags are shown in plain words beside the sphere (`showFlags`).
 */
import * as api from "../api.js";
import { SphereRenderer } from "../gl/sphere.js";
import { LatestOnly } from "./latest_only.js";
import { note, message, busy } from "./status.js";

/** @typedef {import("../gl/pack.js").Nbrdf} Nbrdf */
/** @typedef {import("../api.js").LatentAxis} LatentAxis */
/** @typedef {import("./sphere_view.js").SphereView} SphereView */
/** @typedef {{latent: number[], nbrdf: Nbrdf, flags: Record<string, unknown>, key: string}} Candidate */
/** @typedef {{latent: number[], key: string, seq: number, generation: number}} DecodeJob */
/** @typedef {{nbrdf: Nbrdf, flags: Record<string, unknown>}} Decoded */

/** principal axes given a slider (the server serves 8) */
export const PRINCIPAL_SLIDERS = 8;
/** each slider runs over -SLIDER_RANGE..SLIDER_RANGE standard deviations */
export const SLIDER_RANGE = 3;
const SLIDER_STEP = 0.1;
/** positions of one slider: u = -SLIDER_RANGE + k * SLIDER_STEP, k = 0..LINE_STEPS */
const LINE_STEPS = Math.round((2 * SLIDER_RANGE) / SLIDER_STEP);
const CANDIDATES = 8;
const THUMB_SIZE = 96;

/** @type {Record<string, string>} */
const ATTRIBUTE_WORDS = { glossiness: "Glossier", brightness: "Brighter", metallic: "More metallic" };

/** The decode flags the page explains, in plain words. */
const FLAG_WORDS = /** @type {const} */ ([
  ["out_of_distribution", "Outside the materials the model was trained on"],
  ["non_physical", "Reflects more light than it receives"],
]);

/** @param {string} id */
const $ = (id) => /** @type {any} */ (document.getElementById(id));

/** The set flags of a decode, in plain words. @param {Record<string, unknown> | null | undefined} flags @returns {string[]} */
export function flagWords(flags) {
  return FLAG_WORDS.filter(([k]) => flags?.[k] === true).map(([, words]) => words);
}

/** Show the flags as a list in `el` (hidden when none is set). @param {HTMLElement} el @param {Record<string, unknown> | null | undefined} flags */
export function showFlags(el, flags) {
  const words = flagWords(flags);
  el.replaceChildren(...words.map((w) => Object.assign(document.createElement("li"), { textContent: w })));
  el.hidden = !words.length;
}

/** The slider's label in plain words. @param {LatentAxis} axis @param {number} k its index among the principal axes, -1 for an attribute */
export function axisLabel(axis, k) {
  if (k < 0) return ATTRIBUTE_WORDS[axis.name] ?? axis.name;
  const share = axis.variance_fraction === undefined ? "" : ` (${Math.round(axis.variance_fraction * 100)} % of the variance)`;
  return `Principal axis ${k + 1}${share}`;
}

/**
 * latent + sum_k u_k * scale_k * vector_k.
 * @param {number[]} latent @param {LatentAxis[]} axes @param {Map<string, number>} units by axis name
 */
export function moveLatent(latent, axes, units) {
  const out = latent.slice();
  for (const a of axes) {
    const u = units.get(a.name) ?? 0;
    if (u) a.vector.forEach((v, i) => { out[i] += u * a.scale * v; });
  }
  return out;
}

export class LatentExplorer {
  /**
   * @param {string} mlp the shared GLSL source (for the candidates' thumbnails)
   * @param {{sphere: SphereView, features: {bundle: boolean, why: string},
   *   onDecoded: (nb: Nbrdf, latent: number[], flags: Record<string, unknown>) => void,
   *   onReset: () => void, onOpen: (c: Candidate) => void}} opts
   */
  constructor(mlp, opts) {
    this.mlp = mlp;
    this.opts = opts;
    /** @type {{name: string, nb: Nbrdf | null, latent: number[] | null, flags: Record<string, unknown> | null}} the material the sliders start from */
    this.base = { name: "", nb: null, latent: null, flags: null };
    /** bumped when the base changes: answers for an older base are dropped */
    this.generation = 0;
    /** @type {LatentAxis[] | null} */
    this.axes = null;
    /** @type {Map<string, number>} slider positions (standard deviations) by axis name */
    this.units = new Map();
    this.seq = 0;
    this.shownSeq = 0;
    /** @type {LatestOnly<DecodeJob>} one decode at a time, the latest move wins */
    this.decodes = new LatestOnly((job) => this._decode(job));
    /** @type {{key: string, latent: number[] | null, flags: Record<string, unknown> | null}} what the sphere shows */
    this.shown = { key: "", latent: null, flags: null };
    /** the slider whose positions are decoded ahead, and the others' positions then ("" none) */
    this.lineKey = "";
    /** @type {Map<number, Decoded>} its decoded positions by k */
    this.line = new Map();
    /** @type {Candidate[]} */
    this.candidates = [];
    /** @type {SphereRenderer | null} made on the first strip */
    this.thumbRenderer = null;
    $("latent-reset").addEventListener("click", () => this.reset());
    $("latent-random").addEventListener("click", () => this.generate(false));
    $("latent-similar").addEventListener("click", () => this.generate(true));
    $("latent-spread").addEventListener("input", () => { $("latent-spread-out").textContent = (+$("latent-spread").value).toFixed(2); });
    if (!opts.features.bundle) {
      for (const id of ["latent-random", "latent-similar"]) $(id).disabled = true;
      note($("latent-note"), `The latent space is not available: ${opts.features.why}`, "info");
    }
  }

  /**
   * A material was opened: the sliders start from its latent (for a catalog material without
   * one given, its entry's latent); hidden where it has none.
   * @param {string} name @param {Nbrdf} nb @param {number[] | null} latent @param {Record<string, unknown> | null} [flags] of its decode
   */
  async setBase(name, nb, latent, flags = null) {
    const generation = ++this.generation;
    this.base = { name, nb, latent, flags };
    this.decodes.drop();
    this.shownSeq = ++this.seq;
    this.shown = { key: name, latent, flags };
    this.units.clear();
    this.lineKey = "";
    this.line = new Map();
    this._resetSliders();
    showFlags($("sphere-flags"), flags);
    const catalog = !name.includes("~");
    $("latent-similar").disabled = true; // until its latent is known
    $("latent-similar").title = catalog ? `materials near ${name}` : "only for library materials (save this one first)";
    for (const fig of $("latent-candidates").children) fig.classList.toggle("current", fig.dataset.key === name);
    $("latent-axes-panel").hidden = true;
    if (!this.opts.features.bundle) return;
    if (!latent && catalog) {
      try {
        latent = (await api.material(name)).latent;
      } catch {
        latent = null;
      }
      if (generation !== this.generation) return;
      this.base.latent = latent;
    }
    $("latent-similar").disabled = !latent || !catalog;
    if (!latent) {
      note($("latent-note"), "This material has no latent: the sliders need one.", "info");
      return;
    }
    if (!(await this._ensureAxes()) || generation !== this.generation) return;
    note($("latent-note"), "");
    $("latent-axes-panel").hidden = false;
  }

  /** Fetch the directions and make their sliders (once). @returns {Promise<boolean>} */
  async _ensureAxes() {
    if (this.axes) return true;
    let doc;
    try {
      doc = await api.latentAxes();
    } catch (e) {
      note($("latent-note"), `The latent sliders are not available: ${message(e)}`, "info");
      return false;
    }
    if (this.axes) return true;
    const principal = doc.principal.slice(0, PRINCIPAL_SLIDERS);
    this.axes = [...principal, ...doc.attributes];
    const box = $("latent-sliders");
    box.replaceChildren();
    this.axes.forEach((axis, i) => {
      const k = i < principal.length ? i : -1;
      const label = document.createElement("label");
      label.title = k < 0 ? `along the ${axis.name} direction, in standard deviations of the training materials` : "in standard deviations of the training materials along this axis";
      const text = document.createElement("span");
      text.textContent = axisLabel(axis, k);
      const input = Object.assign(document.createElement("input"), {
        type: "range", id: `latent-${axis.name}`, min: String(-SLIDER_RANGE), max: String(SLIDER_RANGE), step: String(SLIDER_STEP), value: "0",
      });
      input.dataset.axis = axis.name;
      const out = Object.assign(document.createElement("output"), { id: `latent-${axis.name}-out`, textContent: formatUnits(0) });
      input.addEventListener("input", () => this.setUnits(axis.name, +input.value));
      for (const ev of ["pointerdown", "focus"]) input.addEventListener(ev, () => this._prefetchLine(axis.name));
      label.append(text, input, out);
      box.append(label);
    });
    return true;
  }

  _resetSliders() {
    for (const input of $("latent-sliders").querySelectorAll("input")) {
      input.value = "0";
      $(`${input.id}-out`).textContent = formatUnits(0);
    }
    $("latent-state").textContent = "";
  }

  /** Move one slider. @param {string} axis @param {number} u standard deviations */
  setUnits(axis, u) {
    const v = Math.max(-SLIDER_RANGE, Math.min(SLIDER_RANGE, u));
    this.units.set(axis, v);
    const input = $(`latent-${axis}`);
    if (input && +input.value !== v) input.value = String(v);
    if ($(`latent-${axis}-out`)) $(`latent-${axis}-out`).textContent = formatUnits(v);
    this._move(axis);
    this._prefetchLine(axis);
  }

  /** Every slider back to 0: the material itself. */
  reset() {
    this.units.clear();
    this._resetSliders();
    this._move();
  }

  /** Where the other sliders stand: keys the line of `axis`. @param {string} axis */
  _lineKey(axis) {
    const others = [...this.units].filter(([k, u]) => k !== axis && u !== 0).sort(([a], [b]) => a.localeCompare(b));
    return `${this.generation}|${axis}|${others.map(([k, u]) => `${k}${u}`).join(",")}`;
  }

  /** Decode the positions of `axis`'s slider, the others as they are (once per line). @param {string} axis */
  async _prefetchLine(axis) {
    const key = this._lineKey(axis);
    const base = this.base;
    if (key === this.lineKey || !base.latent || !this.axes || !this.opts.features.bundle) return;
    this.lineKey = key;
    this.line = new Map();
    const at = (/** @type {number} */ u) => moveLatent(/** @type {number[]} */ (base.latent), /** @type {LatentAxis[]} */ (this.axes), new Map([...this.units, [axis, u]]));
    const ts = Array.from({ length: LINE_STEPS + 1 }, (_, k) => k / LINE_STEPS);
    let out;
    try {
      out = await api.interpolate(at(-SLIDER_RANGE), at(SLIDER_RANGE), ts, "latent");
    } catch {
      if (this.lineKey === key) this.lineKey = "";
      return; // each move then asks /api/decode itself, and shows its error
    }
    if (key !== this.lineKey) return;
    ts.forEach((_, k) => this.line.set(k, { nbrdf: out.nbrdf[k], flags: out.flags?.[k] ?? {} }));
  }

  /** The decoded position of `axis` at `u`, the others as they are, if decoded ahead. @param {string} axis @param {number} u */
  _lineHit(axis, u) {
    const k = Math.round((u + SLIDER_RANGE) / SLIDER_STEP);
    if (this._lineKey(axis) !== this.lineKey || Math.abs(-SLIDER_RANGE + k * SLIDER_STEP - u) > 1e-6) return undefined;
    return this.line.get(k);
  }

  /** The sliders changed: decode their latent (or, all at 0, show the material itself). @param {string} axis the one that moved */
  _move(axis = "") {
    const base = this.base;
    if (!base.nb || !base.latent || !this.axes) return;
    const seq = ++this.seq;
    const moved = [...this.units].filter(([, u]) => u !== 0);
    $("latent-state").textContent = moved.length ? "moved: " + moved.map(([k, u]) => `${k} ${formatUnits(u)}`).join(", ") : "";
    this.opts.sphere.hold();
    if (!moved.length) {
      this.decodes.drop(); // older moves waiting are dropped
      this.shownSeq = seq;
      this.shown = { key: base.name, latent: base.latent, flags: base.flags };
      this.opts.sphere.setMaterial(base.nb, base.name);
      showFlags($("sphere-flags"), base.flags);
      this.opts.onReset();
      return;
    }
    const key = `${base.name}~latent:${moved.map(([k, u]) => `${k}${u > 0 ? "+" : ""}${u}`).join(",")}`;
    const latent = moveLatent(base.latent, this.axes, this.units);
    const hit = axis ? this._lineHit(axis, this.units.get(axis) ?? 0) : undefined;
    if (hit) {
      this.decodes.drop(); // a move waiting for the server is older than this one
      this._show(hit, latent, key, seq);
      return;
    }
    this.decodes.push({ latent, key, seq, generation: this.generation });
  }

  /** @param {DecodeJob} job */
  async _decode({ latent, key, seq, generation }) {
    try {
      const out = await api.decode(latent);
      if (generation !== this.generation || seq < this.shownSeq) return; // a newer move is shown
      this._show(out, latent, key, seq);
    } catch (e) {
      if (seq !== this.seq || generation !== this.generation) return;
      this.opts.sphere.settle();
      note($("latent-note"), `cannot decode the moved latent: ${message(e)}`, "error");
    }
  }

  /** @param {Decoded} out @param {number[]} latent @param {string} key @param {number} seq */
  _show(out, latent, key, seq) {
    this.shownSeq = seq;
    this.shown = { key, latent, flags: out.flags };
    this.opts.sphere.setMaterial(out.nbrdf, key, { preview: true });
    showFlags($("sphere-flags"), out.flags);
    this.opts.onDecoded(out.nbrdf, latent, out.flags);
  }

  /** A strip of CANDIDATES new materials: random, or near this material. @param {boolean} near */
  async generate(near) {
    const seed = crypto.getRandomValues(new Uint32Array(1))[0];
    /** @type {{n: number, seed: number, near?: string, spread?: number}} */
    const p = { n: CANDIDATES, seed };
    if (near) { p.near = this.base.name; p.spread = +$("latent-spread").value; }
    const buttons = [$("latent-random"), $("latent-similar")];
    const was = buttons.map((b) => b.disabled);
    for (const b of buttons) b.disabled = true;
    try {
      const out = await busy($("latent-candidates"), api.generate(p));
      this.candidates = out.materials.map((m, k) => ({ ...m, key: `generated~${seed}.${k}` }));
      this._strip(near ? `near ${p.near}, spread ${p.spread}` : "random");
      note($("latent-candidates-note"), "");
    } catch (e) {
      note($("latent-candidates-note"), `cannot generate materials: ${message(e)}`, "error");
    } finally {
      buttons.forEach((b, k) => { b.disabled = was[k]; });
    }
  }

  /** Draw the candidates (one offscreen WebGL renderer, copied into small canvases). @param {string} how */
  _strip(how) {
    if (!this.thumbRenderer) {
      const c = document.createElement("canvas");
      c.width = c.height = THUMB_SIZE;
      this.thumbRenderer = new SphereRenderer(c, this.mlp, { variant: "texture" });
    }
    const r = this.thumbRenderer;
    const { lightTheta, lightPhi, exposure } = this.opts.sphere.view;
    const strip = $("latent-candidates");
    strip.replaceChildren();
    strip.dataset.how = how;
    this.candidates.forEach((cand, k) => {
      r.setMaterial(cand.nbrdf);
      r.drawDirectional({ lightTheta, lightPhi, exposure });
      const c = document.createElement("canvas");
      c.width = c.height = THUMB_SIZE;
      /** @type {CanvasRenderingContext2D} */ (c.getContext("2d")).drawImage(/** @type {HTMLCanvasElement} */ (r.canvas), 0, 0);
      const words = flagWords(cand.flags);
      c.setAttribute("role", "img");
      c.setAttribute("aria-label", `generated material ${k + 1}${words.length ? ": " + words.join("; ") : ""}`);
      const fig = document.createElement("figure");
      fig.dataset.key = cand.key;
      fig.title = ["Open this generated material", ...words].join("\n");
      const cap = document.createElement("figcaption");
      cap.textContent = `${k + 1}${words.length ? " ⚠" : ""}`;
      fig.append(c, cap);
      fig.addEventListener("click", () => this.opts.onOpen(cand));
      strip.append(fig);
    });
  }
}

/** @param {number} u */
function formatUnits(u) {
  return `${u > 0 ? "+" : u < 0 ? "−" : ""}${Math.abs(u).toFixed(1)} sd`;
}
