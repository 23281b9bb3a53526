"""``nbrdf fit-batch``: K materials fitted at once as one stacked network (``BatchedNBRDF``
layout, (K, P) weights), for throughput. Every material gets its own training and held-out
sets (same seeds, so the same directions) and its own early-stopping state; the loop stops
when all have stopped. Results equal K separate fits up to float rounding, except that all
materials see the same batch order and run until the last one stops (keeping each one's best).
Dim materials (``training.fit.run.dim_rule``) train at their own learning rate, so they form a
second stacked fit.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from training.fit.config import FitConfig
from training.fit.outputs import check_output
from training.fit.run import dim_rule, save_fit, sets_for
from training.fit.train import fit_sets


def output_names(names: list[str], fmt: str) -> list[str]:
    """Unique, file-safe output names ``<name>.<fmt>`` (``-2``, ``-3`` ... for repeats)."""
    out, seen = [], {}
    for name in names:
        stem = "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in name) or "material"
        seen[stem] = seen.get(stem, 0) + 1
        out.append(f"{stem}.{fmt}" if seen[stem] == 1 else f"{stem}-{seen[stem]}.{fmt}")
    return out


def fit_batch_to_dir(
    sources: list[str],
    out_dir: str | os.PathLike,
    cfg: FitConfig | None = None,
    fmt: str = "nbrdf.json",
    data_dir=None,
) -> list[dict]:
    """Open all SOURCEs (failing before any training if one is bad), fit them together and
    write ``out_dir/<name>.<fmt>`` plus ``<name>.fit.json`` for each; returns the reports."""
    from training.fit.sources import open_source

    cfg = (cfg or FitConfig()).validate()
    if not sources:
        raise ValueError("fit-batch needs at least one SOURCE")
    if len(sources) > 256:
        raise ValueError(f"fit-batch takes at most 256 sources, got {len(sources)}")
    check_output(Path(out_dir) / f"x.{fmt}", cfg, folder=True)
    t0 = time.perf_counter()
    opened = [open_source(s, data_dir) for s in sources]
    sets = [sets_for(o.brdf, cfg, o.spec) for o in opened]
    t_data = time.perf_counter() - t0
    rules = [dim_rule(cfg, train) for train, _ in sets]
    # one stacked fit per recipe (the stacked networks share one Adam rate and one loss): dim
    # materials (``dim_rule``) get their own, keyed by the whole recipe ``dim_rule`` returned
    groups: dict[str, list[int]] = {}
    for j, (used, _) in enumerate(rules):
        key = json.dumps(used.to_dict(), sort_keys=True, default=str)
        groups.setdefault(key, []).append(j)
    out_dir = Path(out_dir)
    names = output_names([o.name for o in opened], fmt)
    reports: list[dict | None] = [None] * len(sets)
    for members in groups.values():
        used = rules[members[0]][0]
        result = fit_sets(
            [sets[j][0] for j in members],
            [sets[j][1] for j in members],
            used,
            desc=f"{len(members)} fits, lr {used.lr:g}",
        )
        for index, j in enumerate(members):
            rep = save_fit(
                result,
                used,
                opened[j],
                out_dir / names[j],
                index,
                batch_size_k=len(members),
                data_seconds=round(t_data, 3),
                dim_rule=rules[j][1],
            )
            rep["output"] = str(out_dir / names[j])
            reports[j] = rep
    return reports
