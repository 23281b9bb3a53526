"""Dead-unit revival. A hidden ReLU unit that is zero on every input gets no gradient and never
comes back, and a region of inputs under which every unit of a layer is off leaves the network
a constant there (no weight but the later biases gets a gradient from it). Dim MERL refits
suffered both (black-obsidian's kept 8 to 18 of their 21 second-layer units, and the worst
were a constant over all of theta_h > 15 deg: docs/benchmarks.md, MERL proxy).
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

from training.model import layer_shapes


def _offsets(hidden: Sequence[int]) -> list[tuple[int, int, int, int]]:
    """(weight offset, bias offset, out, in) of each layer in the flat layout of
    ``training.model.flatten`` (W row-major (out, in), then b)."""
    out, pos = [], 0
    for o, i in layer_shapes(hidden):
        out.append((pos, pos + o * i, o, i))
        pos += o * i + o
    return out


@torch.no_grad()
def revive_dead_units(
    flat: Tensor,
    opt: torch.optim.Optimizer,
    hidden: Sequence[int],
    x: Tensor,
    gen: torch.Generator,
    dead_share: float | None = None,
) -> list[int]:
    """Revive the hidden units of each of the K networks that are inactive on all of ``x``.

    flat: (K, P) parameter of ``opt`` (modified in place); x: (K, M, 6 or 7) probe inputs;
    gen: CPU generator of the new weights. With ``dead_share``, a layer under which more than
    that share of the probe inputs finds every unit off (a dead region: the output is constant
    there and no weight gets a gradient from it) also has its least used unit (mean activation
    times the norm of its outgoing weights) re-drawn, with its bias set on those inputs so that
    it fires on half of them. Returns the number of units revived per network."""
    state = opt.state.get(flat, {})
    moments = [state[k] for k in ("exp_avg", "exp_avg_sq") if k in state]
    offs = _offsets(hidden)
    revived = [0] * flat.shape[0]
    for k in range(flat.shape[0]):
        h = x[k]
        for layer in range(len(offs) - 1):
            w_at, b_at, o, i = offs[layer]
            w = flat[k, w_at : w_at + o * i].view(o, i)
            pre = torch.addmm(flat[k, b_at : b_at + o], h, w.T)  # (M, o)
            dead = torch.nonzero(~(pre > 0).any(0)).flatten().tolist()
            nw_at, _, no, ni = offs[layer + 1]
            targets: list[tuple[int, Tensor | None]] = [(u, None) for u in dead]
            off = ~(pre > 0).any(1)  # probe rows under which every unit of the layer is off
            if dead_share is not None and float(off.float().mean()) > dead_share:
                if dead:  # aim the first dead unit at the dead region
                    targets[0] = (dead[0], off)
                else:  # re-draw the least used unit there
                    w_next = flat[k, nw_at : nw_at + no * ni].view(no, ni)
                    use = torch.relu(pre).mean(0) * w_next.norm(dim=0)
                    targets.append((int(use.argmin()), off))
            for u, rows in targets:
                a = math.sqrt(6.0 / (i + o))
                row = ((torch.rand(i, generator=gen) * 2 - 1) * a).to(flat)
                z = h @ row
                on = z if rows is None else z[rows]
                bias = -torch.quantile(on.float(), 0.5).to(flat)
                touched = [
                    torch.arange(w_at + u * i, w_at + (u + 1) * i),
                    torch.tensor([b_at + u]),
                    nw_at + torch.arange(no) * ni + u,
                ]
                flat[k, touched[0]] = row
                flat[k, touched[1]] = bias
                flat[k, touched[2]] = 0.0
                idx = torch.cat(touched).to(flat.device)
                for m in moments:
                    m[k, idx] = 0.0
                pre[:, u] = z + bias
                revived[k] += 1
            h = torch.relu(pre)
    return revived
