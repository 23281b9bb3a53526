// The sphere image's per-pixel shading frame: the one GLSL source used by the server
// (server/render/shaders.py) and the browser (web/gl/sphere_shaders.js); no #version line, no
// uniforms. The same frame as training/render.py sphere_geometry (torch reference).
//
// Image frame: an orthographic unit sphere filling the size x size square, camera on +z. Pixel
// (row i, column j) sits at x = (j + 0.5) / size * 2 - 1, y = 1 - (i + 0.5) / size * 2; in GL,
// gl_FragCoord = (j + 0.5, size - 1 - i + 0.5) (y grows upwards), so p = gl_FragCoord.xy / size
// * 2 - 1 (the read-back rows, bottom first, are flipped to put row 0 at the top).
// Shading frame: n = (x, y, sqrt(1 - r^2)), t = normalize(X - (X.n) n) with X = +x (+y where
// |n.x| > 1 - 1e-6), b = n x t; a world direction w is (w.t, w.b, w.n) in the local frame
// (training/conventions.py: n = +z).

// The frame of this fragment's point on the sphere; false outside the disc (r^2 >= 1, where
// n, t, b are not written).
bool sphere_frame(float size, out vec3 n, out vec3 t, out vec3 b) {
    vec2 p = gl_FragCoord.xy / size * 2.0 - 1.0;
    float r2 = dot(p, p);
    if (r2 >= 1.0) return false;
    n = vec3(p, sqrt(1.0 - r2));
    vec3 X = abs(n.x) > 1.0 - 1e-6 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    t = normalize(X - dot(X, n) * n);
    b = cross(n, t);
    return true;
}

// world direction -> local frame (the view direction +z gives wo = (t.z, b.z, n.z))
vec3 to_local(vec3 w, vec3 n, vec3 t, vec3 b) { return vec3(dot(w, t), dot(w, b), dot(w, n)); }
