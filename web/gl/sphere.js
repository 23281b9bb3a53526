// @ts-check
/**
 * Live WebGL2 sphere: the fragment shader evaluates the NBRDF MLP per pixel with the shared
 * forward pass (`/glsl/nbrdf_mlp.glsl`, variants from `shader_source.js`).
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

/** @typedef {import("./pack.js").Nbrdf} Nbrdf */
/** @typedef {"loop" | "unrolled" | "uniforms" | "baked"} Variant */
/**
 * @typedef {object} View
 * @property {number} lightTheta  degrees from +z towards +x
 * @property {number} lightPhi    degrees about z
 * @property {number} exposure    linear multiplier
 */

const FRAME = `
uniform float u_size;
// per-pixel shading frame (training/render.py sphere_geometry); false outside the disc
bool sphere_frame(out vec3 n, out vec3 t, out vec3 b) {
    vec2 p = gl_FragCoord.xy / u_size * 2.0 - 1.0;   // gl_FragCoord.y grows upwards: y = 1 - (i + 0.5) / size * 2
    float r2 = dot(p, p);
    if (r2 >= 1.0) return false;
    n = vec3(p, sqrt(1.0 - r2));
    vec3 X = abs(n.x) > 1.0 - 1e-6 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    t = normalize(X - dot(X, n) * n);
    b = cross(n, t);
    return true;
}
vec3 to_local(vec3 w, vec3 n, vec3 t, vec3 b) { return vec3(dot(w, t), dot(w, b), dot(w, n)); }
`;

const DIRECTIONAL_FS = `
${FRAME}
uniform vec3 u_light;
uniform float u_exposure;
uniform bool u_aniso;
out vec4 color;
void main() {
    vec3 n, t, b;
    if (!sphere_frame(n, t, b)) { color = vec4(0.0, 0.0, 0.0, 1.0); return; }
    vec3 wi = to_local(u_light, n, t, b);
    vec3 wo = to_local(vec3(0.0, 0.0, 1.0), n, t, b);
    vec3 L = nbrdf_fr(wi, wo, u_aniso) * max(wi.z, 0.0) * u_exposure;
    color = vec4(pow(clamp(L, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
`;

const ENV_FS = `
${FRAME}
uniform bool u_aniso;
uniform int u_frame;
uniform int u_samples;
uniform float u_is_weight;   // 0: cosine sampling only; else the GGX lobe's share of the mixture
uniform float u_is_alpha;
out vec4 color;
const float PI = 3.14159265359;
vec3 environment(vec3 w) {   // training/render.py environment_radiance
    vec3 sky = max(vec3(0.25 + 0.15 * w.z, 0.35 + 0.2 * w.z, 0.55 + 0.35 * w.z), 0.0);
    vec3 base = w.y >= 0.0 ? sky : vec3(0.12, 0.10, 0.08);
    float c = max(dot(w, normalize(vec3(0.5, 0.6, 0.62))), 0.0);
    return base + pow(c, 64.0) * vec3(12.0, 11.0, 9.0);
}
uint hash(uint x) { x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16; return x; }
float rand(uint seed, uint k) { return float(hash(seed ^ hash(k)) >> 8) / 16777216.0; }
// GGX visible normals (Heitz 2018), isotropic alpha, wo in the local frame
vec3 sample_vndf(vec3 wo, float a, float u1, float u2) {
    vec3 vh = normalize(vec3(a * wo.x, a * wo.y, wo.z));
    float l2 = dot(vh.xy, vh.xy);
    vec3 t1 = l2 > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(l2) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u1), ph = 2.0 * PI * u2;
    float p1 = r * cos(ph), p2 = r * sin(ph);
    float sh = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - sh) * sqrt(max(1.0 - p1 * p1, 0.0)) + sh * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(a * nh.x, a * nh.y, max(nh.z, 1e-6)));
}
// the documented mixture pdf (nbrdf-importance-sampling/1, model ggx), solid angle
float mixture_pdf(vec3 wi, vec3 wo) {
    float cosine = max(wi.z, 0.0) / PI;
    if (u_is_weight <= 0.0) return cosine;
    vec3 h = normalize(wi + wo);
    float a2 = u_is_alpha * u_is_alpha;
    float t = h.z * h.z * (a2 - 1.0) + 1.0;
    float D = h.z > 0.0 ? a2 / (PI * t * t) : 0.0;
    float ggx = D / (2.0 * (wo.z + sqrt(a2 + (1.0 - a2) * wo.z * wo.z)));
    return u_is_weight * ggx + (1.0 - u_is_weight) * cosine;
}
void main() {
    vec3 n, t, b;
    if (!sphere_frame(n, t, b)) { color = vec4(0.0); return; }
    vec3 wo = to_local(vec3(0.0, 0.0, 1.0), n, t, b);
    uint seed = hash(uint(gl_FragCoord.x) + 4096u * uint(gl_FragCoord.y));
    vec3 sum = vec3(0.0);
    for (int s = 0; s < u_samples; s++) {
        uint k = 3u * uint(u_frame * u_samples + s);
        float u0 = rand(seed, k), u1 = rand(seed, k + 1u), u2 = rand(seed, k + 2u);
        vec3 wi;
        if (u0 < u_is_weight) {
            vec3 h = sample_vndf(wo, u_is_alpha, u1, u2);
            wi = 2.0 * dot(wo, h) * h - wo;
        } else {
            float r = sqrt(u1), ph = 2.0 * PI * u2;
            wi = vec3(r * cos(ph), r * sin(ph), sqrt(max(1.0 - u1, 0.0)));   // cosine-weighted about n
        }
        if (wi.z <= 0.0) continue;   // a sample below the horizon contributes 0
        float pdf = mixture_pdf(wi, wo);
        if (pdf <= 0.0) continue;
        vec3 w = wi.x * t + wi.y * b + wi.z * n;
        sum += nbrdf_fr(wi, wo, u_aniso) * environment(w) * (wi.z / pdf);
    }
    color = vec4(sum, float(u_samples));   // radiance sum, sample count
}
`;

const RESOLVE_FS = `#version 300 es
precision highp float;
uniform sampler2D u_acc;
uniform float u_exposure;
out vec4 color;
void main() {
    vec4 a = texelFetch(u_acc, ivec2(gl_FragCoord.xy), 0);
    vec3 L = a.w > 0.0 ? a.rgb / a.w * u_exposure : vec3(0.0);
    color = vec4(pow(clamp(L, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
`;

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

/** Fetch the shared GLSL forward pass. @param {string} [url] */
export async function fetchMlpSource(url = "/glsl/nbrdf_mlp.glsl") {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`GET ${url}: HTTP ${r.status} (the shared GLSL forward pass)`);
  return r.text();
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
   * @param {{variant?: Variant | "auto", gl?: WebGL2RenderingContext}} [opts]
   */
  constructor(canvas, mlpSource, opts = {}) {
    this.canvas = canvas;
    this.gl = opts.gl ?? createContext(canvas);
    this.mlp = mlpSource;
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

  /** @param {string} body @param {Variant} variant */
  _compile(body, variant) {
    const nb = blockCounts(/** @type {Nbrdf} */ (this.material));
    const defines = { NBRDF_NB1: nb[0], NBRDF_NB2: nb[1] };
    const fs = header(nb[0], nb[1]) + mlpVariant(this.mlp, variant, defines, variant === "baked" ? this.packed : undefined) + body;
    const gl = this.gl;
    const prog = linkProgram(gl, FULLSCREEN_VS, fs);
    const block = gl.getUniformBlockIndex(prog, "NBRDFWeights");
    if (block !== gl.INVALID_INDEX) gl.uniformBlockBinding(prog, block, 0);
    return prog;
  }

  /** @param {string} body @param {Variant} variant */
  _shared(body, variant) {
    const nb = blockCounts(/** @type {Nbrdf} */ (this.material));
    const key = `${body === DIRECTIONAL_FS ? "dir" : "env"}:${variant}:${nb}`;
    let prog = this.programs.get(key);
    if (!prog) {
      prog = this._compile(body, variant);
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
    this.baked = { dir: this._compile(DIRECTIONAL_FS, "baked"), env: null, generation: this.generation };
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

  /** @param {string} body */
  _program(body) {
    /** @type {Variant} */
    let variant;
    if (this.variant !== "auto") variant = this.variant;
    else variant = this.isBaked ? "baked" : "texture";
    this.lastVariant = variant;
    if (variant !== "baked") return this._shared(body, variant);
    if (this.baked.generation !== this.generation) this._dropBaked();
    if (body === DIRECTIONAL_FS) {
      if (!this.baked.dir) this.baked = { ...this.baked, dir: this._compile(body, "baked"), generation: this.generation };
      return /** @type {WebGLProgram} */ (this.baked.dir);
    }
    if (!this.baked.env) this.baked = { ...this.baked, env: this._compile(body, "baked"), generation: this.generation };
    return /** @type {WebGLProgram} */ (this.baked.env);
  }

  _begin(/** @type {string} */ body) {
    if (!this.material) throw new GLError("no material loaded");
    const gl = this.gl;
    const prog = this._program(body);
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
    const prog = this._begin(DIRECTIONAL_FS);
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
    const prog = this._begin(ENV_FS);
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
