// @ts-check
/**
 * Live WebGL2 sphere: the fragment shader evaluates the NBRDF MLP per pixel with the shared
 * forward pass (`/glsl/nbrdf_mlp.glsl`, variants from `shader_source.js`) and shades with the
 * shared sphere frame, sky and GGX (`/glsl/sphere_frame.glsl`, `sky.glsl`, `ggx.glsl`:
 * `sphere_shaders.js`), all fetched once by `fetchMlpSource`.
 *
 * Image frame and light as `training/render.py` (and the server's `/api/render`): orthographic
 * unit sphere filling the square, camera on +z, pixel (row i, column j) at
 * x = (j + 0.5) / size * 2 - 1, y = 1 - (i + 0.5) / size * 2; per-pixel frame n, tangent
 * t = normalize(X - (X.n) n) (X = +x, +y near +-x), b = n x t; light
 * l = (sin th cos ph, sin th sin ph, cos th) of unit irradiance; radiance
 * L = f_r cos(theta_i) exposure, display clip(L, 0, 1)^(1/2.2), black outside the disc.
 * Environment mode: the procedural sky of `render.py` `environment_radiance`, samples
 * accumulated progressively in a float texture: cosine-weighted, or (`setSampling`) drawn from
 * the material's importance-sampling mixture (GGX visible normals with weight w, cosine with
 * 1 - w; the documented `nbrdf-importance-sampling/1` ggx model), L = mean f_r cos L_env / pdf.
 */
import { createContext, linkProgram, FULLSCREEN_VS, readImage, GLError } from "./context.js";
import { blockCounts, packUbo } from "./pack.js";
import { header, mlpVariant } from "./shader_source.js";
import { RESOLVE_FS, SHADING_FILES, directionalFs, envFs } from "./sphere_shaders.js";

/** @typedef {import("./pack.js").Nbrdf} Nbrdf */
/** @typedef {import("./sphere_shaders.js").Shading} Shading */
/** @typedef {"dir" | "env"} Pass  the directional-light image or the environment samples */
/** @typedef {"loop" | "unrolled" | "uniforms" | "baked"} Variant */
/**
 * @typedef {object} View
 * @property {number} lightTheta  degrees from +z towards +x
 * @property {number} lightPhi    degrees about z
 * @property {number} exposure    linear multiplier
 */

/** @param {WebGL2RenderingContext} gl */
export function rendererName(gl) {
  const ext = gl.getExtension("WEBGL_debug_renderer_info");
  return String(ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
}

/** @param {number} thetaDeg @param {number} phiDeg @returns {[number, number, number]} */
export function lightDirection(thetaDeg, phiDeg) {
  const th = (thetaDeg * Math.PI) / 180, ph = (phiDeg * Math.PI) / 180;
  return [Math.sin(th) * Math.cos(ph), Math.sin(th) * Math.sin(ph), Math.cos(th)];
}

/** Fetch a text file. @param {string} url @param {string} what @returns {Promise<string>} */
async function fetchText(url, what) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`GET ${url}: HTTP ${r.status} (${what})`);
  return r.text();
}

/** @type {Shading | null} the shared shading GLSL, once `fetchShading` has loaded it */
let shading = null;
/** @type {Promise<Shading> | null} */
let shadingLoad = null;

/**
 * Fetch the shared shading GLSL (sphere frame, sky, GGX) once; every SphereRenderer uses it.
 * @param {string} [base] the folder the server serves `training/glsl/` at
 * @returns {Promise<Shading>}
 */
export function fetchShading(base = "/glsl/") {
  if (shading) return Promise.resolve(shading);
  const files = Object.entries(SHADING_FILES);
  shadingLoad ??= Promise.all(files.map(([, f]) => fetchText(base + f, "the shared shading GLSL")))
    .then((texts) => (shading = /** @type {Shading} */ (Object.fromEntries(files.map(([k], i) => [k, texts[i]])))))
    .finally(() => { shadingLoad = null; });
  return shadingLoad;
}

/**
 * Fetch the shared GLSL forward pass (returned) and, once, the shared shading GLSL the
 * renderer's programs need (`fetchShading`).
 * @param {string} [url]
 */
export async function fetchMlpSource(url = "/glsl/nbrdf_mlp.glsl") {
  const [mlp] = await Promise.all([fetchText(url, "the shared GLSL forward pass"), fetchShading()]);
  return mlp;
}

/**
 * Renders the sphere. `variant` "auto" (the default) draws with the texture variant right after
 * the weights change (no recompile: a new image within one frame) and with the baked variant
 * (weights compiled in as constants, several times faster per frame) once `bake()` has run for
 * the current weights; the app calls `bake()` when the weights have been still for a moment.
 */
export class SphereRenderer {
  /**
   * @param {HTMLCanvasElement | OffscreenCanvas} canvas  drawing buffer size = image size
   * @param {string} mlpSource  the text of nbrdf_mlp.glsl
   * @param {{variant?: Variant | "auto", gl?: WebGL2RenderingContext, shading?: Shading}} [opts]
   *   `shading`: the shared shading GLSL, by default the one `fetchMlpSource` loaded
   */
  constructor(canvas, mlpSource, opts = {}) {
    const sh = opts.shading ?? shading;
    if (!sh) throw new GLError("the shared shading GLSL is not loaded: await fetchMlpSource() or fetchShading() first");
    this.canvas = canvas;
    this.gl = opts.gl ?? createContext(canvas);
    this.mlp = mlpSource;
    /** @type {Record<Pass, string>} the fragment bodies after the forward pass */
    this.bodies = { dir: directionalFs(sh), env: envFs(sh) };
    /** @type {Variant | "auto"} */
    this.variant = opts.variant ?? "auto";
    /** @type {Nbrdf | null} */
    this.material = null;
    /** bumped on every setMaterial: keys the baked programs */
    this.generation = 0;
    /** @type {Float32Array} */
    this.packed = new Float32Array(0);
    this.ubo = this.gl.createBuffer();
    this.wtex = this.gl.createTexture();
    /** @type {Map<string, WebGLProgram>} */
    this.programs = new Map();
    /** @type {{dir: WebGLProgram | null, env: WebGLProgram | null, generation: number}} */
    this.baked = { dir: null, env: null, generation: -1 };
    this.envFrame = 0;
    /** offset of the environment's random sequence (independent estimates for tests) */
    this.envSeed = 0;
    /** @type {{tex: WebGLTexture, fbo: WebGLFramebuffer, size: number} | null} */
    this.acc = null;
    this.resolve = linkProgram(this.gl, FULLSCREEN_VS, RESOLVE_FS);
    this.vao = this.gl.createVertexArray();
    /** the variant of the last draw */
    this.lastVariant = "";
    /** @type {{fbo: WebGLFramebuffer, size: number} | null} */
    this.preview = null;
    /** @type {{alpha: number, weight: number} | null} importance sampling of the environment */
    this.sampling = null;
  }

  get size() {
    return this.canvas.width;
  }

  /** @param {Pass} pass @param {Variant} variant */
  _compile(pass, variant) {
    const nb = blockCounts(/** @type {Nbrdf} */ (this.material));
    const defines = { NBRDF_NB1: nb[0], NBRDF_NB2: nb[1] };
    const fs = header(nb[0], nb[1]) + mlpVariant(this.mlp, variant, defines, variant === "baked" ? this.packed : undefined) + this.bodies[pass];
    const gl = this.gl;
    const prog = linkProgram(gl, FULLSCREEN_VS, fs);
    const block = gl.getUniformBlockIndex(prog, "NBRDFWeights");
    if (block !== gl.INVALID_INDEX) gl.uniformBlockBinding(prog, block, 0);
    return prog;
  }

  /** @param {Pass} pass @param {Variant} variant */
  _shared(pass, variant) {
    const nb = blockCounts(/** @type {Nbrdf} */ (this.material));
    const key = `${pass}:${variant}:${nb}`;
    let prog = this.programs.get(key);
    if (!prog) {
      prog = this._compile(pass, variant);
      this.programs.set(key, prog);
    }
    return prog;
  }

  /** Is the baked program for the current weights ready? */
  get isBaked() {
    return this.baked.generation === this.generation && this.baked.dir !== null;
  }

  /** Compile the baked variant for the current weights (directional; environment lazily). */
  bake() {
    if (!this.material || this.isBaked) return;
    this._dropBaked();
    this.baked = { dir: this._compile("dir", "baked"), env: null, generation: this.generation };
  }

  _dropBaked() {
    if (this.baked.dir) this.gl.deleteProgram(this.baked.dir);
    if (this.baked.env) this.gl.deleteProgram(this.baked.env);
    this.baked = { dir: null, env: null, generation: -1 };
  }

  /** Use these weights from the next draw on. @param {Nbrdf} nb */
  setMaterial(nb) {
    blockCounts(nb);
    this.material = nb;
    this.generation++;
    this.packed = packUbo(nb);
    const gl = this.gl;
    gl.bindBuffer(gl.UNIFORM_BUFFER, this.ubo);
    gl.bufferData(gl.UNIFORM_BUFFER, this.packed, gl.DYNAMIC_DRAW);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, this.wtex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, this.packed.length / 4, 1, 0, gl.RGBA, gl.FLOAT, this.packed);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    this.resetEnvironment();
  }

  /** @param {Variant | "auto"} variant */
  setVariant(variant) {
    this.variant = variant;
    this.resetEnvironment();
  }

  /** @param {Pass} pass */
  _program(pass) {
    /** @type {Variant} */
    let variant;
    if (this.variant !== "auto") variant = this.variant;
    else variant = this.isBaked ? "baked" : "texture";
    this.lastVariant = variant;
    if (variant !== "baked") return this._shared(pass, variant);
    if (this.baked.generation !== this.generation) this._dropBaked();
    if (pass === "dir") {
      if (!this.baked.dir) this.baked = { ...this.baked, dir: this._compile(pass, "baked"), generation: this.generation };
      return /** @type {WebGLProgram} */ (this.baked.dir);
    }
    if (!this.baked.env) this.baked = { ...this.baked, env: this._compile(pass, "baked"), generation: this.generation };
    return /** @type {WebGLProgram} */ (this.baked.env);
  }

  _begin(/** @type {Pass} */ pass) {
    if (!this.material) throw new GLError("no material loaded");
    const gl = this.gl;
    const prog = this._program(pass);
    gl.useProgram(prog);
    gl.bindBufferBase(gl.UNIFORM_BUFFER, 0, this.ubo);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, this.wtex);
    gl.uniform1i(gl.getUniformLocation(prog, "nbrdf_weights"), 1);
    gl.bindVertexArray(this.vao);
    gl.uniform1f(gl.getUniformLocation(prog, "u_size"), this.size);
    gl.uniform1i(gl.getUniformLocation(prog, "u_aniso"), this.material.anisotropic ? 1 : 0);
    return prog;
  }

  /**
   * Draw the directional-light image into the canvas; `scale` < 1 renders that fraction of the
   * resolution into an offscreen target and stretches it over the canvas (a quick preview).
   * @param {View} view @param {number} [scale]
   */
  drawDirectional(view, scale = 1) {
    const gl = this.gl;
    const prog = this._begin("dir");
    const size = scale < 1 ? Math.max(16, Math.round(this.size * scale)) : this.size;
    gl.uniform1f(gl.getUniformLocation(prog, "u_size"), size);
    gl.uniform3fv(gl.getUniformLocation(prog, "u_light"), lightDirection(view.lightTheta, view.lightPhi));
    gl.uniform1f(gl.getUniformLocation(prog, "u_exposure"), view.exposure);
    gl.bindFramebuffer(gl.FRAMEBUFFER, size < this.size ? this._previewTarget(size) : null);
    gl.viewport(0, 0, size, size);
    gl.disable(gl.BLEND);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    if (size < this.size) {
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this._previewTarget(size));
      gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
      gl.blitFramebuffer(0, 0, size, size, 0, 0, this.size, this.size, gl.COLOR_BUFFER_BIT, gl.LINEAR);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    }
  }

  /** An RGBA8 framebuffer of `size` pixels for previews. @param {number} size */
  _previewTarget(size) {
    const gl = this.gl;
    if (this.preview?.size === size) return this.preview.fbo;
    const tex = gl.createTexture();
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, size, size);
    const fbo = /** @type {WebGLFramebuffer} */ (gl.createFramebuffer());
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    this.preview = { fbo, size };
    return fbo;
  }

  resetEnvironment() {
    this.envFrame = 0;
  }

  /** GGX mixture parameters for the environment samples, or null for cosine sampling. @param {{alpha: number, weight: number} | null} p */
  setSampling(p) {
    if (p && !(p.alpha > 0 && p.weight >= 0 && p.weight < 1)) throw new GLError(`bad sampling parameters ${JSON.stringify(p)}`);
    this.sampling = p;
    this.resetEnvironment();
  }

  _accumulator() {
    const gl = this.gl;
    if (this.acc && this.acc.size === this.size) return this.acc;
    if (!gl.getExtension("EXT_color_buffer_float") || !gl.getExtension("EXT_float_blend")) {
      throw new GLError("environment lighting needs float render targets with blending (EXT_color_buffer_float, EXT_float_blend)");
    }
    const tex = /** @type {WebGLTexture} */ (gl.createTexture());
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, this.size, this.size);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    const fbo = /** @type {WebGLFramebuffer} */ (gl.createFramebuffer());
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    this.acc = { tex, fbo, size: this.size };
    this.envFrame = 0;
    return this.acc;
  }

  /**
   * Add `samples` environment samples per pixel and show the running mean.
   * @param {number} exposure @param {number} [samples] @returns {number} samples per pixel so far
   */
  stepEnvironment(exposure, samples = 4) {
    const gl = this.gl;
    const acc = this._accumulator();
    const prog = this._begin("env");
    gl.bindFramebuffer(gl.FRAMEBUFFER, acc.fbo);
    gl.viewport(0, 0, this.size, this.size);
    if (this.envFrame === 0) {
      gl.clearColor(0, 0, 0, 0);
      gl.clear(gl.COLOR_BUFFER_BIT);
    }
    gl.uniform1i(gl.getUniformLocation(prog, "u_frame"), this.envFrame + this.envSeed);
    gl.uniform1i(gl.getUniformLocation(prog, "u_samples"), samples);
    gl.uniform1f(gl.getUniformLocation(prog, "u_is_weight"), this.sampling?.weight ?? 0);
    gl.uniform1f(gl.getUniformLocation(prog, "u_is_alpha"), this.sampling?.alpha ?? 0.5);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.ONE, gl.ONE);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.disable(gl.BLEND);
    this.envFrame++;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.useProgram(this.resolve);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, acc.tex);
    gl.uniform1i(gl.getUniformLocation(this.resolve, "u_acc"), 0);
    gl.uniform1f(gl.getUniformLocation(this.resolve, "u_exposure"), exposure);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    return this.envFrame * samples;
  }

  /** The canvas as RGBA8, rows top to bottom; waits for the GPU. */
  readPixels() {
    this.gl.bindFramebuffer(this.gl.FRAMEBUFFER, null);
    return readImage(this.gl, this.size, this.size);
  }

  /** Block until the last draw is done (a 1-pixel read back), for timing. */
  finish() {
    const px = new Uint8Array(4);
    this.gl.bindFramebuffer(this.gl.FRAMEBUFFER, null);
    this.gl.readPixels(0, 0, 1, 1, this.gl.RGBA, this.gl.UNSIGNED_BYTE, px);
  }
}
