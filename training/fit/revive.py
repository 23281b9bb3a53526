"""Dead-unit revival. A hidden ReLU unit that is zero on every input gets no gradient and never
comes back, and a region of inputs under which every unit of a layer is off leaves the network
a constant there (no weight but the later biases gets a gradient from it). Dim MERL refits
suffer both without revival (black-obsidian's keep 8 to 18 of their 21 second-layer units, and
the worst are a constant over all of theta_h > 15 deg).
``revive_dead_units`` gives each dead unit fresh Glorot-uniform incoming weights and a bias
that makes it fire on half of the probe inputs, zeroes its outgoing weights (so the output
does not change at that moment) and clears Adam's moments of every weight it touched;
optionally it also aims one unit at a dead region.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor

from training.model import unflatten


@torch.no_grad()
def revive_dead_units(
    flat: Tensor,
    opt: torch.optim.Optimizer,
    hidden: Sequence[int],
    x: Tensor,
    gen: torch.Generator | Sequence[torch.Generator],
    dead_share: float | None = None,
) -> list[int]:
    """Revive the hidden units of each of the K networks that are inactive on all of ``x``.

    flat: (K, P) parameter of ``opt`` (modified in place); x: (K, M, 6 or 7) probe inputs;
    gen: CPU generator of the new weights, or one per network (K of them: then network k's
    draws do not depend on the other networks, and a stacked fit revives as K separate fits
    would). With ``dead_share``, a layer under which more than
    that share of the probe inputs finds every unit off (a dead region: the output is constant
    there and no weight gets a gradient from it) also has its least used unit (mean activation
    times the norm of its outgoing weights) re-drawn, with its bias set on those inputs so that
    it fires on half of them. Returns the number of units revived per network."""
    state = opt.state.get(flat, {})
    # ``unflatten`` slices, so these are views: writing them writes ``flat`` and Adam's moments
    layers = unflatten(flat.data, hidden)
    moments = [unflatten(state[m], hidden) for m in ("exp_avg", "exp_avg_sq") if m in state]
    n_nets = flat.shape[0]
    gens = [gen] * n_nets if isinstance(gen, torch.Generator) else list(gen)
    if len(gens) != n_nets:
        raise ValueError(f"{len(gens)} generators for {n_nets} networks")
    revived = [0] * n_nets
    for k in range(n_nets):
        h = x[k]
        for j in range(len(layers) - 1):
            w, b = layers[j]
            w_next = layers[j + 1][0]
            o, i = w.shape[1:]
            pre = torch.addmm(b[k], h, w[k].T)  # (M, o)
            dead = torch.nonzero(~(pre > 0).any(0)).flatten().tolist()
            targets: list[tuple[int, Tensor | None]] = [(u, None) for u in dead]
            off = ~(pre > 0).any(1)  # probe rows under which every unit of the layer is off
            if dead_share is not None and float(off.float().mean()) > dead_share:
                if dead:  # aim the first dead unit at the dead region
                    targets[0] = (dead[0], off)
                else:  # re-draw the least used unit there
                    use = torch.relu(pre).mean(0) * w_next[k].norm(dim=0)
                    targets.append((int(use.argmin()), off))
            for u, rows in targets:
                a = math.sqrt(6.0 / (i + o))
                row = ((torch.rand(i, generator=gens[k]) * 2 - 1) * a).to(flat)
                z = h @ row
                bias = -torch.quantile((z if rows is None else z[rows]).float(), 0.5).to(flat)
                w[k, u], b[k, u], w_next[k, :, u] = row, bias, 0.0
                for m in moments:
                    m[j][0][k, u], m[j][1][k, u], m[j + 1][0][k, :, u] = 0.0, 0.0, 0.0
                pre[:, u] = z + bias
                revived[k] += 1
            h = torch.relu(pre)
    return revived
