// @ts-check
/**
 * BRDF plots in the style of Disney's BRDF Explorer, evaluated with the JS reference MLP:
 * a polar lobe in the plane of incidence (f_r for wo swept over -90..90 degrees with wi at
 * theta_i, phi_i = 0; linear or log radius) and a theta_h x theta_d slice image at phi_d = 90
 * degrees (Rusinkiewicz angles; theta_h along x, theta_d down y).
 */
import { fr, frHalfDiff } from "../gl/mlp_ref.js";

/** @typedef {import("../gl/pack.js").Nbrdf} Nbrdf */

const COLORS = ["#e5484d", "#30a46c", "#3e63dd"];
const DECADES = 4;

/** @param {HTMLCanvasElement} canvas */
function context(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || 300, h = canvas.clientHeight || 200;
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(h * dpr);
  const g = /** @type {CanvasRenderingContext2D} */ (canvas.getContext("2d"));
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { g, w, h };
}

/**
 * Polar lobe plot. Returns the peak f_r (max over channels) for the caption.
 * @param {HTMLCanvasElement} canvas @param {Nbrdf} nb @param {number} thetaIDeg @param {boolean} log
 */
export function drawLobe(canvas, nb, thetaIDeg, log) {
  const { g, w, h } = context(canvas);
  const ti = (thetaIDeg * Math.PI) / 180;
  /** @type {[number, number, number]} */
  const wi = [Math.sin(ti), 0, Math.cos(ti)];
  const n = 181;
  const values = [];
  let peak = 1e-12;
  for (let k = 0; k < n; k++) {
    const to = ((k / (n - 1)) * 180 - 90) * (Math.PI / 180);
    const v = fr(nb, wi, [Math.sin(to), 0, Math.cos(to)]);
    values.push({ to, v });
    peak = Math.max(peak, ...v);
  }
  const cx = w / 2, cy = h - 14, R = Math.min(w / 2 - 8, h - 24);
  g.clearRect(0, 0, w, h);
  g.strokeStyle = "#8884";
  g.lineWidth = 1;
  for (const f of [0.25, 0.5, 0.75, 1]) {
    g.beginPath();
    g.arc(cx, cy, R * f, Math.PI, 2 * Math.PI);
    g.stroke();
  }
  g.beginPath();
  g.moveTo(cx - R, cy);
  g.lineTo(cx + R, cy);
  g.stroke();
  // wi (towards the light) on the +x side; the mirror direction is at -x
  g.strokeStyle = "#d9a400";
  g.lineWidth = 2;
  g.beginPath();
  g.moveTo(cx, cy);
  g.lineTo(cx + R * Math.sin(ti), cy - R * Math.cos(ti));
  g.stroke();
  const radius = (/** @type {number} */ f) => {
    if (!log) return f / peak;
    return Math.max(0, Math.log10(Math.max(f, 1e-30) / peak) + DECADES) / DECADES;
  };
  for (let c = 0; c < 3; c++) {
    g.strokeStyle = COLORS[c];
    g.lineWidth = 1.5;
    g.beginPath();
    values.forEach(({ to, v }, k) => {
      const r = R * radius(v[c]);
      const x = cx + r * Math.sin(to), y = cy - r * Math.cos(to);
      if (k === 0) g.moveTo(x, y);
      else g.lineTo(x, y);
    });
    g.stroke();
  }
  g.fillStyle = getComputedStyle(canvas).color || "#888";
  g.font = "11px system-ui, sans-serif";
  g.fillText(log ? `log radius, ${DECADES} decades below the peak ${peak.toPrecision(3)} /sr` : `peak ${peak.toPrecision(3)} /sr`, 6, 12);
  canvas.dataset.peak = String(peak);
  return peak;
}

/**
 * theta_h x theta_d slice at phi_d = 90 degrees, tone mapped f / (1 + f) then gamma 1/2.2.
 * @param {HTMLCanvasElement} canvas @param {Nbrdf} nb @param {number} [res]
 */
export function drawSlice(canvas, nb, res = 64) {
  canvas.width = canvas.height = res;
  const g = /** @type {CanvasRenderingContext2D} */ (canvas.getContext("2d"));
  const img = g.createImageData(res, res);
  for (let i = 0; i < res; i++) {
    const td = ((i + 0.5) / res) * (Math.PI / 2);
    for (let j = 0; j < res; j++) {
      const th = ((j + 0.5) / res) * (Math.PI / 2);
      const v = frHalfDiff(nb, th, td, Math.PI / 2);
      for (let c = 0; c < 3; c++) img.data[(i * res + j) * 4 + c] = Math.round(255 * Math.pow(v[c] / (1 + v[c]), 1 / 2.2));
      img.data[(i * res + j) * 4 + 3] = 255;
    }
  }
  g.putImageData(img, 0, 0);
}
