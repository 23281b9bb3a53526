// NBRDF forward pass: the one GLSL source used by the server (moderngl, prepend "#version 330")
// and the browser (WebGL2, prepend "#version 300 es" and "precision highp float;").
// No #version line here. Conventions: training/conventions.py (local frame n = +z, wi towards
// the light, wo towards the viewer, f_r linear RGB WITHOUT the cosine).
//
// Weights: the std140 uniform block NBRDFWeights, packed from the documented flat order by
// training/glsl.py (pack_ubo) and web/gl/pack.js. Widths are padded with zeros to multiples of 4:
// NBRDF_NB1 / NBRDF_NB2 = ceil(hidden / 4) vec4 blocks, the input 6 -> 8 (two vec4 blocks).
//   W1[o * 2 + i]         mat4, output block o, input block i:  column c, row r = W1[4o + r][4i + c]
//   W2[o * NB1 + i], W3[i] likewise; B1[o], B2[o], B3 the biases in vec4 blocks.
// Define NBRDF_NB1 / NBRDF_NB2 before including this file for other widths (default 21, 21).
#ifndef NBRDF_NB1
#define NBRDF_NB1 6
#endif
#ifndef NBRDF_NB2
#define NBRDF_NB2 6
#endif

layout(std140) uniform NBRDFWeights {
    mat4 W1[NBRDF_NB1 * 2];
    vec4 B1[NBRDF_NB1];
    mat4 W2[NBRDF_NB2 * NBRDF_NB1];
    vec4 B2[NBRDF_NB2];
    mat4 W3[NBRDF_NB2];
    vec4 B3;
};

// (wi, wo) local frame -> network input (h, d); isotropic: phi_h = 0 in h.
// Degenerate cases as in conventions.py: wi = -wo gives h = n; sin(theta_h) <= 1e-6 gives phi_h = 0.
void nbrdf_input(vec3 wi, vec3 wo, bool anisotropic, out vec3 h_in, out vec3 d) {
    vec3 s = wi + wo;
    float len_s = length(s);
    vec3 h = len_s > 1e-7 ? s / len_s : vec3(0.0, 0.0, 1.0);
    float sin_h = length(h.xy);
    float cos_h = clamp(h.z, -1.0, 1.0);
    float cp = 1.0, sp = 0.0;
    if (sin_h > 1e-6) { cp = h.x / sin_h; sp = h.y / sin_h; }
    vec3 r = vec3(cp * wi.x + sp * wi.y, -sp * wi.x + cp * wi.y, wi.z);     // R_z(-phi_h) wi
    d = vec3(cos_h * r.x - sin_h * r.z, r.y, sin_h * r.x + cos_h * r.z);  // R_y(-theta_h) r
    h_in = anisotropic ? h : vec3(sin_h, 0.0, cos_h);
}

// Raw network output (before max(exp(x) - 1, 0)).
vec3 nbrdf_raw(vec3 h, vec3 d) {
    vec4 x0 = vec4(h, d.x);
    vec4 x1 = vec4(d.yz, 0.0, 0.0);
    vec4 a1[NBRDF_NB1];
    for (int o = 0; o < NBRDF_NB1; o++) {
        a1[o] = max(W1[2 * o] * x0 + W1[2 * o + 1] * x1 + B1[o], 0.0);
    }
    vec4 a2[NBRDF_NB2];
    for (int o = 0; o < NBRDF_NB2; o++) {
        vec4 acc = B2[o];
        for (int i = 0; i < NBRDF_NB1; i++) acc += W2[o * NBRDF_NB1 + i] * a1[i];
        a2[o] = max(acc, 0.0);
    }
    vec4 y = B3;
    for (int i = 0; i < NBRDF_NB2; i++) y += W3[i] * a2[i];
    return y.xyz;
}

// f_r (linear RGB, no cosine) for local directions; 0 below the horizon.
vec3 nbrdf_fr(vec3 wi, vec3 wo, bool anisotropic) {
    if (wi.z <= 0.0 || wo.z <= 0.0) return vec3(0.0);
    vec3 h, d;
    nbrdf_input(wi, wo, anisotropic, h, d);
    return max(exp(nbrdf_raw(h, d)) - 1.0, 0.0);
}
