"""The LOD candidates of a material and their weight-independent costs.

Analytic fits (``training.baselines``: Blinn-Phong, GGX, Cook-Torrance, each with a Lambert
diffuse term), NBRDFs with two hidden layers of width 4, 8, 12 and 16 distilled from the
material's 675-weight network (the teacher), and the 675-weight (21, 21) network itself.

Costs that do not depend on the weights: stored floats (memory = 4 bytes each) and, for the
networks, multiply-adds per evaluation. Measured costs (moderngl ms per 256 x 256 frame, torch
CPU evaluations per second) live in ``benchmarks/results/lod_gl_timing.json`` and
``lod_costs.json``; ``training.lod.selector`` orders the candidates by them.
"""

from __future__ import annotations

from dataclasses import dataclass

from training.model import n_weights

FULL = "nbrdf-21x21"
"""the released 675-weight network: always available, the fallback of every choice"""
ANALYTIC = ("blinn-phong", "ggx", "cook-torrance")
DISTILLED_WIDTHS = (4, 8, 12, 16)


@dataclass(frozen=True)
class Candidate:
    name: str
    """'ggx', 'nbrdf-8x8', ..."""
    kind: str
    """'analytic' | 'nbrdf'"""
    n_params: int
    """stored float32 values"""
    hidden: tuple[int, ...] | None = None
    """hidden widths of a network candidate"""

    @property
    def memory_bytes(self) -> int:
        return 4 * self.n_params

    @property
    def mult_adds(self) -> int | None:
        """Multiply-adds of one network evaluation (6 inputs, 3 outputs); None for analytic."""
        if self.hidden is None:
            return None
        widths = (6, *self.hidden, 3)
        return int(sum(a * b for a, b in zip(widths[:-1], widths[1:])))


def nbrdf_name(hidden: tuple[int, ...]) -> str:
    return "nbrdf-" + "x".join(map(str, hidden))


def all_candidates() -> dict[str, Candidate]:
    """Every candidate, keyed by name, analytic first, then networks by size."""
    from training.baselines import BASELINES

    out = {m: Candidate(m, "analytic", BASELINES[m].n_params) for m in ANALYTIC}
    for w in (*DISTILLED_WIDTHS, 21):
        h = (w, w)
        out[nbrdf_name(h)] = Candidate(nbrdf_name(h), "nbrdf", n_weights(h), h)
    return out


def candidate(name: str) -> Candidate:
    c = all_candidates()
    if name not in c:
        raise KeyError(f"unknown LOD candidate {name!r}; known: {', '.join(c)}")
    return c[name]
