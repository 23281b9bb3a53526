// @ts-check
/**
 * The map of all materials: a 2-D scatter (t-SNE or PCA from the server; the in-browser
 * appearance PCA when the server has none), dots coloured by albedo, test-split materials
 * ringed, user-saved ones drawn as squares; hover shows a preview, wheel / +- zoom, drag /
 * arrow keys pan, search by name (Enter opens the first match). `data-points` on the canvas
 * counts the dots drawn.
 */
import { renderUrl } from "../api.js";

/** @typedef {import("../api.js").MaterialInfo} MaterialInfo */
/** @typedef {{name: string, x: number, y: number, approximate?: boolean}} Point */

export class MapView {
  /**
   * @param {HTMLElement} root the #map-view section
   * @param {{onOpen: (name: string) => void, onMethod: (method: "tsne" | "pca") => void}} opts
   */
  constructor(root, opts) {
    this.root = root;
    this.canvas = /** @type {HTMLCanvasElement} */ (root.querySelector("#map-canvas"));
    this.tip = /** @type {HTMLElement} */ (root.querySelector("#map-tip"));
    this.search = /** @type {HTMLInputElement} */ (root.querySelector("#map-search"));
    this.results = /** @type {HTMLElement} */ (root.querySelector("#map-results"));
    this.caption = /** @type {HTMLElement} */ (root.querySelector("#map-caption"));
    this.opts = opts;
    /** @type {MaterialInfo[]} */
    this.materials = [];
    /** @type {Map<string, string>} */
    this.colors = new Map();
    /** @type {Point[]} */
    this.points = [];
    this.zoom = 1;
    this.pan = [0, 0];
    /** @type {string | null} */
    this.hover = null;
    this.query = "";
    this._events();
    new ResizeObserver(() => this.draw()).observe(this.canvas);
  }

  /** @param {MaterialInfo[]} materials */
  setMaterials(materials) {
    this.materials = materials;
    this._results();
  }

  /** @param {string} name @param {string} css */
  setColor(name, css) {
    this.colors.set(name, css);
    this.scheduleDraw();
  }

  /** @param {Point[]} points @param {string} caption */
  setPoints(points, caption) {
    this.points = points;
    this.caption.textContent = caption;
    this.resetView();
  }

  resetView() {
    this.zoom = 1;
    this.pan = [0, 0];
    this.draw();
  }

  scheduleDraw() {
    if (!this._raf) this._raf = requestAnimationFrame(() => { this._raf = 0; this.draw(); });
  }

  /** screen transform from data coordinates @returns {(p: Point) => [number, number]} */
  _transform() {
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    const xs = this.points.map((p) => p.x), ys = this.points.map((p) => p.y);
    const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
    const s = Math.min((w - 40) / (x1 - x0 || 1), (h - 40) / (y1 - y0 || 1)) * this.zoom;
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    return (p) => [w / 2 + (p.x - cx) * s + this.pan[0], h / 2 - (p.y - cy) * s + this.pan[1]];
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    if (!w || !h) return;
    c.width = Math.round(w * dpr);
    c.height = Math.round(h * dpr);
    const g = /** @type {CanvasRenderingContext2D} */ (c.getContext("2d"));
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    if (!this.points.length) return;
    const info = new Map(this.materials.map((m) => [m.name, m]));
    const tf = this._transform();
    const q = this.query.toLowerCase();
    let drawn = 0;
    for (const p of this.points) {
      const [x, y] = tf(p);
      const m = info.get(p.name);
      const match = !q || p.name.toLowerCase().includes(q);
      const r = p.name === this.hover ? 8 : 5;
      g.globalAlpha = match ? 1 : 0.15;
      g.fillStyle = this.colors.get(p.name) ?? "#777";
      g.beginPath();
      if (m?.saved) g.rect(x - r, y - r, 2 * r, 2 * r);
      else g.arc(x, y, r, 0, 2 * Math.PI);
      g.fill();
      g.lineWidth = m?.split === "test" ? 2.5 : 1;
      g.strokeStyle = m?.split === "test" ? "#ffb224" : "#fff5";
      g.stroke();
      if (match && q) {
        g.fillStyle = getComputedStyle(c).color;
        g.font = "11px system-ui, sans-serif";
        g.fillText(p.name, x + 8, y + 4);
      }
      drawn++;
    }
    g.globalAlpha = 1;
    c.dataset.points = String(drawn);
  }

  /** @param {number} sx @param {number} sy @returns {Point | null} */
  _pick(sx, sy) {
    const tf = this._transform();
    let best = null, bestD = 12;
    for (const p of this.points) {
      const [x, y] = tf(p);
      const d = Math.hypot(x - sx, y - sy);
      if (d < bestD) { best = p; bestD = d; }
    }
    return best;
  }

  /** @param {Point | null} p @param {number} sx @param {number} sy */
  _showTip(p, sx, sy) {
    this.hover = p?.name ?? null;
    this.scheduleDraw();
    if (!p) { this.tip.hidden = true; return; }
    const m = this.materials.find((x) => x.name === p.name);
    this.tip.hidden = false;
    this.tip.style.left = `${Math.min(sx + 14, this.canvas.clientWidth - 150)}px`;
    this.tip.style.top = `${Math.max(0, sy - 40)}px`;
    this.tip.replaceChildren();
    const img = document.createElement("img");
    img.alt = "";
    img.width = img.height = 96;
    img.src = renderUrl({ material: p.name, size: 96, lightTheta: 45, lightPhi: 0, exposure: 1 });
    img.onerror = () => img.remove();
    const label = document.createElement("div");
    label.textContent = `${p.name} · ${m?.database ?? ""}${m?.split ? " · " + m.split : ""}${p.approximate ? " · placed approx." : ""}`;
    this.tip.append(img, label);
  }

  _results() {
    const q = this.query.toLowerCase();
    const hits = q ? this.materials.filter((m) => m.name.toLowerCase().includes(q)).slice(0, 12) : [];
    this.results.replaceChildren(...hits.map((m) => {
      const li = document.createElement("li");
      const b = document.createElement("button");
      b.type = "button";
      b.textContent = m.name;
      b.addEventListener("click", () => this.opts.onOpen(m.name));
      li.append(b);
      return li;
    }));
  }

  _events() {
    const c = this.canvas;
    /** @type {[number, number] | null} */
    let drag = null, moved = false;
    c.addEventListener("pointerdown", (ev) => { drag = [ev.clientX, ev.clientY]; moved = false; c.setPointerCapture(ev.pointerId); });
    c.addEventListener("pointermove", (ev) => {
      const r = c.getBoundingClientRect();
      if (drag) {
        const dx = ev.clientX - drag[0], dy = ev.clientY - drag[1];
        if (Math.abs(dx) + Math.abs(dy) > 2) moved = true;
        this.pan = [this.pan[0] + dx, this.pan[1] + dy];
        drag = [ev.clientX, ev.clientY];
        this.scheduleDraw();
      } else {
        this._showTip(this._pick(ev.clientX - r.left, ev.clientY - r.top), ev.clientX - r.left, ev.clientY - r.top);
      }
    });
    c.addEventListener("pointerup", (ev) => {
      drag = null;
      if (moved) return;
      const r = c.getBoundingClientRect();
      const p = this._pick(ev.clientX - r.left, ev.clientY - r.top);
      if (p) this.opts.onOpen(p.name);
    });
    c.addEventListener("pointerleave", () => this._showTip(null, 0, 0));
    c.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const r = c.getBoundingClientRect();
      this._zoomAt(ev.deltaY < 0 ? 1.2 : 1 / 1.2, ev.clientX - r.left, ev.clientY - r.top);
    }, { passive: false });
    c.addEventListener("keydown", (ev) => {
      const k = ev.key;
      if (k === "+" || k === "=") this._zoomAt(1.2, c.clientWidth / 2, c.clientHeight / 2);
      else if (k === "-") this._zoomAt(1 / 1.2, c.clientWidth / 2, c.clientHeight / 2);
      else if (k.startsWith("Arrow")) {
        const d = 30;
        this.pan = [this.pan[0] + (k === "ArrowLeft" ? d : k === "ArrowRight" ? -d : 0), this.pan[1] + (k === "ArrowUp" ? d : k === "ArrowDown" ? -d : 0)];
        this.draw();
      } else if (k === "0") this.resetView();
      else return;
      ev.preventDefault();
    });
    this.search.addEventListener("input", () => { this.query = this.search.value.trim(); this._results(); this.draw(); });
    this.search.addEventListener("keydown", (ev) => {
      if (ev.key !== "Enter") return;
      const hit = this.materials.find((m) => m.name.toLowerCase().includes(this.query.toLowerCase()));
      if (hit) this.opts.onOpen(hit.name);
    });
    for (const r of this.root.querySelectorAll('input[name="map-method"]')) {
      r.addEventListener("change", (ev) => this.opts.onMethod(/** @type {any} */ (/** @type {HTMLInputElement} */ (ev.target).value)));
    }
    this.root.querySelector("#map-reset")?.addEventListener("click", () => this.resetView());
  }

  /** @param {number} f @param {number} sx @param {number} sy */
  _zoomAt(f, sx, sy) {
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    this.pan = [(this.pan[0] - (sx - w / 2)) * f + (sx - w / 2), (this.pan[1] - (sy - h / 2)) * f + (sy - h / 2)];
    this.zoom *= f;
    this.draw();
  }
}
