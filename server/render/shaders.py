"""GLSL of the sphere render: one fragment per pixel, the same frame as ``training.render``.

The image and shading frame are the shared ``training/glsl/sphere_frame.glsl`` (the browser's
too): pixel (row i, column j) of a size x size image at x = (j + 0.5) / size * 2 - 1,
y = 1 - (i + 0.5) / size * 2, which is gl_FragCoord.xy / size * 2 - 1 in GL, so the read-back
rows (bottom first) are flipped to put row 0 at the top; n = (x, y, sqrt(1 - r^2)), t, b from
``sphere_frame``, local w = (w.t, w.b, w.n). Camera +z; light l from the uniform.
Output: linear radiance L = f_r(wi, wo) max(wi.z, 0) * exposure in an RGBA32F target, 0
outside; or, with the ``display`` uniform set, the PNG's display value
round(255 clip(L, 0, 1)^(1/2.2)) / 255 (``DISPLAY_MAP``, the GLSL of
``server.render.service.to_display_u8``) for an RGBA8 target, read back as 8-bit RGB.

The material is a function ``vec3 material_fr(vec3 wi, vec3 wo)``: the NBRDF from the one
shared GLSL source (``training.glsl``) or analytic GGX (``ggx_fr`` of the shared
``training/glsl/ggx.glsl``, ``training.analytic.ggx_fr``), so the NBRDF/GGX timing compares
only the BRDF evaluation.
"""

from __future__ import annotations

from training import glsl

VERTEX = """
in vec2 pos;
void main() { gl_Position = vec4(pos, 0.0, 1.0); }
"""

DISPLAY_MAP = """
// round(255 clip(L, 0, 1)^(1/2.2)) / 255, NaN -> 0, +Inf -> 1: server.render.service's
// to_display_u8. Exactly k / 255, so an RGBA8 target stores k. Exponent: float32(1 / 2.2).
vec3 display_map(vec3 L) {
    vec3 v = mix(clamp(L, 0.0, 1.0), vec3(0.0), isnan(L));
    return floor(255.0 * pow(v, vec3(0.4545454545454545)) + 0.5) / 255.0;
}
"""

SPHERE_MAIN = (
    glsl.shared_source("sphere_frame.glsl")
    + DISPLAY_MAP
    + """
uniform float size;        // image edge in pixels
uniform vec3 light_dir;    // world, unit, towards the light
uniform float exposure;
uniform bool display;      // false: linear radiance (RGBA32F); true: display values (RGBA8)
out vec4 color;
void main() {
    vec3 n, t, b;
    if (!sphere_frame(size, n, t, b)) { color = vec4(0.0); return; }
    vec3 wi = to_local(light_dir, n, t, b);
    vec3 wo = to_local(vec3(0.0, 0.0, 1.0), n, t, b);  // view direction +z in the local frame
    if (wi.z <= 0.0) { color = vec4(0.0, 0.0, 0.0, 1.0); return; }
    vec3 L = material_fr(wi, wo) * wi.z * exposure;
    color = vec4(display ? display_map(L) : L, 1.0);
}
"""
)
"""the sphere pass after a ``material_fr``: the shared frame, ``display_map`` and ``main``"""

NBRDF_MATERIAL = """
uniform bool anisotropic;
vec3 material_fr(vec3 wi, vec3 wo) { return nbrdf_fr(wi, wo, anisotropic); }
"""

GGX_MATERIAL = """
uniform float alpha;
uniform vec3 kd;
uniform vec3 ks;
vec3 material_fr(vec3 wi, vec3 wo) { return ggx_fr(wi, wo, alpha, kd, ks); }
"""
"""the analytic material, after the shared ``ggx.glsl``"""


DISPLAY_TEST_MAIN = """
uniform sampler2D values;  // RGB32F linear values, one texel per fragment
out vec4 color;
void main() { color = vec4(display_map(texelFetch(values, ivec2(gl_FragCoord.xy), 0).rgb), 1.0); }
"""

PAIRS_MAIN = """
uniform sampler2D dirs;   // row 0: wi, row 1: wo (RGB32F), one column per direction pair
uniform bool anisotropic;
out vec4 color;
void main() {
    int i = int(gl_FragCoord.x);
    color = vec4(nbrdf_fr(texelFetch(dirs, ivec2(i, 0), 0).xyz,
                          texelFetch(dirs, ivec2(i, 1), 0).xyz, anisotropic), 1.0);
}
"""


def _mlp(hidden: tuple[int, ...], baked: bytes | None) -> str:
    """The shared forward pass; with ``baked`` (packed weights, ``glsl.pack_ubo``) its uniform
    block turned into constants by ``glsl.bake_weights``."""
    mlp = glsl.mlp_source()
    if baked is not None:
        mlp = glsl.bake_weights(mlp, baked, glsl.block_defines(hidden))
    return glsl.header("gl330", hidden) + mlp


def pairs_fragment(hidden: tuple[int, ...], baked: bytes | None = None) -> str:
    """One fragment per (wi, wo) pair: f_r from the shared GLSL (golden-vector checks)."""
    return _mlp(hidden, baked) + PAIRS_MAIN


def nbrdf_fragment(hidden: tuple[int, ...], baked: bytes | None = None) -> str:
    """The NBRDF sphere (uniform block, or ``baked`` weights: see ``_mlp``)."""
    return _mlp(hidden, baked) + NBRDF_MATERIAL + SPHERE_MAIN


def ggx_fragment() -> str:
    """The analytic GGX sphere (``ggx_fr`` of the shared ``ggx.glsl``)."""
    return glsl.header("gl330") + glsl.shared_source("ggx.glsl") + GGX_MATERIAL + SPHERE_MAIN


def display_fragment() -> str:
    """``display_map`` of a texture of linear values (tests: the GLSL equals ``to_display_u8``)."""
    return glsl.header("gl330") + DISPLAY_MAP + DISPLAY_TEST_MAIN


def vertex() -> str:
    return glsl.header("gl330") + VERTEX
