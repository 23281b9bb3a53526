"""Dead-unit revival (training.fit.revive): dead units come back, the output does not change at
that moment, Adam forgets the touched weights, and a fit with revival ends with no dead unit."""

import torch

from training.fit.revive import revive_dead_units
from training.fit.train import init_flat
from training.model import batched_raw, unflatten


def _alive(flat, hidden, x):
    """Per hidden layer, the units active on at least one row of x (K, M, 6)."""
    out, h = [], x
    layers = unflatten(flat, hidden)
    for w, b in layers[:-1]:
        h = torch.relu(torch.baddbmm(b[:, None, :], h, w.transpose(1, 2)))
        out.append((h > 0).any(1))  # (K, width)
    return out


def test_revive_brings_back_dead_units_without_changing_the_output():
    hidden = (21, 21)
    gen = torch.Generator().manual_seed(3)
    x = torch.randn(2, 4096, 6, generator=gen)
    flat = torch.nn.Parameter(init_flat(2, hidden, "glorot", 5))
    pos_b1 = 21 * 6  # flat layout: W1 (21, 6), b1, W2 (21, 21), b2, W3, b3
    pos_b2 = 21 * 6 + 21 + 21 * 21
    with torch.no_grad():  # kill units 2 and 7 of layer 1 and unit 4 of layer 2 in network 1
        flat.data[1, pos_b1 + 2] = flat.data[1, pos_b1 + 7] = flat.data[1, pos_b2 + 4] = -1e3
    opt = torch.optim.Adam([flat], lr=1e-3)
    flat.grad = torch.ones_like(flat)
    opt.step()
    with torch.no_grad():  # undo the step so the dead units stay dead, keep Adam's moments
        flat.data[1, pos_b1 + 2] = flat.data[1, pos_b1 + 7] = flat.data[1, pos_b2 + 4] = -1e3
    before_alive = _alive(flat.detach(), hidden, x)
    assert not before_alive[0][1, 2] and not before_alive[0][1, 7] and not before_alive[1][1, 4]
    assert before_alive[0][0].all()
    raw_before = batched_raw(unflatten(flat.detach(), hidden), x)
    net0_before = flat.detach()[0].clone()

    revived = revive_dead_units(flat, opt, hidden, x, torch.Generator().manual_seed(0))

    assert revived[1] >= 3
    alive = _alive(flat.detach(), hidden, x)
    assert alive[0][1].all() and alive[1][1].all()
    torch.testing.assert_close(batched_raw(unflatten(flat.detach(), hidden), x), raw_before)
    assert revived[0] == 0 and torch.equal(flat.detach()[0], net0_before)  # nothing dead there
    state = opt.state[flat]
    assert float(state["exp_avg"][1, pos_b1 + 2]) == 0.0
    assert float(state["exp_avg_sq"][1, pos_b2 + 4]) == 0.0
    assert float(state["exp_avg"][1, 0]) != 0.0  # untouched weights keep their moments


def test_revived_unit_is_active_on_about_half_of_the_probe():
    hidden = (8,)
    gen = torch.Generator().manual_seed(1)
    x = torch.randn(1, 5000, 6, generator=gen)
    flat = torch.nn.Parameter(init_flat(1, hidden, "glorot", 2))
    with torch.no_grad():
        flat.data[0, 8 * 6 + 3] = -1e3  # bias of unit 3
    opt = torch.optim.Adam([flat], lr=1e-3)
    assert revive_dead_units(flat, opt, hidden, x, torch.Generator().manual_seed(4)) == [1]
    w, b = unflatten(flat.detach(), hidden)[0]
    share = float((x[0] @ w[0, 3] + b[0, 3] > 0).float().mean())
    assert 0.45 < share < 0.55


def test_dim_rule_turns_revival_on_for_dim_materials_only():
    import dataclasses

    from training.analytic import parse_spec
    from training.fit.config import FitConfig
    from training.fit.dataset import build_training_set
    from training.fit.run import dim_rule

    cfg = FitConfig(lr=2e-2, revive_until=None, dim_threshold=2e-3)  # the rule of 12-18
    dim = build_training_set(parse_spec("lambert:albedo=0.002"), 2000, seed=0)
    bright = build_training_set(parse_spec("lambert:albedo=0.5"), 2000, seed=0)
    used, info = dim_rule(cfg, dim)
    assert info["dim"] and used.lr == cfg.dim_lr and used.revive_until == cfg.dim_revive_until
    used, info = dim_rule(cfg, bright)
    assert not info["dim"] and used.lr == cfg.lr and used.revive_until is None
    used, _ = dim_rule(FitConfig(**{**cfg.to_dict(), "dim_revive_until": None}), dim)
    assert used.revive_until is None
    used, info = dim_rule(FitConfig(), dim)  # today's default: the lr and the haze weight
    assert info["dim"] and info["median_f_cos"] < 1e-3
    d = FitConfig()
    assert used == dataclasses.replace(d, lr=d.dim_lr, haze_weight=d.dim_haze_weight)
    assert (used.lr, used.haze_weight, d.lr, d.haze_weight) == (5e-3, 2.0, 1e-2, 0.5)
    used, info = dim_rule(FitConfig(), bright)
    assert not info["dim"] and used == FitConfig()


def test_fit_with_revival_brings_back_units_killed_in_the_init():
    from training.analytic import parse_spec
    from training.fit.config import FitConfig
    from training.fit.run import sets_for
    from training.fit.train import fit_sets

    cfg = FitConfig(
        samples=4096, holdout=2048, max_epochs=3, batch_size=512, progress=False, revive_until=1.0
    )
    train, held = sets_for(parse_spec("ggx:alpha=0.2,kd=0.3/0.2/0.1,ks=0.5"), cfg)
    init = init_flat(1, cfg.hidden, cfg.init, 0)
    pos_b2 = 21 * 6 + 21 + 21 * 21
    init[0, pos_b2 + 0 : pos_b2 + 5] = -1e3  # five second-layer units dead from the start
    off = fit_sets([train], [held], FitConfig(**{**cfg.to_dict(), "revive_until": None}), init)
    on = fit_sets([train], [held], cfg, init)
    assert off.revived == [0] and on.revived[0] >= 5
    assert on.history[0]["revived"][0] >= 5
    hx = held.x[None]
    alive_off, alive_on = (_alive(r.flat, cfg.hidden, hx)[1][0] for r in (off, on))
    assert not alive_off[:5].any()
    assert alive_on.sum() > alive_off.sum()
