"""The LOD candidates of a material and their weight-independent costs.

Analytic fits (``training.baselines``: Blinn-Phong, GGX, Cook-Torrance, each with a Lambert
diffuse term), NBRDFs with two hidden layers of width 4, 8, 12 and 16 distilled from the
material's 675-weight network (the teacher), and the 675-weight (21, 21) network itself.
Every one of them takes the isotropic 6-input encoding (``hd6``, phi_h = 0).

Anisotropic materials (the analytic ``aniso-ggx`` truths of ``training.lod.aniso``) also get
``nbrdf-WxW-aniso``: networks of the same widths on the ``hd6-aniso`` input (phi_h kept). They
have the same weights and multiply-adds as the isotropic network of that width; their GL and
torch costs are measured separately (``benchmarks.gl_costs``, ``training.lod.costs``: the shader and
the encoding differ in the input), and fall back to the isotropic network's where a results
file predates that (``base``).

Costs that do not depend on the weights: stored floats (memory = 4 bytes each) and, for the
networks, multiply-adds per evaluation. Measured costs (moderngl ms per 256 x 256 frame under
the cold and warm cost models, torch CPU evaluations per second) live in
``training/default_lod/lod_gl_timing.json`` and ``lod_costs.json``; ``training.lod.selector``
orders the candidates by them, and by the static order of ``every_candidate`` (analytic models
by the operation count of their formulas, then networks by multiply-adds, isotropic before
``hd6-aniso``) wherever the measurement cannot tell two apart.
"""

from __future__ import annotations

from dataclasses import dataclass

from training.model import n_weights

FULL = "nbrdf-21x21"
"""the released 675-weight network: always available, the fallback of every choice"""
ANALYTIC = ("blinn-phong", "ggx", "cook-torrance")
DISTILLED_WIDTHS = (4, 8, 12, 16)
ANISO_SUFFIX = "-aniso"
"""``nbrdf-8x8-aniso``: the 8x8 network on the ``hd6-aniso`` input"""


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
    anisotropic: bool = False
    """network on the ``hd6-aniso`` input (phi_h kept); False: ``hd6`` or an analytic model"""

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

    @property
    def input(self) -> str:
        """network input encoding: 'hd6' or 'hd6-aniso' ('hd6' for analytic models too)"""
        return "hd6-aniso" if self.anisotropic else "hd6"

    @property
    def base(self) -> str:
        """the isotropic candidate of the same width (itself when isotropic): whose costs this one
        gets where its own were not measured"""
        return self.name.removesuffix(ANISO_SUFFIX)


def nbrdf_name(hidden: tuple[int, ...], anisotropic: bool = False) -> str:
    return "nbrdf-" + "x".join(map(str, hidden)) + (ANISO_SUFFIX if anisotropic else "")


def all_candidates() -> dict[str, Candidate]:
    """Every isotropic candidate, keyed by name, analytic first (Blinn-Phong: one pow; GGX: two
    square roots and Schlick; Cook-Torrance: an exp, two Smith G1 and Schlick), then networks by
    size (the candidates of every library material). This is the static cost order."""
    from training.baselines import BASELINES

    out = {m: Candidate(m, "analytic", BASELINES[m].n_params) for m in ANALYTIC}
    for w in (*DISTILLED_WIDTHS, 21):
        h = (w, w)
        out[nbrdf_name(h)] = Candidate(nbrdf_name(h), "nbrdf", n_weights(h), h)
    return out


def aniso_candidates() -> dict[str, Candidate]:
    """The ``hd6-aniso`` networks, keyed by name, by size (widths of the table and 21x21)."""
    out = {}
    for w in (*DISTILLED_WIDTHS, 21):
        h = (w, w)
        out[nbrdf_name(h, True)] = Candidate(nbrdf_name(h, True), "nbrdf", n_weights(h), h, True)
    return out


def every_candidate() -> dict[str, Candidate]:
    """Isotropic candidates, then the anisotropic networks."""
    return {**all_candidates(), **aniso_candidates()}


def candidate(name: str) -> Candidate:
    c = every_candidate()
    if name not in c:
        raise KeyError(f"unknown LOD candidate {name!r}; known: {', '.join(c)}")
    return c[name]
