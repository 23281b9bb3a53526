"""How close can a refit from a MERL ``.binary`` get to its teacher? The table itself, scored
against the teacher network it was tabulated from, under the MERL-proxy protocol of
``nbrdf bench-fit merl`` (``training.evaluate``: 128 px sphere, directional lights at 0, 30, 60,
80 deg and the environment; SSIM the mean of the 5 views).

The refit only ever sees the table (interpolated lookups, phi_d folded into [0, pi] by the
format's reciprocity), so the table's own score is what a faithful refit can reach. The released
networks are not exactly reciprocal, so three scores per material: the table as
``MerlTable.tabulate`` writes it (the reciprocal mean of the network at each bin), the
one-sided table of before (the network at phi_d in [0, pi) alone, ``reciprocal=False``), and
the network's own reciprocal mean (f(wi, wo) + f(wo, wi)) / 2 as a continuous BRDF: roughly what
any reciprocal representation, tabulated or not, can reach.

Usage: python benchmarks/merl_table_ceiling.py [NAMES ...] [--teachers merl|rgl|nielsen]
[--refits PROXY.json] [--out PATH]   (default: the proxy's 10 MERL names; ``--refits``: the
``nbrdf bench-fit merl`` result whose refit SSIM is shown beside each table)
Writes benchmarks/results/fit_merl_table.json by default (about 15 s per material).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from benchmarks.fitting.merl import DEFAULT_MERL, TEACHERS, teacher_path

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
PROXY_10 = DEFAULT_MERL[:10]
"""the 10 materials of the MERL-proxy runs in docs/results.md"""


class _ReciprocalMean:
    """(f(wi, wo) + f(wo, wi)) / 2 of a BRDF ``fr`` ((N, 3) directions -> (N, 3) f_r)."""

    def __init__(self, brdf):
        self.brdf, self.name = brdf, f"{brdf.name}-reciprocal-mean"

    def fr(self, wi, wo):
        return 0.5 * (self.brdf.fr(wi, wo) + self.brdf.fr(wo, wi))


def main() -> None:
    from training.evaluate import evaluate
    from training.evaluate.protocol import ProtocolConfig, render_views
    from training.formats import keras_h5, merl

    proto = ProtocolConfig()
    ap = argparse.ArgumentParser()
    ap.add_argument("names", nargs="*", default=list(PROXY_10))
    ap.add_argument("--data-dir", type=Path, default=Path("data"))
    ap.add_argument("--teachers", choices=TEACHERS, default="merl")
    ap.add_argument("--refits", type=Path, default=RESULTS / "fit_merl.json")
    ap.add_argument("--out", type=Path, default=RESULTS / "fit_merl_table.json")
    args = ap.parse_args()
    refits = {}
    if args.refits.is_file():
        refits = json.loads(args.refits.read_text()).get("materials", {})
    for name in args.names:  # every name checked before the first table
        teacher_path(name, args.data_dir, args.teachers)
    rows = {}
    for name in args.names:
        teacher = keras_h5.read(teacher_path(name, args.data_dir, args.teachers))
        ref_views = render_views(teacher, proto)
        tables = {}
        with tempfile.TemporaryDirectory() as tmp:
            for kind, reciprocal in (("table", True), ("one_sided", False)):
                path = Path(tmp) / f"{name}.{kind}.binary"
                merl.MerlTable.tabulate(teacher.fr, name=name, reciprocal=reciprocal).write(path)
                tables[kind] = merl.read(path)
        s = evaluate(tables["table"], teacher, proto, ref_views)["summary"]
        one = evaluate(tables["one_sided"], teacher, proto, ref_views)["summary"]
        mean = evaluate(_ReciprocalMean(teacher), teacher, proto, ref_views)["summary"]
        rows[name] = {
            "table_ssim": s["ssim"],
            "table_ssim_directional": s["ssim_directional"],
            "table_ssim_env": s["ssim_env"],
            "table_mae": s["mae"],
            "one_sided_table_ssim": one["ssim"],
            "reciprocal_mean_ssim": mean["ssim"],
            "refit_ssim": refits.get(name, {}).get("ssim"),
        }
        print(
            f"{name:22s} table {s['ssim']:.4f}  one-sided {one['ssim']:.4f}  "
            f"reciprocal mean {mean['ssim']:.4f}  refit {rows[name]['refit_ssim']}",
            flush=True,
        )
    doc = {
        "command": "python " + " ".join(sys.argv),
        "teachers": args.teachers,
        "refits": str(args.refits),
        "protocol": proto.__dict__,
        "materials": rows,
        "table_below_0.995": sorted(n for n, r in rows.items() if r["table_ssim"] < 0.995),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1, default=str) + "\n")


if __name__ == "__main__":
    main()
