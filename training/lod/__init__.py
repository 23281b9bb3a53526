"""Level of detail: per-material candidates (analytic fits, small NBRDFs distilled from the
675-weight network, the full network), their measured accuracy at several on-screen sizes and
their cost, the selector that picks the cheapest one meeting an error budget, and the savings
report of a scene (``docs/lod.md``).

The data the app needs at run time ships as package data in ``training/default_lod/``
(``training.paths.LOD_DIR``): the candidate table, the distilled weights, the two cost models
and the charts, with a ``manifest.json`` of each file's sha256 and the command that made it.
"""

from training.paths import LOD_DIR

TABLE_PATH = LOD_DIR / "lod_table.json"
"""the committed per-material candidate table (``nbrdf lod-table``)"""
WEIGHTS_PATH = LOD_DIR / "lod_weights.npz"
"""the distilled networks of the table, keyed ``<material>/<candidate>`` (flat float32)"""
COSTS_PATH = LOD_DIR / "lod_costs.json"
"""torch CPU evaluations per second per candidate (``nbrdf bench --run``)"""
GL_PATH = LOD_DIR / "lod_gl_timing.json"
"""moderngl ms per 256x256 frame per candidate (``nbrdf bench-gl``)"""
MANIFEST_PATH = LOD_DIR / "manifest.json"
"""{file: {"sha256", "bytes"}} of every file in ``LOD_DIR`` and the producing commands"""
GALLERY = (
    ("speed_accuracy.png", "Speed against accuracy (median over materials)"),
    ("speed_accuracy_library.png", "Speed against accuracy over every library material"),
    ("speed_accuracy_materials.png", "Speed against accuracy per material (sample scene)"),
    ("lod_savings.png", "LOD savings on the sample scene"),
    ("lod_savings_library.png", "LOD savings on the whole library"),
    ("lod_aniso.png", "Anisotropic materials: isotropic against anisotropic input"),
    ("fit_sizes.png", "Network size sweep (fitting)"),
    ("stability_grazing.png", "Stability: NBRDF error by theta_i and theta_o"),
    ("stability_analytic.png", "Stability: analytic fits over random starts"),
    ("stability_numerics.png", "Stability: float32 / float16 against float64"),
)
"""the charts the app's benchmark page shows: (file in ``LOD_DIR``, title). ``nbrdf bench``
writes the first six; ``nbrdf bench --gallery-from DIR`` copies the others from the folder
of the benchmarks that make them."""
