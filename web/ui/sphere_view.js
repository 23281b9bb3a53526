// @ts-check
/**
 * A live sphere on a canvas: owns one SphereRenderer, coalesces redraws into animation frames,
 * bakes the weights into the shader once they have been still for BAKE_DELAY_MS, runs the
 * progressive environment accumulation, and turns pointer drags / arrow keys into light moves.
 * Material changes marked `preview` (the interpolation slider) are first drawn at half
 * resolution and stretched (a new image within one short frame), then at full resolution with baked weights
 * once the slider has been still for BAKE_DELAY_MS.
 * After each full-resolution draw the canvas carries `data-rendered="<key>#<n>"` (n counts
 * draws) and `data-variant`; after a preview draw `data-preview="<key>#<n>"`. Tests wait on them.
 */
import { SphereRenderer } from "../gl/sphere.js";
import { showError } from "./status.js";

/** @typedef {import("../gl/pack.js").Nbrdf} Nbrdf */

export const BAKE_DELAY_MS = 150;
const ENV_MAX_SAMPLES = 512;

export class SphereView {
  /**
   * @param {HTMLCanvasElement} canvas @param {string} mlp the shared GLSL source
   * @param {{size?: number, interactive?: boolean, onLight?: (theta: number, phi: number) => void, onFrame?: (ms: number, info: string) => void}} [opts]
   */
  constructor(canvas, mlp, opts = {}) {
    this.canvas = canvas;
    canvas.width = canvas.height = opts.size ?? 256;
    /** the full drawing-buffer size (the canvas is half that during a preview) */
    this.targetSize = canvas.width;
    this.previewPending = false;
    this.renderer = new SphereRenderer(canvas, mlp);
    this.view = { lightTheta: 45, lightPhi: 0, exposure: 1 };
    /** @type {"directional" | "environment"} */
    this.lighting = "directional";
    this.key = "";
    this.draws = 0;
    this.pending = 0;
    /** @type {ReturnType<typeof setTimeout> | undefined} */
    this.bakeTimer = undefined;
    this.onFrame = opts.onFrame;
    this.onLight = opts.onLight;
    this.lastMs = 0;
    if (opts.interactive) this._interact();
    canvas.addEventListener("webglcontextlost", (ev) => {
      ev.preventDefault();
      this.canvas.dataset.error = "context lost";
      showError("the browser dropped this view's WebGL context (too many, or a GPU reset): reload the page", "WebGL");
    });
  }

  /**
   * @param {Nbrdf} nb @param {string} key what is shown (material name, "a~b@t")
   * @param {{preview?: boolean}} [opts] draw a half-resolution preview first
   */
  setMaterial(nb, key, opts = {}) {
    this.renderer.setMaterial(nb);
    this.key = key;
    this.canvas.dataset.material = key;
    this.previewPending = Boolean(opts.preview) && this.lighting === "directional";
    clearTimeout(this.bakeTimer);
    this.bakeTimer = setTimeout(() => this._bake(), BAKE_DELAY_MS);
    this.schedule();
  }

  /**
   * A newer material is on its way (the slider moved): drop the work still queued for the one
   * shown, its bake and a full-resolution redraw, so it does not delay the next image. A pending
   * preview is kept. `setMaterial` or `settle` re-arm the bake.
   */
  hold() {
    clearTimeout(this.bakeTimer);
    if (this.pending && !this.previewPending) {
      cancelAnimationFrame(this.pending);
      this.pending = 0;
    }
  }

  /** Bake and redraw at full resolution after BAKE_DELAY_MS (the material stays as it is). */
  settle() {
    clearTimeout(this.bakeTimer);
    if (this.renderer.material) this.bakeTimer = setTimeout(() => this._bake(), BAKE_DELAY_MS);
  }

  _bake() {
    // still for BAKE_DELAY_MS: a preview whose animation frame has not run yet (a loaded
    // machine can run this timer first) is dropped, else that frame would draw the preview
    // last and nothing would redraw at full resolution
    this.previewPending = false;
    this._fullSize();
    if (this.renderer.variant !== "auto" || !this.renderer.material) {
      this.schedule();
      return;
    }
    try {
      this.renderer.bake();
      this.schedule();
    } catch (e) {
      showError(e, "baking the shader");
    }
  }

  /** @param {Partial<{lightTheta: number, lightPhi: number, exposure: number}>} v */
  setView(v) {
    const changesLight = v.lightTheta !== undefined || v.lightPhi !== undefined;
    Object.assign(this.view, v);
    if (changesLight) this.renderer.resetEnvironment();
    this.schedule();
  }

  /** @param {"directional" | "environment"} mode */
  setLighting(mode) {
    this.lighting = mode;
    this.renderer.resetEnvironment();
    this.schedule();
  }

  _fullSize() {
    if (this.canvas.width !== this.targetSize) this.canvas.width = this.canvas.height = this.targetSize;
  }

  /** @param {number} size */
  setSize(size) {
    this.targetSize = size;
    this.previewPending = false;
    this.canvas.width = this.canvas.height = size;
    this.renderer.resetEnvironment();
    this.schedule();
  }

  /** @param {import("../gl/sphere.js").Variant | "auto"} v */
  setVariant(v) {
    this.renderer.setVariant(v);
    this.schedule();
  }

  schedule() {
    if (!this.pending) this.pending = requestAnimationFrame(() => this.drawNow());
  }

  /** Draw immediately (also used by benchmarks); returns milliseconds including GPU completion. */
  drawNow() {
    this.pending = 0;
    if (!this.renderer.material) return 0;
    const t0 = performance.now();
    let info = "";
    try {
      if (this.previewPending) {
        this.previewPending = false;
        this.renderer.drawDirectional(this.view, 0.5);
        this.renderer.finish();
        this.draws++;
        this.canvas.dataset.preview = `${this.key}#${this.draws}`;
        this.lastMs = performance.now() - t0;
        this.onFrame?.(this.lastMs, `${this.renderer.lastVariant}, half-resolution preview`);
        return this.lastMs;
      }
      this._fullSize();
      if (this.lighting === "environment") {
        const n = this.renderer.stepEnvironment(this.view.exposure);
        info = `${n} samples/pixel`;
        if (n < ENV_MAX_SAMPLES) this.schedule();
      } else {
        this.renderer.drawDirectional(this.view);
      }
      this.renderer.finish();
    } catch (e) {
      showError(e, "rendering the sphere");
      this.canvas.dataset.error = String(e);
      return 0;
    }
    this.lastMs = performance.now() - t0;
    this.draws++;
    this.canvas.dataset.variant = this.renderer.lastVariant;
    this.canvas.dataset.rendered = `${this.key}#${this.draws}`;
    this.onFrame?.(this.lastMs, `${this.renderer.lastVariant}${info ? ", " + info : ""}`);
    return this.lastMs;
  }

  _interact() {
    const c = this.canvas;
    c.tabIndex = 0;
    let dragging = false;
    /** @param {PointerEvent} ev */
    const move = (ev) => {
      const r = c.getBoundingClientRect();
      const x = ((ev.clientX - r.left) / r.width) * 2 - 1;
      const y = 1 - ((ev.clientY - r.top) / r.height) * 2;
      const len = Math.hypot(x, y);
      const z = len < 1 ? Math.sqrt(1 - len * len) : 0;
      const theta = (Math.acos(Math.min(1, z)) * 180) / Math.PI;
      const phi = (Math.atan2(y, x) * 180) / Math.PI;
      this.onLight?.(Math.min(theta, 89.9), phi);
    };
    c.addEventListener("pointerdown", (ev) => {
      dragging = true;
      c.setPointerCapture(ev.pointerId);
      move(ev);
    });
    c.addEventListener("pointermove", (ev) => dragging && move(ev));
    c.addEventListener("pointerup", () => { dragging = false; });
    c.addEventListener("keydown", (ev) => {
      const step = ev.shiftKey ? 10 : 2;
      let { lightTheta: t, lightPhi: p } = this.view;
      if (ev.key === "ArrowUp") t -= step;
      else if (ev.key === "ArrowDown") t += step;
      else if (ev.key === "ArrowLeft") p -= step;
      else if (ev.key === "ArrowRight") p += step;
      else return;
      ev.preventDefault();
      this.onLight?.(Math.max(0, Math.min(89.9, t)), ((p + 540) % 360) - 180);
    });
  }
}
