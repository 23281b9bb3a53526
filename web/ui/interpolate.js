// @ts-check
/**
 * Interpolation between two materials A and B: the slider t decodes through /api/interpolate
 * in latent space (left sphere) and, beside it, interpolates the weights directly in the
 * browser (right sphere), so the difference shows; a strip of N steps below.
 * With a third material C and the slider s: barycentric (1 - s)(1 - t) A + (1 - s) t B + s C
 * (latent: the A-B latent at t, then towards C's latent by s, both through /api/interpolate).
 * The URL mirrors the state: /?a=NAME&b=NAME&t=0.3 (&c=NAME&s=0.2).
 * When a pair is loaded, the slider's GRID_STEPS + 1 positions (its step is 0.01) are decoded
 * ahead through /api/interpolate in a few batched requests, so a drag shows server decodes
 * without a round trip per step; other t (deep links, barycentric) are decoded on demand.
 */
import * as api from "../api.js";
import { lerpWeights } from "../gl/pack.js";
import { SphereRenderer } from "../gl/sphere.js";
import { SphereView } from "./sphere_view.js";
import { LatestOnly } from "./latest_only.js";
import { note, message, busy } from "./status.js";
import { flagWords } from "./latent.js";

/** @typedef {import("../gl/pack.js").Nbrdf} Nbrdf */

const STRIP_STEPS = 7;
const STRIP_SIZE = 96;
/** slider positions decoded ahead: t = k / GRID_STEPS, k = 0..GRID_STEPS (the slider's step) */
const GRID_STEPS = 100;
/** POST /api/interpolate takes at most this many t values */
const MAX_T_PER_REQUEST = 64;

/** @typedef {{nbrdf: Nbrdf, latent: number[] | null, flags: Record<string, unknown>}} Decoded */

/** @param {string} id */
const $ = (id) => /** @type {any} */ (document.getElementById(id));

export class InterpolateView {
  /** @param {string} mlp @param {{onChange: () => void, onOpen: (nb: Nbrdf, name: string, latent: number[] | null) => void, features: {bundle: boolean, why: string}}} opts */
  constructor(mlp, opts) {
    this.opts = opts;
    const frame = (/** @type {string} */ id) => (/** @type {number} */ ms, /** @type {string} */ info) => { $(id).textContent = `${ms.toFixed(1)} ms (${info})`; };
    this.latentView = new SphereView($("interp-latent"), mlp, { size: 256, onFrame: frame("interp-latent-ms") });
    this.weightView = new SphereView($("interp-weights"), mlp, { size: 256, onFrame: frame("interp-weights-ms") });
    const stripCanvas = document.createElement("canvas");
    stripCanvas.width = stripCanvas.height = STRIP_SIZE;
    this.stripRenderer = new SphereRenderer(stripCanvas, mlp, { variant: "texture" });
    /** @type {Nbrdf | null} */ this.a = null;
    /** @type {Nbrdf | null} */ this.b = null;
    /** @type {Nbrdf | null} */ this.c = null;
    this.t = 0.5;
    this.s = 0;
    this.latentOk = true;
    /** numbers the slider moves; the latest move waiting for the server (one request at a time) */
    this.seq = 0;
    /** @type {LatestOnly<{a: string, b: string, t: number, c: string, s: number, key: string, seq: number}>} */
    this.decodes = new LatestOnly((job) => this._decode(job));
    /** the seq of the slider move whose decode the latent view shows */
    this.shownSeq = 0;
    /** @type {Map<number, Decoded>} decoded slider positions of `gridPair`, by k = t * GRID_STEPS */
    this.grid = new Map();
    this.gridPair = "";
    this.gridGeneration = 0;
    /** the t of the image shown in each panel (for tests and the caption) */
    this.shown = { latent: NaN, weights: NaN };
    $("interp-t").addEventListener("input", () => this.setT(+$("interp-t").value));
    $("interp-s").addEventListener("input", () => this.setS(+$("interp-s").value));
    $("interp-form").addEventListener("submit", (/** @type {Event} */ ev) => {
      ev.preventDefault();
      this.load($("interp-a").value.trim(), $("interp-b").value.trim(), this.t, $("interp-c").value.trim(), this.s);
    });
    $("interp-show-weights").addEventListener("change", () => this._showWeights($("interp-show-weights").checked));
    /** @type {number[] | null} the latent of the image in the latent view */
    this.latent = null;
    $("interp-open").addEventListener("click", () => this.latentView.renderer.material && this.opts.onOpen(this.latentView.renderer.material, this.latentView.key, this.latent));
  }

  /** Show or hide the direct weight interpolation (rendered only while shown). @param {boolean} on */
  _showWeights(on) {
    $("interp-show-weights").checked = on;
    $("interp-weights-panel").hidden = !on;
    if (on) this._weights();
  }

  _weights() {
    if (!this.a || !this.b || $("interp-weights-panel").hidden) return;
    let nb = lerpWeights(this.a, this.b, this.t);
    if (this.c) nb = lerpWeights(nb, this.c, this.s);
    this.weightView.setMaterial(nb, `${this._key()}:weights`, { preview: true });
    this.shown.weights = this.t;
  }

  get names() {
    return { a: $("interp-a").value.trim(), b: $("interp-b").value.trim(), c: this.c ? $("interp-c").value.trim() : "" };
  }

  /** The key of what is shown: "a~b@t", with C "a~b@t~c@s". */
  _key() {
    const { a, b, c } = this.names;
    return c ? `${a}~${b}@${this.t}~${c}@${this.s}` : `${a}~${b}@${this.t}`;
  }

  /**
   * @param {string} a @param {string} b @param {number} t
   * @param {string} [c] optional third material @param {number} [s] its share
   */
  async load(a, b, t, c = "", s = 0) {
    $("interp-a").value = a;
    $("interp-b").value = b;
    $("interp-c").value = c;
    note($("interp-note"), "");
    try {
      const [wa, wb, wc] = await busy($("interp-view"), Promise.all([api.weights(a), api.weights(b), c ? api.weights(c) : null]));
      this.a = wa;
      this.b = wb;
      this.c = wc;
    } catch (e) {
      note($("interp-note"), `cannot load the endpoints: ${message(e)}`, "error");
      return;
    }
    $("interp-s-label").hidden = !this.c;
    this.s = this.c ? Math.min(1, Math.max(0, s)) : 0;
    $("interp-s").value = String(this.s);
    $("interp-s-out").textContent = this.s.toFixed(2);
    this.latentOk = true;
    this.setT(t); // its own request goes first
    this._prefetchGrid();
    this.strip();
  }

  /** Decode the slider's positions for the loaded pair (not with a third material). */
  async _prefetchGrid() {
    const generation = ++this.gridGeneration;
    this.grid = new Map();
    const { a, b, c } = this.names;
    this.gridPair = c ? "" : `${a}~${b}`;
    if (c || !this.opts.features.bundle) return;
    const ks = Array.from({ length: GRID_STEPS + 1 }, (_, k) => k);
    for (let i = 0; i < ks.length; i += MAX_T_PER_REQUEST) {
      const chunk = ks.slice(i, i + MAX_T_PER_REQUEST);
      let out;
      try {
        out = await api.interpolate(a, b, chunk.map((k) => k / GRID_STEPS), "latent");
      } catch {
        return; // each slider move then asks the server itself, and shows its error
      }
      if (generation !== this.gridGeneration) return;
      chunk.forEach((k, j) => this.grid.set(k, { nbrdf: out.nbrdf[j], latent: out.latents?.[j] ?? null, flags: out.flags?.[j] ?? {} }));
    }
  }

  /** The decoded position t of the pair a~b, if prefetched. @param {string} a @param {string} b @param {number} t */
  _gridHit(a, b, t) {
    const k = Math.round(t * GRID_STEPS);
    if (`${a}~${b}` !== this.gridPair || Math.abs(t * GRID_STEPS - k) > 1e-6) return undefined;
    return this.grid.get(k);
  }

  /** @param {number} s share of C */
  setS(s) {
    this.s = Math.min(1, Math.max(0, s));
    $("interp-s").value = String(this.s);
    $("interp-s-out").textContent = this.s.toFixed(2);
    this.setT(this.t);
  }

  /** @param {number} t */
  setT(t) {
    this.t = Math.min(1, Math.max(0, t));
    $("interp-t").value = String(this.t);
    $("interp-t-out").textContent = this.t.toFixed(2);
    if (!this.a || !this.b) return;
    const { a, b, c } = this.names;
    const [wa, wb, wc] = [(1 - this.s) * (1 - this.t), (1 - this.s) * this.t, this.s];
    $("interp-bary").textContent = c ? `weights A ${wa.toFixed(2)} · B ${wb.toFixed(2)} · C ${wc.toFixed(2)}` : "";
    this._weights();
    this.latentView.hold();
    this.opts.onChange();
    this._latent(a, b, this.t, c, this.s);
  }

  /**
   * Decode through the server, one request at a time: a slider move while one is in flight
   * waits for it (replacing any move already waiting), so a drag does not pile requests up on
   * the server; each answer is shown unless the endpoints changed meanwhile.
   * @param {string} a @param {string} b @param {number} t @param {string} c @param {number} s
   */
  _latent(a, b, t, c, s) {
    const seq = ++this.seq;
    const hit = c ? undefined : this._gridHit(a, b, t);
    if (hit) {
      this.decodes.drop(); // a move waiting for the server is older than this one
      this._showDecoded(hit, this._key(), t, seq);
      return;
    }
    this.decodes.push({ a, b, t, c, s, key: this._key(), seq });
  }

  /** @param {Decoded} out @param {string} key @param {number} t @param {number} seq */
  _showDecoded(out, key, t, seq) {
    this.shownSeq = seq;
    this.latentView.setMaterial(out.nbrdf, key, { preview: true });
    this.latent = out.latent;
    this.shown.latent = t;
    note($("interp-latent-note"), flagWords(out.flags).join(". "), "info");
  }

  /** @param {{a: string, b: string, t: number, c: string, s: number, key: string, seq: number}} job */
  async _decode({ a, b, t, c, s, key, seq }) {
    const same = () => { const n = this.names; return n.a === a && n.b === b && n.c === c; };
    try {
      if (!this.opts.features.bundle) throw new Error(this.opts.features.why);
      let out = await api.interpolate(a, b, t, "latent");
      if (c && out.latents) out = await api.interpolate(out.latents[0], c, s, "latent");
      if (!same() || seq < this.shownSeq) return; // a newer move is already shown
      this._showDecoded({ nbrdf: out.nbrdf[0], latent: out.latents?.[0] ?? null, flags: out.flags?.[0] ?? {} }, key, t, seq);
    } catch (e) {
      if (seq !== this.seq) return;
      this.latentView.settle();
      this.latentOk = false;
      $("interp-latent").dataset.error = message(e);
      note($("interp-latent-note"), `latent interpolation unavailable: ${message(e)}; the direct weight interpolation is shown on the right`, "error");
      if (!$("interp-show-weights").checked) this._showWeights(true);
    }
  }

  /** The strip of STRIP_STEPS images, latent space when available, else weights. */
  async strip() {
    if (!this.a || !this.b) return;
    const { a, b } = this.names;
    const ts = Array.from({ length: STRIP_STEPS }, (_, k) => k / (STRIP_STEPS - 1));
    /** @type {Nbrdf[]} */
    let nets;
    let space = "latent";
    try {
      if (!this.opts.features.bundle) throw new Error(this.opts.features.why);
      nets = (await api.interpolate(a, b, ts, "latent")).nbrdf;
    } catch {
      space = "weights";
      const wa = this.a, wb = this.b;
      nets = ts.map((t) => lerpWeights(wa, wb, t));
    }
    const strip = $("interp-strip");
    strip.replaceChildren();
    nets.forEach((nb, k) => {
      this.stripRenderer.setMaterial(nb);
      this.stripRenderer.drawDirectional({ lightTheta: 45, lightPhi: 0, exposure: 1 });
      const c = document.createElement("canvas");
      c.width = c.height = STRIP_SIZE;
      /** @type {CanvasRenderingContext2D} */ (c.getContext("2d")).drawImage(/** @type {HTMLCanvasElement} */ (this.stripRenderer.canvas), 0, 0);
      c.title = `t = ${ts[k].toFixed(2)}`;
      c.setAttribute("role", "img");
      c.setAttribute("aria-label", `${space} interpolation at t = ${ts[k].toFixed(2)}`);
      const fig = document.createElement("figure");
      const cap = document.createElement("figcaption");
      cap.textContent = ts[k].toFixed(2);
      fig.append(c, cap);
      fig.addEventListener("click", () => this.setT(ts[k]));
      strip.append(fig);
    });
    $("interp-strip-caption").textContent = `${STRIP_STEPS} steps, ${space} space`;
  }
}
