// @ts-check
/**
 * Per-material summaries computed in the browser from the weights (JS reference MLP):
 * a display colour (the directional albedo of `mlp_ref.albedo`, gamma 1/2.2) and, when the
 * server has no embedding (no autoencoder bundle), a fallback 2-D map: PCA of an appearance
 * signature, log(1 + f_r) at 24 fixed direction pairs x RGB.
 */
import { albedo, frHalfDiff } from "../gl/mlp_ref.js";

/** @typedef {import("../gl/pack.js").Nbrdf} Nbrdf */

/** @param {number[]} rgb linear @returns {string} CSS colour */
export function cssColor(rgb) {
  const c = rgb.map((v) => Math.round(255 * Math.pow(Math.min(1, Math.max(0, v)), 1 / 2.2)));
  return `rgb(${c[0]}, ${c[1]}, ${c[2]})`;
}

/** @param {Nbrdf} nb */
export function colorOf(nb) {
  return cssColor(albedo(nb));
}

/** @param {Nbrdf} nb @returns {number[]} */
export function signature(nb) {
  const out = [];
  for (const th of [0, 0.1, 0.3, 0.6, 0.9, 1.2]) {
    for (const td of [0.2, 0.8, 1.2, 1.45]) {
      for (const v of frHalfDiff(nb, th, td, Math.PI / 2)) out.push(Math.log1p(Math.max(0, v)));
    }
  }
  return out;
}

/**
 * First two principal components of the rows of X (n x d), by power iteration with deflation.
 * @param {number[][]} X @returns {Array<[number, number]>}
 */
export function pca2(X) {
  const n = X.length, d = X[0].length;
  const mean = new Array(d).fill(0);
  X.forEach((r) => r.forEach((v, k) => { mean[k] += v / n; }));
  const C = X.map((r) => r.map((v, k) => v - mean[k]));
  /** @type {number[][]} */
  const comps = [];
  for (let c = 0; c < 2; c++) {
    let v = Array.from({ length: d }, (_, k) => Math.sin(k + 1 + c));
    for (let it = 0; it < 100; it++) {
      const proj = C.map((r) => r.reduce((s, x, k) => s + x * v[k], 0));
      const nv = new Array(d).fill(0);
      C.forEach((r, i) => r.forEach((x, k) => { nv[k] += x * proj[i]; }));
      for (const p of comps) {
        const dot = nv.reduce((s, x, k) => s + x * p[k], 0);
        for (let k = 0; k < d; k++) nv[k] -= dot * p[k];
      }
      const norm = Math.hypot(...nv) || 1;
      v = nv.map((x) => x / norm);
    }
    comps.push(v);
  }
  return C.map((r) => /** @type {[number, number]} */ (comps.map((p) => r.reduce((s, x, k) => s + x * p[k], 0))));
}
