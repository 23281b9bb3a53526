"""Fixtures of the training tests: a real EGL context (Mesa llvmpipe) for the GLSL checks."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    """A standalone moderngl context on EGL; checks it has no GL error when the module ends."""
    import moderngl

    os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(tmp_path_factory.mktemp("mesa")))
    c = moderngl.create_standalone_context(backend="egl")
    yield c
    assert c.error == "GL_NO_ERROR"
    c.release()
