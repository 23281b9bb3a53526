"""Server settings from the environment (``NBRDF_`` prefix), e.g. ``NBRDF_DATA_DIR=/data``.

``get_settings()`` is cached; tests build their own ``Settings(...)`` and pass it to
``create_app(settings)`` (routes read it from ``app.state.settings``).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from training.paths import WEB_DIR


def _default_data_dir() -> Path:
    from training.data import default_data_dir

    return default_data_dir()


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="NBRDF_", extra="ignore")

    data_dir: Path = Field(default_factory=_default_data_dir)
    """fetched data (``data_dir/nbrdf/<db>/*.h5``); without it materials come from the bundle"""
    bundle_dir: Path | None = None
    """autoencoder bundle folder; None = ``training.bundle.BUNDLE_DIR`` (the committed default)"""
    use_data: bool = True
    """load the released weights from ``data_dir`` when present (False: bundle only)"""
    db_path: Path | None = None
    """SQLite file of user-saved materials; None = ``data_dir/saved_materials.sqlite3``"""
    web_dir: Path = WEB_DIR
    """static browser app served at ``/``"""
    max_render_size: int = Field(1024, ge=8, le=4096)
    """largest render edge in pixels; bigger requests get 422"""
    render_cache: bool = True
    """cache rendered images keyed by a hash of weights and parameters"""
    render_cache_items: int = Field(256, ge=0)
    """images kept in the render cache (LRU)"""
    baked_programs: int = Field(64, ge=0)
    """per-material GL programs with the weights baked in, kept (LRU; 0 = never bake)"""
    bake_after_pixels: int = Field(256 * 256, ge=0)
    """pixels a material draws with the uniform-block program before it is baked (0: at once;
    policy in ``server.render.gl``)"""
    max_body_bytes: int = Field(1_000_000, ge=1024)
    """request bodies larger than this are rejected with 413"""
    max_batch: int = Field(64, ge=1)
    """most materials one generate / interpolate request may produce"""
    render_fast_path: bool = True
    """answer warm ``GET /api/render`` requests before FastAPI's routing (same answers;
    ``server.api.fast_render``)"""
    gl: bool = True
    """create the headless EGL context (False: render endpoints answer 503)"""
    gl_threads: int | None = Field(None, ge=0, le=64)
    """llvmpipe rasterizer threads (Mesa's ``LP_NUM_THREADS``, which wins when set); None: 0 on
    machines with at most 2 CPUs (frames rasterised in the GL thread: more throughput under
    concurrent renders there), Mesa's default elsewhere (``server.render.gl``)"""
    torch_threads: int = Field(1, ge=0)
    """torch intra-op threads while the app runs (0: torch's default). Requests are small (one
    latent) and run concurrently on the server's own threads; with torch's 2 threads per call
    its OpenMP team spun against everything else here (2 shared cores): a 0.05 ms decode took
    about 8 ms in process"""

    @property
    def database_path(self) -> Path:
        if self.db_path is not None:
            return self.db_path
        return self.data_dir / "saved_materials.sqlite3"


@lru_cache
def get_settings() -> Settings:
    return Settings()
