"""Scoring models against references with the paper's protocol (``nbrdf eval``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from training.evaluate.protocol import (
    ProtocolConfig,
    brdf_errors,
    evaluate,
    image_metrics,
    render_views,
)


def evaluate_sources(
    model_spec: str,
    reference_spec: str,
    cfg: ProtocolConfig | None = None,
    data_dir: str | os.PathLike | None = None,
    plots: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Open both SOURCEs, run the protocol; with ``plots`` write lobes.png and renders.png."""
    from training.fit.sources import open_source

    cfg = cfg or ProtocolConfig()
    model = open_source(model_spec, data_dir)
    ref = open_source(reference_spec, data_dir)
    ref_views = render_views(ref.brdf, cfg)
    result = evaluate(model.brdf, ref.brdf, cfg, ref_views)
    result["model"] = {"source": model.spec, "sha256": model.sha256, "kind": model.kind}
    result["reference"] = {"source": ref.spec, "sha256": ref.sha256, "kind": ref.kind}
    if plots:
        from training.evaluate.plots import polar_plot, render_strip

        plots = Path(plots)
        polar_plot(
            {"reference": ref.brdf, "model": model.brdf},
            plots / "lobes.png",
            f"{ref.name} vs {model.name}",
        )
        render_strip(
            {"reference": ref_views, "model": render_views(model.brdf, cfg)}, plots / "renders.png"
        )
        result["plots"] = [str(plots / "lobes.png"), str(plots / "renders.png")]
    return result


__all__ = [
    "ProtocolConfig",
    "brdf_errors",
    "evaluate",
    "evaluate_sources",
    "image_metrics",
    "render_views",
]
