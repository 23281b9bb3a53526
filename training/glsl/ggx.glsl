// GGX (Trowbridge-Reitz) microfacets: the one GLSL source used by the server's analytic sphere
// (server/render/shaders.py) and the browser's importance sampling (web/gl/sphere_shaders.js);
// no #version line, no uniforms. Defines PI. Local frame n = +z (training/conventions.py), wi
// towards the light, wo towards the viewer, f_r linear RGB WITHOUT the cosine; isotropic
// roughness alpha (a2 = alpha^2).

const float PI = 3.14159265358979;

// the normal distribution D(h) of a unit half vector with h.z = cos_h; 0 below the surface
float ggx_d(float cos_h, float a2) {
    float t = cos_h * cos_h * (a2 - 1.0) + 1.0;
    return cos_h > 0.0 ? a2 / (PI * t * t) : 0.0;
}

// training.analytic.ggx_fr: kd / pi + D G2 / (4 cos_i cos_o) F, height-correlated Smith G2,
// Schlick F with F0 = ks; 0 unless both directions are above the surface
vec3 ggx_fr(vec3 wi, vec3 wo, float alpha, vec3 kd, vec3 ks) {
    if (wi.z <= 0.0 || wo.z <= 0.0) return vec3(0.0);
    vec3 s = wi + wo;
    vec3 h = length(s) > 1e-7 ? normalize(s) : vec3(0.0, 0.0, 1.0);
    float ci = clamp(wi.z, 1e-12, 1.0), co = clamp(wo.z, 1e-12, 1.0), a2 = alpha * alpha;
    float vis = 0.5 / (co * sqrt(ci * ci * (1.0 - a2) + a2) + ci * sqrt(co * co * (1.0 - a2) + a2));
    float d = ggx_d(h.z, a2);
    vec3 f = ks + (1.0 - ks) * pow(1.0 - clamp(dot(wi, h), 0.0, 1.0), 5.0);
    return kd / PI + d * vis * f;
}

// a half vector drawn from the distribution of normals visible from wo (Heitz 2018), for the
// uniform numbers u1, u2 in [0, 1)
vec3 ggx_sample_vndf(vec3 wo, float alpha, float u1, float u2) {
    vec3 vh = normalize(vec3(alpha * wo.x, alpha * wo.y, wo.z));
    float l2 = dot(vh.xy, vh.xy);
    vec3 t1 = l2 > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(l2) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u1), ph = 2.0 * PI * u2;
    float p1 = r * cos(ph), p2 = r * sin(ph);
    float sh = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - sh) * sqrt(max(1.0 - p1 * p1, 0.0)) + sh * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(alpha * nh.x, alpha * nh.y, max(nh.z, 1e-6)));
}

// solid-angle pdf of wi = 2 (wo.h) h - wo with h from ggx_sample_vndf(wo, alpha, ...):
// D(h) G1(wo) / (4 wo.z) = D / (2 (wo.z + sqrt(a2 + (1 - a2) wo.z^2)))
float ggx_vndf_pdf(vec3 wi, vec3 wo, float alpha) {
    vec3 h = normalize(wi + wo);
    float a2 = alpha * alpha;
    return ggx_d(h.z, a2) / (2.0 * (wo.z + sqrt(a2 + (1.0 - a2) * wo.z * wo.z)));
}
