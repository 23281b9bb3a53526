"""A material as a self-contained GLSL function (``GET /api/materials/{name}/glsl``): the one
shared forward pass (``training/glsl/nbrdf_mlp.glsl``) with the material's weights baked in as
``const`` arrays (``training.glsl.bake_weights``), after a header comment stating the frame
convention of ``training.conventions`` and a prelude for the target dialect.

``target="webgl2"`` gives the text of the page's "Copy GLSL snippet" (``web/ui/material.js``
``glslSnippet``) byte for byte: the same comment lines, ``training.glsl.header("webgl2")`` (the
JS ``header``) and the same bake (byte-identical to the JS ``bakeWeights``).
"""

from __future__ import annotations

from typing import Literal

from training import glsl
from training.weights import NetworkWeights

Target = Literal["webgl2", "gl330"]
"""GLSL ES 3.00 for WebGL2 (the page's snippet) or desktop GLSL 3.30"""


def comment(name: str, anisotropic: bool, target: Target) -> str:
    """The header comment (each line starts with ``//``; the page writes the same lines)."""
    other = (
        'WebGL2 prelude below; for desktop GL replace its first 3 lines by "#version 330".'
        if target == "webgl2"
        else 'Desktop GL prelude below; for WebGL2 replace its first line by "#version 300 es", '
        '"precision highp float;", "precision highp int;".'
    )
    flag = "true" if anisotropic else "false"
    return (
        f'// NBRDF "{name}" (nbrdf-explorer): vec3 nbrdf_fr(vec3 wi, vec3 wo, bool anisotropic);'
        f" call it with anisotropic = {flag} for this material.\n"
        "// Frame: local shading frame, normal n = +z, tangent +x, bitangent +y; wi points towards"
        " the light, wo towards the viewer, both unit vectors pointing away from the surface.\n"
        "// Returns f_r in linear RGB per steradian, without the cosine (multiply by wi.z);"
        " 0 below the horizon (wi.z <= 0 or wo.z <= 0).\n"
        f"// Weights baked in as constants. {other}\n"
    )


def material_glsl(weights: NetworkWeights, name: str, target: Target = "webgl2") -> str:
    """The GLSL text of ``weights``: comment, prelude (``#version``, defines), baked MLP.
    ValueError for networks the shader does not take (other than two hidden layers)."""
    if len(weights.hidden) != 2:
        raise ValueError(
            f"the GLSL forward pass takes two hidden layers, got hidden {list(weights.hidden)}"
        )
    body = glsl.bake_weights(glsl.mlp_source(), weights)
    return comment(name, weights.anisotropic, target) + glsl.header(target, weights.hidden) + body
