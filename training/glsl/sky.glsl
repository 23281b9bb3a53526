// The procedural environment (the "sky"): the one GLSL source of training/render.py
// environment_radiance (torch reference), used by the browser's environment lighting
// (web/gl/sphere_shaders.js); no #version line, no uniforms.
// World frame of the sphere image (camera on +z, +y up in the image): a sky brightening towards
// +z above the plane y = 0, a dark ground below it, and a sun of radiance (12, 11, 9) cos^64
// about the direction normalize(0.5, 0.6, 0.62).

// linear RGB radiance arriving from the unit world direction w
vec3 environment(vec3 w) {
    vec3 sky = max(vec3(0.25 + 0.15 * w.z, 0.35 + 0.2 * w.z, 0.55 + 0.35 * w.z), 0.0);
    vec3 base = w.y >= 0.0 ? sky : vec3(0.12, 0.10, 0.08);
    float c = max(dot(w, normalize(vec3(0.5, 0.6, 0.62))), 0.0);
    return base + pow(c, 64.0) * vec3(12.0, 11.0, 9.0);
}
