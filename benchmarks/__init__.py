"""The lab: benchmarks and experiments that produce the figures of ``docs/results.md``.

Nothing in ``training`` or ``server`` imports this package; it uses them. Run from the
repository root: ``python -m benchmarks`` lists the benchmarks, ``python -m benchmarks NAME
[ARGS]`` runs one (``nbrdf bench-fit``, ``bench-server``, ``bench-gl`` and ``bench-webgl``
dispatch here). Outputs go to ``RESULTS`` (JSON + PNG) unless a benchmark says otherwise.
"""

from pathlib import Path

from training.paths import REPO

ROOT = Path(__file__).resolve().parent
RESULTS = ROOT / "results"

__all__ = ["REPO", "RESULTS", "ROOT"]
