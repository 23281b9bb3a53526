"""``python -m benchmarks [NAME [ARGS]]``: list the benchmarks, or run one.

Each entry names a module of this package with a ``main(argv) -> int``; the ``nbrdf`` command
dispatches ``bench-fit``, ``bench-server``, ``bench-gl`` and ``bench-webgl`` here (see
``NBRDF_COMMANDS``).
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys

BENCHMARKS = {
    "fit": ("benchmarks.fitting.cli", "fitting: speed, accuracy, MERL proxy, batch, size sweep"),
    "server": ("benchmarks.server_load", "server load test and render ratios (real uvicorn)"),
    "gl": ("benchmarks.gl_costs", "moderngl cost of every LOD candidate (training/default_lod)"),
    "webgl": ("benchmarks.webgl", "WebGL2 frame times in headless Chromium"),
    "energy": ("benchmarks.energy_check", "accuracy of the energy check's albedo quadrature"),
    "latent-attributes": (
        "benchmarks.latent_attributes",
        "attribute directions of the latent space on the test split",
    ),
    "ae-ablation": (
        "benchmarks.ae_ablation",
        "autoencoder variants: test and train metrics (ae_ablation.json)",
    ),
    "ae-resolution-check": ("benchmarks.ae_resolution_check", "decoded latents at 64 and 256 px"),
    "fit-tables": (
        "benchmarks.fit_tables",
        "the fitting tables of docs/results.md from the fit_*.json files",
    ),
    "is-cost": ("benchmarks.is_cost", "per-sample cost of each sampling method"),
    "inverse-rendering": ("benchmarks.inverse_rendering", "Mitsuba: recover a latent by rendering"),
    "plugin-cost": ("benchmarks.plugin_cost", "Table 3: Mitsuba nbrdf plugin against roughplastic"),
    "is-decoded-labels": (
        "benchmarks.is_decoded_labels",
        "sampling labels of decoded against own networks",
    ),
    "is-scene-labels": (
        "benchmarks.is_scene_labels",
        "scene-fitted Phong labels for one convergence scene",
    ),
    "is-seed-spread": ("benchmarks.is_seed_spread", "the 64-spp RMSE ratios over 16 seeds"),
    "lobe-probe": (
        "benchmarks.lobe_probe",
        "where a fit's specular lobe goes wrong, seen from the normal",
    ),
    "merl-dim-pixels": (
        "benchmarks.merl_dim_pixels",
        "where in value a MERL-proxy refit loses SSIM",
    ),
    "merl-table-ceiling": (
        "benchmarks.merl_table_ceiling",
        "how close a refit from a MERL table can get to its teacher",
    ),
    "rgl-process-check": (
        "benchmarks.rgl_process_check",
        "RGL training sets built in fresh processes are identical",
    ),
    "server-ab": (
        "benchmarks.server_ab",
        "interleaved A/B of server settings on the warm 256 px render",
    ),
    "stability-sections": (
        "benchmarks.stability_sections",
        "the autoencoder and sampling sections of docs/stability.md",
    ),
    "ae-table2": ("training.commands.autoencoder:bench-ae", "Table 2: autoencoder against PCA"),
    "ae-interp": ("training.commands.autoencoder:ae-interp", "latent against direct blends"),
    "ae-maps": ("training.commands.autoencoder:ae-maps", "t-SNE and PCA maps of the latents"),
    "ae-stability": ("training.commands.autoencoder:ae-stability", "decoding far latents"),
    "is-convergence": ("training.commands.importance:is-convergence", "sampling convergence"),
    "stability": ("training.commands.stability:stability", "numerics and docs/stability.md"),
    "lod": ("training.commands.bench:bench", "speed-against-accuracy and LOD charts"),
}
"""name -> (a module with ``main(argv)``, or ``module:command`` of an ``nbrdf`` command;
what it measures). ``nbrdf`` commands write to ``NBRDF_RESULTS_DIR``, set to ``RESULTS``
unless given."""
NBRDF_COMMANDS = {"bench-fit": "fit", "bench-server": "server", "bench-gl": "gl",
                  "bench-webgl": "webgl"}  # fmt: skip
"""``nbrdf`` subcommand -> benchmark"""


def listing() -> str:
    width = max(map(len, BENCHMARKS))
    rows = [f"  {name:{width}s}  {what}" for name, (_, what) in BENCHMARKS.items()]
    return "usage: python -m benchmarks NAME [ARGS]  (NAME --help for its options)\n\n" + "\n".join(
        rows
    )


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "list"):
        print(listing())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in BENCHMARKS:
        print(f"unknown benchmark {name!r}\n\n{listing()}", file=sys.stderr)
        return 2
    target = BENCHMARKS[name][0]
    if ":" in target:
        return run_nbrdf_command(*target.split(":"), rest)
    module = importlib.import_module(target)
    if inspect.signature(module.main).parameters:
        return int(module.main(rest) or 0)
    sys.argv = [f"python -m benchmarks {name}", *rest]  # a probe that reads sys.argv itself
    return int(module.main() or 0)


def run_nbrdf_command(module: str, command: str, argv: list[str]) -> int:
    """``nbrdf COMMAND ARGV`` from the ``training.commands`` module that registers it, with
    the results in ``RESULTS`` unless ``NBRDF_RESULTS_DIR`` says otherwise."""
    import argparse

    from benchmarks import RESULTS
    from training.commands import format_command, guarded

    os.environ.setdefault("NBRDF_RESULTS_DIR", str(RESULTS))
    parser = argparse.ArgumentParser(prog="nbrdf")
    importlib.import_module(module).register(parser.add_subparsers(dest="command"))
    args = parser.parse_args([command, *argv])
    args.command_line = format_command([command, *argv])
    return guarded(command, lambda: args.func(args))


if __name__ == "__main__":
    sys.exit(main())
