"""What a render request may ask for, written once: the bounds and defaults of ``GET
/api/render``'s query (``server.api.routes.render``), of ``POST /api/render``'s body
(``server.api.schemas.RenderIn``) and of the fast path's parser (``server.api.fast_render``).

The largest size is the setting ``max_render_size`` (``NBRDF_MAX_RENDER_SIZE``); the defaults
are the renderer's own (``server.render.gl.RenderParams``).
"""

from __future__ import annotations

from typing import Literal, get_args

from server.render.gl import RenderParams

DEFAULTS = RenderParams()
"""size 256 px, light_theta 45 degrees, light_phi 0 degrees, exposure 1"""
MIN_SIZE = 1
"""smallest image edge in pixels (the largest: ``Settings.max_render_size``)"""
LIGHT_THETA_DEG = (0, 180)
"""inclusive bounds of the light's angle from +z, degrees"""
LIGHT_PHI_DEG = (-360, 360)
"""inclusive bounds of the light's angle about z, degrees"""
EXPOSURE = (0, 1e6)
"""inclusive bounds of the radiance scale"""
BOUNDS = {"light_theta": LIGHT_THETA_DEG, "light_phi": LIGHT_PHI_DEG, "exposure": EXPOSURE}
"""the float parameters' inclusive bounds, by query name"""
Format = Literal["png", "npy", "exr"]
"""png: display values, 8-bit RGB; npy: the linear float32 (size, size, 3) image; exr: the same
linear image as a float32 RGB OpenEXR file"""
FORMATS: tuple[Format, ...] = get_args(Format)
DEFAULT_FORMAT: Format = "png"
MAX_GL_WIDTH = 256
"""widest hidden layer the GL renderer draws (it takes two hidden layers)"""
