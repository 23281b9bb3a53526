"""Level of detail: per-material candidates (analytic fits, small NBRDFs distilled from the
675-weight network, the full network), their measured accuracy at several on-screen sizes and
their cost, the selector that picks the cheapest one meeting an error budget, and the savings
report of a scene (issue 9, sections 1 and 2; ``docs/lod.md``)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "benchmarks" / "results"
TABLE_PATH = RESULTS / "lod_table.json"
"""the committed per-material candidate table (``nbrdf lod-table``)"""
WEIGHTS_PATH = RESULTS / "lod_weights.npz"
"""the distilled networks of the table, keyed ``<material>/<candidate>`` (flat float32)"""
COSTS_PATH = RESULTS / "lod_costs.json"
"""torch CPU evaluations per second per candidate (``nbrdf bench --run``)"""
GL_PATH = RESULTS / "lod_gl_timing.json"
"""moderngl ms per 256x256 frame per candidate (``nbrdf bench-gl``)"""
