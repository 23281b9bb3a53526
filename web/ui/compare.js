// @ts-check
/**
 * Compare: the NBRDF rendered in WebGL (this browser), the server's moderngl PNG of the same
 * material and light, the best GGX fit (fitted here, `fit.js`, rendered by the server's
 * analytic path), and |WebGL - server| x 10 with its statistics in 8-bit levels.
 */
import * as api from "../api.js";
import { SphereView } from "./sphere_view.js";
import { note, message } from "./status.js";
import { fitGGX } from "./fit.js";
import { fr } from "../gl/mlp_ref.js";

/** @param {string} id */
const $ = (id) => /** @type {any} */ (document.getElementById(id));
const SIZE = 256;
const GAIN = 10;

/** @param {HTMLCanvasElement} c @param {CanvasImageSource} img */
function put(c, img) {
  c.width = c.height = SIZE;
  const g = /** @type {CanvasRenderingContext2D} */ (c.getContext("2d", { willReadFrequently: true }));
  g.drawImage(img, 0, 0, SIZE, SIZE);
  return g.getImageData(0, 0, SIZE, SIZE);
}

export class CompareView {
  /** @param {string} mlp */
  constructor(mlp) {
    this.view = new SphereView($("cmp-webgl"), mlp, { size: SIZE });
    this.view.setVariant("baked");
    this.name = "";
  }

  /** @param {string} name @param {{lightTheta: number, lightPhi: number, exposure: number}} light */
  async open(name, light) {
    this.name = name;
    $("cmp-title").textContent = name;
    for (const id of ["cmp-note", "cmp-fit-note"]) note($(id), "");
    const params = { size: SIZE, ...light };
    let nb;
    try {
      nb = await api.weights(name);
      this.view.setMaterial(nb, name);
      this.view.setView(light);
      this.view.drawNow();
    } catch (e) {
      note($("cmp-note"), `WebGL render failed: ${message(e)}`, "error");
      return;
    }
    const webgl = put($("cmp-webgl-copy"), $("cmp-webgl"));
    let server;
    try {
      server = put($("cmp-server"), await api.image(api.renderUrl({ material: name, ...params })));
    } catch (e) {
      note($("cmp-note"), `server render unavailable: ${message(e)}`, "error");
    }
    if (server) this._diff(webgl, server);
    try {
      const model = nb;
      const fit = fitGGX((wi, wo) => fr(model, wi, wo));
      put($("cmp-fit"), await api.image(api.renderUrl({ analytic: fit.spec, ...params })));
      $("cmp-fit-caption").textContent = `${fit.spec} (log error ${fit.error.toFixed(3)})`;
      $("cmp-fit").dataset.spec = fit.spec;
    } catch (e) {
      const c = $("cmp-fit");
      /** @type {CanvasRenderingContext2D} */ (c.getContext("2d")).clearRect(0, 0, c.width, c.height);
      note($("cmp-fit-note"), `analytic fit unavailable: ${message(e)}`, "error");
    }
    $("cmp-view").dataset.compared = name;
  }

  /** @param {ImageData} a @param {ImageData} b */
  _diff(a, b) {
    const c = $("cmp-diff");
    c.width = c.height = SIZE;
    const g = /** @type {CanvasRenderingContext2D} */ (c.getContext("2d"));
    const out = g.createImageData(SIZE, SIZE);
    let sum = 0, max = 0;
    for (let k = 0; k < a.data.length; k += 4) {
      for (let ch = 0; ch < 3; ch++) {
        const d = Math.abs(a.data[k + ch] - b.data[k + ch]);
        sum += d;
        max = Math.max(max, d);
        out.data[k + ch] = Math.min(255, d * GAIN);
      }
      out.data[k + 3] = 255;
    }
    g.putImageData(out, 0, 0);
    const mean = sum / (3 * SIZE * SIZE);
    $("cmp-diff-caption").textContent = `|WebGL − server| × ${GAIN}: mean ${mean.toFixed(3)}, max ${max} (8-bit levels)`;
    c.dataset.mean = String(mean);
    c.dataset.max = String(max);
  }
}
