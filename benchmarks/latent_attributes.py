"""Do the shipped attribute directions (``training/default_latent_axes.json``) change what they
name? Each held-out TEST-split material of the default bundle is moved by -1.5 and +1.5 units
along each direction and its attributes measured on the decoded network
(``training.latent_axes.measure``): ``python -m benchmarks latent-attributes [--out PATH]``.

Goal (the issue's acceptance test): per direction, at least 80% of the test materials move the
target the right way (at both steps), and the other two attributes move less than the target
(change from -1.5 to +1.5 divided by the attribute's standard deviation over the library).
Writes ``latent_attributes.json`` and ``latent_attributes.png``."""

from __future__ import annotations

import numpy as np

from benchmarks import RESULTS
from training import latent_axes as la

GOAL_RIGHT_WAY = 0.8


def chart(result: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["test"]["summary"]
    fig, axes = plt.subplots(1, len(rows), figsize=(4 * len(rows), 3.4), sharey=True)
    for ax, row, per in zip(axes, rows, result["test"]["normalised_change"]):
        per = np.asarray(per)  # (K, A)
        ax.axhline(0, color="0.6", lw=0.8)
        ax.boxplot(per, tick_labels=la.ATTRIBUTES)
        ax.set_title(f"along '{row['attribute']}': right way {row['right_way']:.0%}", fontsize=10)
    axes[0].set_ylabel("change -1.5 -> +1.5 units / library std")
    fig.suptitle(f"{result['test']['materials']} test materials, default bundle", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    import argparse
    import json
    from pathlib import Path

    from training.bundle import load_bundle, sha256_file

    ap = argparse.ArgumentParser(prog="python -m benchmarks latent-attributes", description=__doc__)
    ap.add_argument("--out", type=Path, default=RESULTS / "latent_attributes.json")
    args = ap.parse_args(argv)
    bundle, axes = load_bundle(), la.load_axes()
    if axes["bundle_manifest_sha256"] != sha256_file(Path(bundle.path) / "manifest.json"):
        raise SystemExit(f"the latent axes are not the bundle's: rerun `{la.COMMAND}`")
    _, cov = bundle.latent_distribution()
    dirs = np.array([a["vector"] for a in axes["attributes"]])
    spread = np.array([a["library_std"] for a in axes["attributes"]])
    test = [m for m in bundle.materials if m.split == "test"]
    z = np.stack([m.latent for m in test])
    values = la.stepped(bundle, z, dirs, cov)  # (K, A dirs, 3 steps, A)
    summary = la.summarise(values, spread)
    off = la.STEP * la.scales(dirs, cov)[:, None] * dirs  # (A, D)
    maha = [
        bundle.mahalanobis((z[:, None] + s * off[None]).reshape(-1, z.shape[1])) for s in (-1, 1)
    ]
    ood = float(np.mean(np.concatenate(maha) > bundle.ood_threshold))
    for row in summary:
        row["goal_met"] = bool(
            row["right_way"] >= GOAL_RIGHT_WAY
            and all(
                row["median_abs_change"][n] < row["median_change"][row["attribute"]]
                for n in la.ATTRIBUTES
                if n != row["attribute"]
            )
        )
    change = (values[:, :, 2] - values[:, :, 0]) / spread  # (K, A dirs, A)
    result = {
        "command": "python -m benchmarks latent-attributes",
        "axes_command": axes["command"],
        "bundle_manifest_sha256": axes["bundle_manifest_sha256"],
        "step_units": la.STEP,
        "definitions": la.DEFINITIONS,
        "library_std": dict(zip(la.ATTRIBUTES, spread.tolist())),
        "ridge": axes["fit"]["ridge"],
        "goal": f"right_way >= {GOAL_RIGHT_WAY}; median |change| of the others < the target's",
        "test": {
            "materials": len(test),
            "names": [m.name for m in test],
            "summary": summary,
            "moved_out_of_distribution": ood,
            "normalised_change": [np.round(change[:, k], 4).tolist() for k in range(len(dirs))],
            "values": np.round(values, 5).tolist(),
        },
        "training_leave_one_out": axes["fit"]["leave_one_out"][str(axes["fit"]["ridge"])],
    }
    for row in summary:
        med = "  ".join(f"{n} {row['median_change'][n]:+.2f}" for n in la.ATTRIBUTES)
        print(f"along {row['attribute']:11s} right way {row['right_way']:.0%}  others less "
              f"{row['others_move_less']:.0%}  median change {med}  goal "
              f"{'met' if row['goal_met'] else 'MISSED'}")  # fmt: skip
    print(f"moved latents out of distribution: {ood:.0%}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result) + "\n")
    chart(result, args.out.with_suffix(".png"))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
