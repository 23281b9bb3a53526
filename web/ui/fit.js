// @ts-check
/**
 * The best GGX fit of a BRDF, in the browser: `training.analytic.ggx_fr` (kd / pi + D vis F,
 * Schlick F with F0 = ks, height-correlated Smith) ported to JS, fitted to any f_r function.
 *
 * For each alpha (a log grid on 0.005 .. 1, refined by golden-section search), kd and ks (per RGB channel, both in [0, 1]) are
 * the least-squares solution for f_r cos(theta_i) over a fixed set of 1024 direction pairs,
 * iteratively reweighted by 1 / (1 + v)^2 (v between the target and the model: an
 * approximation of a log-space error; the model is linear in kd and ks for a fixed alpha);
 * alpha is then chosen by the
 * log-space error of Sztrajman et al. Eq. 1, mean |log(1 + f cos) - log(1 + g cos)|.
 */

/** @typedef {[number, number, number]} Vec3 */
/** @typedef {(wi: Vec3, wo: Vec3) => number[]} FrFn */

const PI = Math.PI;

/**
 * GGX f_r = kd / pi + D(h) vis F(wi.h) (training.analytic.ggx_fr), 0 below the horizon.
 * @param {Vec3} wi @param {Vec3} wo @param {number} alpha @param {number[]} kd @param {number[]} ks
 */
export function ggxFr(wi, wo, alpha, kd, ks) {
  const t = ggxTerms(wi, wo, alpha);
  if (!t) return [0, 0, 0];
  return [0, 1, 2].map((c) => kd[c] / PI + t.s * (ks[c] * (1 - t.m) + t.m));
}

/** D vis (s) and the Schlick weight m = (1 - wi.h)^5, or null below the horizon. @param {Vec3} wi @param {Vec3} wo @param {number} alpha */
function ggxTerms(wi, wo, alpha) {
  if (wi[2] <= 0 || wo[2] <= 0) return null;
  const sx = wi[0] + wo[0], sy = wi[1] + wo[1], sz = wi[2] + wo[2];
  const n = Math.hypot(sx, sy, sz);
  const h = n > 1e-7 ? [sx / n, sy / n, sz / n] : [0, 0, 1];
  const a2 = alpha * alpha;
  const ci = Math.min(1, Math.max(1e-12, wi[2])), co = Math.min(1, Math.max(1e-12, wo[2]));
  const tt = h[2] * h[2] * (a2 - 1) + 1;
  const D = h[2] > 0 ? a2 / (PI * tt * tt) : 0;
  const vis = 0.5 / (co * Math.sqrt(ci * ci * (1 - a2) + a2) + ci * Math.sqrt(co * co * (1 - a2) + a2));
  const cd = Math.min(1, Math.max(0, wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]));
  return { s: D * vis, m: Math.pow(1 - cd, 5) };
}

/** The fixed direction pairs: theta_h dense near 0 (highlights), theta_d, phi_d on a grid. */
function pairs() {
  /** @type {Array<[Vec3, Vec3]>} */
  const out = [];
  for (let i = 0; i < 16; i++) {
    const th = Math.pow((i + 0.5) / 16, 2) * (PI / 2);
    for (let j = 0; j < 16; j++) {
      const td = ((j + 0.5) / 16) * (PI / 2);
      for (let k = 0; k < 4; k++) {
        const pd = ((k + 0.5) / 4) * PI;   // phi_d in (0, pi): reciprocity covers the rest
        const d = [Math.sin(td) * Math.cos(pd), Math.sin(td) * Math.sin(pd), Math.cos(td)];
        const ch = Math.cos(th), sh = Math.sin(th);
        /** @type {Vec3} */
        const wi = [ch * d[0] + sh * d[2], d[1], -sh * d[0] + ch * d[2]];
        const dot = wi[0] * sh + wi[2] * ch;
        /** @type {Vec3} */
        const wo = [2 * dot * sh - wi[0], -wi[1], 2 * dot * ch - wi[2]];
        if (wi[2] > 0 && wo[2] > 0) out.push([wi, wo]);
      }
    }
  }
  return out;
}

/**
 * Weighted least squares of y ~ a x1 + b x2 with a, b in [0, 1] (2 unknowns: the
 * unconstrained solution if feasible, else the best on the box edges).
 * @param {number[]} y @param {number[]} x1 @param {number[]} x2 @param {number[]} w
 */
function boxLs2(y, x1, x2, w) {
  let s11 = 0, s12 = 0, s22 = 0, s1y = 0, s2y = 0;
  for (let k = 0; k < y.length; k++) {
    s11 += w[k] * x1[k] * x1[k]; s12 += w[k] * x1[k] * x2[k]; s22 += w[k] * x2[k] * x2[k];
    s1y += w[k] * x1[k] * y[k]; s2y += w[k] * x2[k] * y[k];
  }
  const loss = (/** @type {number} */ a, /** @type {number} */ b) => a * a * s11 + 2 * a * b * s12 + b * b * s22 - 2 * a * s1y - 2 * b * s2y;
  const clip = (/** @type {number} */ v) => Math.min(1, Math.max(0, v));
  const det = s11 * s22 - s12 * s12;
  /** @type {Array<[number, number]>} */
  const cands = [];
  if (det > 1e-30) {
    const a = (s1y * s22 - s2y * s12) / det, b = (s2y * s11 - s1y * s12) / det;
    if (a >= 0 && a <= 1 && b >= 0 && b <= 1) return [a, b];
  }
  for (const a of [0, 1]) cands.push([a, clip(s22 > 0 ? (s2y - a * s12) / s22 : 0)]);
  for (const b of [0, 1]) cands.push([clip(s11 > 0 ? (s1y - b * s12) / s11 : 0), b]);
  return cands.reduce((best, c) => (loss(c[0], c[1]) < loss(best[0], best[1]) ? c : best));
}

/**
 * Fit GGX to `fr`. @param {FrFn} fr
 * @returns {{alpha: number, kd: number[], ks: number[], error: number, spec: string}}
 */
export function fitGGX(fr) {
  const P = pairs();
  const target = P.map(([wi, wo]) => fr(wi, wo).map((v) => v * wi[2]));
  const x1 = P.map(([wi]) => wi[2] / PI);
  /** kd, ks and the log error for one alpha @param {number} alpha */
  const solve = (alpha) => {
    const terms = P.map(([wi, wo]) => /** @type {{s: number, m: number}} */ (ggxTerms(wi, wo, alpha)));
    const kd = [0, 0, 0], ks = [0, 0, 0];
    const x2 = P.map(([wi], k) => terms[k].s * (1 - terms[k].m) * wi[2]);
    const offset = P.map(([wi], k) => terms[k].s * terms[k].m * wi[2]);   // the Fresnel part kept at ks = 0
    for (let c = 0; c < 3; c++) {
      const y = P.map((_, k) => target[k][c] - offset[k]);
      // iteratively reweighted: w = 1 / (1 + v)^2 with v between target and model, so that
      // least squares approximates the log-space error (first pass: the ks = 0 model)
      let w = P.map((_, k) => 1 / (1 + target[k][c] + offset[k]) ** 2);
      for (let it = 0; it < 3; it++) {
        [kd[c], ks[c]] = boxLs2(y, x1, x2, w);
        w = P.map((_, k) => 1 / (1 + 0.5 * (target[k][c] + kd[c] * x1[k] + ks[c] * x2[k] + offset[k])) ** 2);
      }
    }
    let error = 0;
    P.forEach(([wi], k) => {
      for (let c = 0; c < 3; c++) {
        const model = (kd[c] / PI + terms[k].s * (ks[c] * (1 - terms[k].m) + terms[k].m)) * wi[2];
        error += Math.abs(Math.log1p(Math.max(0, model)) - Math.log1p(Math.max(0, target[k][c])));
      }
    });
    return { alpha, kd, ks, error: error / (3 * P.length), spec: "" };
  };
  // log grid over alpha, then golden-section search between the best point's neighbours
  const G = 32, lo = Math.log(0.005), hi = Math.log(1);
  const at = (/** @type {number} */ u) => solve(Math.exp(u));
  let bestG = 0, best = at(lo);
  for (let g = 1; g <= G; g++) {
    const r = at(lo + ((hi - lo) * g) / G);
    if (r.error < best.error) { best = r; bestG = g; }
  }
  let a = lo + ((hi - lo) * Math.max(0, bestG - 1)) / G, b = lo + ((hi - lo) * Math.min(G, bestG + 1)) / G;
  const phi = (Math.sqrt(5) - 1) / 2;
  let c = b - phi * (b - a), d = a + phi * (b - a), fc = at(c), fd = at(d);
  for (let it = 0; it < 30; it++) {
    if (fc.error < fd.error) { b = d; d = c; fd = fc; c = b - phi * (b - a); fc = at(c); }
    else { a = c; c = d; fc = fd; d = a + phi * (b - a); fd = at(d); }
  }
  for (const r of [fc, fd]) if (r.error < best.error) best = r;
  const f = (/** @type {number[]} */ v) => v.map((x) => +x.toPrecision(5)).join("/");
  best.spec = `ggx:alpha=${+best.alpha.toPrecision(5)},kd=${f(best.kd)},ks=${f(best.ks)}`;
  return best;
}
