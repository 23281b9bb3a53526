"""A process that holds an EGL/llvmpipe context and then builds a torch optimiser must not crash
(triton's LLVM clashes with Mesa's; ``training`` hides triton, see training/__init__.py)."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import training, moderngl, torch
ctx = moderngl.create_standalone_context(backend="egl")
torch.optim.Adam([torch.zeros(3, requires_grad=True)]).step()
print("ok", ctx.info["GL_RENDERER"])
"""


def test_gl_context_then_torch_optimiser_does_not_crash():
    res = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.startswith("ok")
