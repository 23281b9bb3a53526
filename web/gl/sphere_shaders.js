// @ts-check
/**
 * GLSL of the browser's sphere (appended to the shared forward pass by `sphere.js`): the image
 * frame of `training/render.py`, the directional-light image, the progressive environment
 * (procedural sky of `render.py` `environment_radiance`; cosine or importance sampling from the
 * documented `nbrdf-importance-sampling/1` GGX mixture) and the resolve pass of the accumulator.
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

export const DIRECTIONAL_FS = `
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

export const ENV_FS = `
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
