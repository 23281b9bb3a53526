"""The accuracy of the energy check's albedo quadrature (``training.energy``) against two
independent high-count rules, over the released library (when fetched) and the default
bundle's decoded materials: ``python -m benchmarks energy [--out PATH]``."""

from __future__ import annotations

import numpy as np

from benchmarks import RESULTS
from training.energy import RULE, accuracy


def main(argv: list[str] | None = None) -> int:
    import argparse
    import json
    from pathlib import Path

    from training.bundle import load_bundle
    from training.library import Library

    ap = argparse.ArgumentParser(prog="python -m benchmarks energy", description=__doc__)
    ap.add_argument("--out", type=Path, default=RESULTS / "energy_check.json")
    args = ap.parse_args(argv)
    sets = {}
    lib = Library()
    if len(lib):
        names = lib.names()
        sets["library"] = (names, np.stack([lib.load(n).flat() for n in names]))
    bundle = load_bundle()
    latents = np.stack([m.latent for m in bundle.materials])
    sets["decoded"] = ([m.name for m in bundle.materials], bundle.decode(latents))
    result = {"command": "python -m benchmarks energy", "rule": [list(c) for c in RULE]}
    for key, (names, flat) in sets.items():
        acc = accuracy(flat)
        result[key] = {"names": names, **{k: np.round(v, 7).tolist() for k, v in acc.items()}}
        for k, v in acc.items():
            print(f"{key:8s} {k:24s} max {v.max():.5f} ({names[int(np.argmax(v))]}) "
                  f"median {np.median(v):.6f}")  # fmt: skip
        new, old = acc["this_rule"], acc["previous_4096_cosine"]
        print(f"{key:8s} previous closer on {int((old < new).sum())} of {len(new)}, "
              f"by at most {float((new - old).max()):.5f}")  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
