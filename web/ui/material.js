// @ts-check
/**
 * The material view: the live WebGL2 sphere (light by dragging or arrow keys, exposure,
 * directional / environment lighting, resolution, shader variant), the polar lobe and the
 * theta_h x theta_d slice, and "keep and take away": save to the library, downloads (weights,
 * the MERL table, GLSL) and a copyable GLSL snippet (the shared forward pass with this
 * material's weights baked in, also served by GET /api/materials/{name}/glsl).
 */
import * as api from "../api.js";
import { packUbo, blockCounts, toDocument } from "../gl/pack.js";
import { header, bakeWeights } from "../gl/shader_source.js";
import { SphereView } from "./sphere_view.js";
import { drawLobe, drawSlice } from "./lobe.js";
import { LatentExplorer } from "./latent.js";
import { showError, note, busy, message } from "./status.js";

/** @typedef {import("../gl/pack.js").Nbrdf} Nbrdf */

/** Exposure slider position (stops, -6..6) <-> multiplier. */
const stopsToExposure = (/** @type {number} */ s) => Math.pow(2, s);

/** After a latent slider's decode, the plots and downloads follow once the slider rests. */
const PLOTS_DELAY_MS = 250;

/** @param {string} id */
const $ = (id) => /** @type {any} */ (document.getElementById(id));

export class MaterialView {
  /** @param {string} mlp the shared GLSL source @param {{onChange: () => void, features: {importance: boolean, bundle: boolean, why: string}}} opts */
  constructor(mlp, opts) {
    this.mlp = mlp;
    this.opts = opts;
    this.name = "";
    /** @type {Nbrdf | null} */
    this.nb = null;
    this.sphere = new SphereView($("sphere"), mlp, {
      size: 256,
      interactive: true,
      onLight: (theta, phi) => this.setLight(theta, phi),
      onFrame: (ms, info) => { $("frame-ms").textContent = `${ms.toFixed(1)} ms/frame (${info})`; },
    });
    const renderer = this.sphere.renderer.gl;
    const soft = /swiftshader|llvmpipe|software/i.test(String(renderer.getParameter(renderer.RENDERER)) + (renderer.getExtension("WEBGL_debug_renderer_info") ? renderer.getParameter(renderer.getExtension("WEBGL_debug_renderer_info").UNMASKED_RENDERER_WEBGL) : ""));
    if (!soft) { $("resolution").value = "512"; this.sphere.setSize(512); }
    $("light-theta").addEventListener("input", () => this.setLight(+$("light-theta").value, +$("light-phi").value));
    $("light-phi").addEventListener("input", () => this.setLight(+$("light-theta").value, +$("light-phi").value));
    $("exposure").addEventListener("input", () => this._exposure());
    $("resolution").addEventListener("change", () => this.sphere.setSize(+$("resolution").value));
    $("variant").addEventListener("change", () => this.sphere.setVariant($("variant").value));
    for (const r of document.querySelectorAll('input[name="lighting"]')) {
      r.addEventListener("change", () => {
        this.sphere.setLighting(/** @type {any} */ (document.querySelector('input[name="lighting"]:checked')).value);
        this._sampling();
      });
    }
    $("env-is").addEventListener("change", () => this._sampling());
    $("lobe-theta").addEventListener("input", () => this._plots());
    $("lobe-log").addEventListener("change", () => this._plots());
    $("save-form").addEventListener("submit", (/** @type {Event} */ ev) => { ev.preventDefault(); this._save(); });
    $("copy-glsl").addEventListener("click", () => this._copyGlsl());
    this._exposure();
    /** the title shown for the material as opened (a generated one has no name) */
    this.title = "";
    /** @type {number[] | null} the latent the material was opened with (kept by Reset) */
    this.ownLatent = null;
    /** moved along the latent sliders: not the catalog material any more */
    this.modified = false;
    /** @type {ReturnType<typeof setTimeout> | undefined} */
    this.plotsTimer = undefined;
    this.explorer = new LatentExplorer(mlp, {
      sphere: this.sphere,
      features: { bundle: opts.features.bundle ?? true, why: opts.features.why ?? "" },
      onDecoded: (nb, latent) => this._explored(nb, latent),
      onReset: () => this._explored(null, null),
      onOpen: (c) => this.show(c.nbrdf, c.key, c.latent, { title: "Generated material", flags: c.flags }),
    });
  }

  /**
   * A latent slider's decode is shown (nb, latent), or the material itself again (null, null):
   * the lobe, slice, downloads and saving follow it, once the slider rests.
   * @param {Nbrdf | null} nb @param {number[] | null} latent
   */
  _explored(nb, latent) {
    const base = this.explorer.base.nb;
    if (!base) return;
    this.modified = Boolean(nb);
    this.nb = nb ?? base;
    this.latent = nb ? latent : this.ownLatent;
    clearTimeout(this.plotsTimer);
    this.plotsTimer = setTimeout(() => { this._plots(); this._downloads(); }, PLOTS_DELAY_MS);
  }

  /** @param {number} theta @param {number} phi */
  setLight(theta, phi) {
    $("light-theta").value = String(theta);
    $("light-phi").value = String(phi);
    $("light-theta-out").textContent = `${theta.toFixed(0)}°`;
    $("light-phi-out").textContent = `${phi.toFixed(0)}°`;
    this.sphere.setView({ lightTheta: theta, lightPhi: phi });
  }

  _exposure() {
    const e = stopsToExposure(+$("exposure").value);
    $("exposure-out").textContent = `×${e.toPrecision(3)}`;
    this.sphere.setView({ exposure: e });
  }

  /** Open a catalog material. @param {string} name */
  async open(name) {
    const section = $("material-view");
    $("material-title").dataset.name = name;
    $("material-title").textContent = name;
    try {
      const nb = await busy(section, api.weights(name));
      this.show(nb, name);
    } catch (e) {
      note($("material-note"), `cannot open ${name}: ${message(e)}`, "error");
      showError(e, `opening ${name}`);
    }
  }

  /**
   * Show given weights (a catalog material or an interpolated one).
   * @param {Nbrdf} nb @param {string} name @param {number[] | null} [latent] its latent, if decoded
   * @param {{title?: string, flags?: Record<string, unknown> | null}} [opts] the title shown
   *   (default: the name) and the flags of its decode (shown beside the sphere)
   */
  show(nb, name, latent = null, opts = {}) {
    this.nb = nb;
    /** @type {number[] | null} saved with the material (the server then has its sampling parameters) */
    this.latent = latent;
    this.ownLatent = latent;
    this.modified = false;
    clearTimeout(this.plotsTimer);
    this.name = name;
    this.title = opts.title ?? name;
    // the name the server knows it by (the LOD badge follows it); none for a made one
    $("material-title").dataset.name = name.includes("~") ? "" : name;
    $("material-title").textContent = this.title;
    note($("material-note"), "");
    this.sphere.setMaterial(nb, name);
    this.explorer.setBase(name, nb, latent, opts.flags ?? null);
    this._plots();
    this._downloads();
    $("save-name").value = `${name.replace(/[^A-Za-z0-9_.-]/g, "-").slice(0, 100)}-copy`;
    $("glsl-snippet").value = "";
    this._sampling();
    this.opts.onChange();
  }

  /** Environment sampling: the server's GGX mixture for catalog materials when asked, else cosine. */
  async _sampling() {
    const out = $("env-is-note");
    const env = this.sphere.lighting === "environment";
    const name = this.name;
    if (!env || !$("env-is").checked || !this.nb) {
      this.sphere.renderer.setSampling(null);
      note(out, env ? "cosine-weighted samples" : "");
      this.sphere.schedule();
      return;
    }
    try {
      if (!this.opts.features.importance) throw new Error("the server has no importance-sampling fits");
      if (name.includes("~")) throw new Error("sampling parameters are served for library materials only");
      const doc = await api.importance(name, "ggx");
      if (name !== this.name) return;
      const p = doc.parameters;
      this.sphere.renderer.setSampling({ alpha: p.alpha, weight: p.weight });
      note(out, `GGX visible normals, alpha ${(+p.alpha).toPrecision(3)}, weight ${(+p.weight).toFixed(2)}; cosine otherwise`);
    } catch (e) {
      this.sphere.renderer.setSampling(null);
      note(out, `cosine-weighted samples (${message(e)})`, "info");
    }
    this.sphere.schedule();
  }

  _plots() {
    if (!this.nb) return;
    const t = +$("lobe-theta").value;
    $("lobe-theta-out").textContent = `${t}°`;
    drawLobe($("lobe"), this.nb, t, $("lobe-log").checked);
    drawSlice($("slice"), this.nb);
  }

  _downloads() {
    const list = $("downloads");
    list.replaceChildren();
    /** @type {Array<[string, string]>} */
    const links = [
      [".nbrdf.json", api.weightsUrl(this.name, "json")],
      [".npy (Mitsuba, zip)", api.weightsUrl(this.name, "npy")],
      [".h5 (Keras)", api.weightsUrl(this.name, "h5")],
      [".nbrdf.bin", api.weightsUrl(this.name, "bin")],
      [".binary (MERL table, 35 MB)", api.weightsUrl(this.name, "binary")],
      ["GLSL (WebGL2, the snippet below)", api.glslUrl(this.name, "webgl2")],
      ["GLSL (desktop GL 3.3)", api.glslUrl(this.name, "gl330")],
      ["GGX sampling parameters", api.importanceUrl(this.name, "ggx") + "&download=true"],
      ["Phong sampling parameters", api.importanceUrl(this.name, "phong") + "&download=true"],
    ];
    const catalog = !this.name.includes("~") && !this.modified;
    if (!catalog && this.nb) {   // not on the server: the weights as a file made here
      const blob = new Blob([JSON.stringify(toDocument(this.nb))], { type: "application/json" });
      const a = document.createElement("a");
      a.textContent = ".nbrdf.json (made here)";
      a.href = URL.createObjectURL(blob);
      a.download = `${this.name.replace(/[^A-Za-z0-9_.-]/g, "-")}.nbrdf.json`;
      const li = document.createElement("li");
      li.append(a);
      list.append(li);
    }
    for (const [label, href] of links) {
      const li = document.createElement("li");
      const a = document.createElement("a");
      a.textContent = label;
      if (catalog && (this.opts.features.importance || !label.includes("sampling"))) { a.href = href; a.download = ""; } else { a.setAttribute("aria-disabled", "true"); a.title = catalog ? "the server has no importance-sampling fits" : "save it to the library first"; }
      li.append(a);
      list.append(li);
    }
  }

  async _save() {
    if (!this.nb) return;
    const name = $("save-name").value.trim();
    const out = $("save-note");
    try {
      const what = this.latent ? { latent: this.latent } : { weights: toDocument({ ...this.nb, name }) };
      await busy($("save-form"), api.save(name, what));
      note(out, `saved as ${name}: it is in the map and at /?material=${name}`, "ok");
      this.opts.onChange();
      document.dispatchEvent(new CustomEvent("library-changed"));
    } catch (e) {
      note(out, `not saved: ${message(e)}`, "error");
    }
  }

  /**
   * The shared forward pass with this material's weights baked in, ready to paste: the text of
   * GET /api/materials/{name}/glsl?target=webgl2 (server/render/glsl_export.py), byte for byte.
   */
  glslSnippet() {
    if (!this.nb) return "";
    const [nb1, nb2] = blockCounts(this.nb);
    const body = bakeWeights(this.mlp, packUbo(this.nb), { NBRDF_NB1: nb1, NBRDF_NB2: nb2 });
    return `// NBRDF "${this.name}" (nbrdf-explorer): vec3 nbrdf_fr(vec3 wi, vec3 wo, bool anisotropic); call it with anisotropic = ${this.nb.anisotropic ? "true" : "false"} for this material.\n`
      + "// Frame: local shading frame, normal n = +z, tangent +x, bitangent +y; wi points towards the light, wo towards the viewer, both unit vectors pointing away from the surface.\n"
      + "// Returns f_r in linear RGB per steradian, without the cosine (multiply by wi.z); 0 below the horizon (wi.z <= 0 or wo.z <= 0).\n"
      + '// Weights baked in as constants. WebGL2 prelude below; for desktop GL replace its first 3 lines by "#version 330".\n'
      + header(nb1, nb2) + body;
  }

  async _copyGlsl() {
    const text = this.glslSnippet();
    const area = $("glsl-snippet");
    area.value = text;
    area.hidden = false;
    try {
      await navigator.clipboard.writeText(text);
      note($("glsl-note"), `copied ${text.length} characters`, "ok");
    } catch {
      area.select();
      note($("glsl-note"), "select the text below and copy it (the clipboard is not available here)", "info");
    }
  }
}
