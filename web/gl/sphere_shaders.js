// @ts-check
/**
 * GLSL of the browser's sphere (appended to the shared forward pass by `sphere.js`): the image
 * frame of `training/render.py`, the directional-light image, the progressive environment
 * (procedural sky of `render.py` `environment_radiance`; cosine or importance sampling from the
 * documented `nbrdf-importance-sampling/1` GGX mixture) and the resolve pass of the accumulator.
 *
 * The shading functions are the shared files of `training/glsl/` (served at `/glsl/<name>`, the
 * server's too; nothing here re-implements them): `sphere_frame.glsl` (`sphere_frame`,
 * `to_local`), `sky.glsl` (`environment`) and `ggx.glsl` (`PI`, `ggx_d`, `ggx_sample_vndf`,
 * `ggx_vndf_pdf`). `directionalFs` and `envFs` build the two programs' bodies from their text.
 */

/** @typedef {{frame: string, sky: string, ggx: string}} Shading  texts of the shared files */

/** the shared shading files by role (`training.glsl.SHARED`) */
export const SHADING_FILES = /** @type {const} */ ({ frame: "sphere_frame.glsl", sky: "sky.glsl", ggx: "ggx.glsl" });

/** @param {Shading} shading @returns {string} */
export function directionalFs(shading) {
  return `
${shading.frame}
uniform float u_size;
uniform vec3 u_light;
uniform float u_exposure;
uniform bool u_aniso;
out vec4 color;
void main() {
    vec3 n, t, b;
    if (!sphere_frame(u_size, n, t, b)) { color = vec4(0.0, 0.0, 0.0, 1.0); return; }
    vec3 wi = to_local(u_light, n, t, b);
    vec3 wo = to_local(vec3(0.0, 0.0, 1.0), n, t, b);
    vec3 L = nbrdf_fr(wi, wo, u_aniso) * max(wi.z, 0.0) * u_exposure;
    color = vec4(pow(clamp(L, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
`;
}

/** @param {Shading} shading @returns {string} */
export function envFs(shading) {
  return `
${shading.frame}
${shading.sky}
${shading.ggx}
uniform float u_size;
uniform bool u_aniso;
uniform int u_frame;
uniform int u_samples;
uniform float u_is_weight;   // 0: cosine sampling only; else the GGX lobe's share of the mixture
uniform float u_is_alpha;
out vec4 color;
uint hash(uint x) { x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16; return x; }
float rand(uint seed, uint k) { return float(hash(seed ^ hash(k)) >> 8) / 16777216.0; }
// the documented mixture pdf (nbrdf-importance-sampling/1, model ggx), solid angle
float mixture_pdf(vec3 wi, vec3 wo) {
    float cosine = max(wi.z, 0.0) / PI;
    if (u_is_weight <= 0.0) return cosine;
    return u_is_weight * ggx_vndf_pdf(wi, wo, u_is_alpha) + (1.0 - u_is_weight) * cosine;
}
void main() {
    vec3 n, t, b;
    if (!sphere_frame(u_size, n, t, b)) { color = vec4(0.0); return; }
    vec3 wo = to_local(vec3(0.0, 0.0, 1.0), n, t, b);
    uint seed = hash(uint(gl_FragCoord.x) + 4096u * uint(gl_FragCoord.y));
    vec3 sum = vec3(0.0);
    for (int s = 0; s < u_samples; s++) {
        uint k = 3u * uint(u_frame * u_samples + s);
        float u0 = rand(seed, k), u1 = rand(seed, k + 1u), u2 = rand(seed, k + 2u);
        vec3 wi;
        if (u0 < u_is_weight) {
            vec3 h = ggx_sample_vndf(wo, u_is_alpha, u1, u2);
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
}

export const RESOLVE_FS = `#version 300 es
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
