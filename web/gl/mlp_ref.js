// @ts-check
/**
 * Reference forward pass of the NBRDF MLP in plain JS (float64 arithmetic on float32 weights),
 * a line-by-line port of `training/glsl/nbrdf_mlp.glsl`. Used by the lobe and slice plots and
 * by the Node test against `training/golden_vectors.json`.
 * Conventions (`training/conventions.py`): local frame n = +z, wi towards the light, wo
 * towards the viewer, f_r linear RGB without the cosine.
 */

/** @typedef {import("./pack.js").Nbrdf} Nbrdf */
/** @typedef {[number, number, number]} Vec3 */

/**
 * (wi, wo) local unit vectors -> network input (h, d) (6 values); isotropic: phi_h = 0 in h.
 * @param {Vec3} wi @param {Vec3} wo @param {boolean} [anisotropic]
 * @returns {number[]}
 */
export function networkInput(wi, wo, anisotropic = false) {
  const s = [wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]];
  const lenS = Math.hypot(s[0], s[1], s[2]);
  const h = lenS > 1e-7 ? [s[0] / lenS, s[1] / lenS, s[2] / lenS] : [0, 0, 1];
  const sinH = Math.hypot(h[0], h[1]);
  const cosH = Math.min(1, Math.max(-1, h[2]));
  let cp = 1, sp = 0;
  if (sinH > 1e-6) { cp = h[0] / sinH; sp = h[1] / sinH; }
  const r = [cp * wi[0] + sp * wi[1], -sp * wi[0] + cp * wi[1], wi[2]];
  const d = [cosH * r[0] - sinH * r[2], r[1], sinH * r[0] + cosH * r[2]];
  const hIn = anisotropic ? h : [sinH, 0, cosH];
  return [...hIn, ...d];
}

/**
 * Raw network output (before max(exp(x) - 1, 0)) for one input of 6 values.
 * @param {Nbrdf} nb @param {ArrayLike<number>} x @returns {number[]}
 */
export function raw(nb, x) {
  /** @type {ArrayLike<number>} */
  let a = x;
  nb.layers.forEach((l, j) => {
    const y = new Float64Array(l.nOut);
    for (let o = 0; o < l.nOut; o++) {
      let acc = l.b[o];
      const row = o * l.nIn;
      for (let i = 0; i < l.nIn; i++) acc += l.W[row + i] * a[i];
      y[o] = j < nb.layers.length - 1 ? Math.max(acc, 0) : acc;
    }
    a = y;
  });
  return Array.from(a);
}

/**
 * f_r (linear RGB, no cosine) for local directions; 0 below the horizon.
 * @param {Nbrdf} nb @param {Vec3} wi @param {Vec3} wo @returns {number[]}
 */
export function fr(nb, wi, wo) {
  if (wi[2] <= 0 || wo[2] <= 0) return [0, 0, 0];
  return raw(nb, networkInput(wi, wo, nb.anisotropic)).map((v) => Math.max(Math.expm1(v), 0));
}

/**
 * f_r from Rusinkiewicz angles (radians; phi_h = 0): (theta_h, theta_d, phi_d) -> RGB.
 * Directions under the horizon give 0, as in `fr`.
 * @param {Nbrdf} nb @param {number} thetaH @param {number} thetaD @param {number} phiD
 * @returns {number[]}
 */
export function frHalfDiff(nb, thetaH, thetaD, phiD) {
  const d = [Math.sin(thetaD) * Math.cos(phiD), Math.sin(thetaD) * Math.sin(phiD), Math.cos(thetaD)];
  // wi = R_y(theta_h) d (phi_h = 0); wo = 2 (wi.h) h - wi
  const ch = Math.cos(thetaH), sh = Math.sin(thetaH);
  /** @type {Vec3} */
  const wi = [ch * d[0] + sh * d[2], d[1], -sh * d[0] + ch * d[2]];
  const h = [sh, 0, ch];
  const dot = wi[0] * h[0] + wi[2] * h[2];
  /** @type {Vec3} */
  const wo = [2 * dot * h[0] - wi[0], -wi[1], 2 * dot * h[2] - wi[2]];
  return fr(nb, wi, wo);
}

/**
 * A colour summary of a material: mean of f_r cos(theta_i) pi over a fixed set of light
 * directions with the viewer at 45 degrees (a rough directional albedo, linear RGB).
 * @param {Nbrdf} nb @returns {number[]}
 */
export function albedo(nb) {
  /** @type {Vec3} */
  const wo = [Math.SQRT1_2, 0, Math.SQRT1_2];
  const sum = [0, 0, 0];
  const n = 64;
  for (let k = 0; k < n; k++) {
    const u = (k + 0.5) / n;
    const phi = k * Math.PI * (3 - Math.sqrt(5));
    const r = Math.sqrt(u);
    /** @type {Vec3} */
    const wi = [r * Math.cos(phi), r * Math.sin(phi), Math.sqrt(1 - u)];
    const f = fr(nb, wi, wo);
    for (let c = 0; c < 3; c++) sum[c] += (f[c] * Math.PI) / n; // cosine-weighted: pdf = cos / pi
  }
  return sum;
}
