"""nbrdf-explorer's domain package: conventions, models, formats, fitting, autoencoder,
sampling and evaluation. Never imports fastapi, moderngl or the server."""

import os as _os
import sys as _sys

# torch's optimisers import torch._dynamo, which imports triton (bundled with the CUDA build of
# torch) if it is installed. triton ships its own LLVM; loading it into a process that already
# holds Mesa's llvmpipe (moderngl/EGL) or Dr.Jit's libLLVM-19 (Mitsuba) segfaults. We never use
# torch.compile, so triton is hidden unless NBRDF_ALLOW_TRITON=1.
if _os.environ.get("NBRDF_ALLOW_TRITON") != "1":
    _sys.modules.setdefault("triton", None)
