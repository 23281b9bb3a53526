"""``FitConfig``: every knob of an NBRDF fit, with the recommended recipe as defaults, and
``PAPER_RECIPE``, the recipe of Sztrajman et al. 2021 (Adam, lr 5e-4, batch 512, 100 epochs)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, get_args

if TYPE_CHECKING:  # training.fit.sampling imports numpy; this module stays light for the CLI
    from training.fit.sampling import Sampling

Schedule = Literal["constant", "onecycle", "cosine"]
SCHEDULES: tuple[Schedule, ...] = get_args(Schedule)
Init = Literal["torch", "glorot"]
INITS: tuple[Init, ...] = get_args(Init)


@dataclass
class FitConfig:
    sampling: Sampling = "rusinkiewicz"
    """'rusinkiewicz' (uniform Rusinkiewicz angles, the paper's adaptive sampling; the default:
    it has the better MAE, environment-lit SSIM, Eq. 1 loss and mean SSIM over the five RGL
    measurements at every seed measured, docs/results.md, Fitting), 'hemisphere' (wi, wo
    uniform in solid angle: better directionally lit SSIM, worse under the environment) or
    'mixed' (half of each)"""
    haze_eps: float | None = 1e-4
    """None: the loss is the paper's Eq. 1 alone. A value eps adds the "haze term"
    haze_weight * mean |log(eps + f_true cos) - log(eps + f_pred cos)|, which weighs relative
    errors of dim values (the diffuse haze that decides SSIM after gamma 2.2) more. eps 1e-4
    reaches down to the values where SSIM is lost, largely where the reference is exactly 0
    (docs/results.md, MERL-format proxy)"""
    haze_weight: float = 0.5
    """weight of the haze term. With eps 1e-4 a larger weight crowds out the specular lobe
    (glossy fits lose environment-lit SSIM to the released fits): docs/results.md, "Haze
    weight". Dim materials use ``dim_haze_weight``"""
    haze_start: float = 0.3
    """the haze term is off for this fraction of max_epochs (Eq. 1 alone first catches the
    specular peak), then ramps up linearly over the next 0.2; held-out always uses full weight"""
    samples: int = 800_000
    """training direction pairs (the paper: 8e5; anisotropic fits: use 5x)"""
    holdout: int = 50_000
    """fresh held-out pairs (another seed) for early stopping and the report"""
    hidden: tuple[int, ...] = (21, 21)
    """hidden layer widths; (21, 21) is the paper's 675-weight network"""
    anisotropic: bool = False
    """keep phi_h in the network input and sample it ("hd6-aniso")"""
    max_epochs: int = 60
    """upper bound on passes over the training set"""
    batch_size: int = 8192
    """pairs per optimiser step (a step of 8192 pairs costs about 4 times one of 512 on 2 CPU
    cores: docs/results.md, Fitting speed)"""
    lr: float = 1e-2
    """Adam learning rate (the peak rate for 'onecycle'). With revival and eps 1e-4, 1e-2 beat
    5e-3 on the RGL measurements (9 of 10 fits, seeds 0 and 1) and 2e-2 on all 5"""
    dim_threshold: float | None = 2e-3
    """the dim-material rule of ``nbrdf fit`` / ``fit-batch``: when the median over the training
    pairs of f_true cos theta_i (mean of RGB) is below this, the fit uses ``dim_lr``,
    ``dim_revive_until``, ``dim_haze_eps`` and ``dim_haze_weight`` instead of ``lr``,
    ``revive_until``, ``haze_eps`` and ``haze_weight``. Dark materials (MERL's near-mirrors, dark
    metals and metallic paints: the 18 MERL medians below 2e-3 lie in 3e-5 to 1.8e-3, the next is
    2.5e-3; RGL's measurements 2.8e-3 and up on Rusinkiewicz pairs, two car paints below it on
    hemisphere pairs) lose their dim diffuse haze at the bright materials' peak rate: at lr 1e-2, 16
    of the 18 dim MERL refits scored lower than at 5e-3 (chrome 0.9932 vs 0.9979,
    color-changing-paint1 0.9873 vs 0.9987). None: off (the paper recipe, or an explicit ``--lr``)
    """
    dim_lr: float = 5e-3
    """the peak learning rate of dim materials (see ``dim_threshold``)"""
    dim_revive_until: float | None = 0.8
    """dim materials' ``revive_until`` (see ``dim_threshold``; the default equals
    ``revive_until``). None: keep ``revive_until``"""
    dim_haze_eps: float | None = 1e-4
    """dim materials' ``haze_eps`` when the haze term is on (see ``dim_threshold``; the default
    equals ``haze_eps``). None: keep ``haze_eps``"""
    dim_haze_weight: float | None = 2.0
    """dim materials' ``haze_weight`` (see ``dim_threshold``): their haze is the image, and at
    0.5 the near-mirrors chrome-steel and black-obsidian scored 0.003 to 0.006 lower in the MERL
    proxy. None: keep ``haze_weight``"""
    adam_beta2: float = 0.99
    """Adam's second-moment decay (beta1 stays 0.9); 0.99 rather than the usual 0.999 lets the
    large-batch one-cycle recipe take its high peak rate"""
    schedule: Schedule = "onecycle"
    """learning-rate schedule over max_epochs: 'constant', 'onecycle' or 'cosine'"""
    patience: int | None = None
    """stop after this many epochs without a held-out improvement of min_delta (None: never)"""
    min_delta: float = 1e-3
    """relative held-out improvement that counts for patience"""
    target_loss: float | None = None
    """stop as soon as the held-out loss is at or below this (for time-to-accuracy runs)"""
    time_limit: float | None = None
    """stop after this many seconds of training (None: no limit)"""
    init: Init = "glorot"
    """weight init: 'torch' (Kaiming-uniform, nn.Linear default) or 'glorot' (Keras default,
    zero biases)"""
    straight_through: bool = True
    """train through the output clamp: the forward value stays max(exp(x) - 1, 0), but the
    gradient is that of exp(x) - 1 everywhere, so an output channel whose pre-activation is
    negative on every pair (dead at init or during training: zero gradient, stuck at f = 0)
    still learns. Small networks need it: with seed 0 and the 'torch' init, the (w, w)
    networks of widths 4 to 16 start with an output channel dead on > 99 % of pairs"""
    revive_until: float | None = 0.8
    """revive dead hidden units (``training.fit.revive``) after every epoch that ends within
    this fraction of max_epochs (None: never); a unit is dead when it is zero on all of the
    first ``revive_probe`` held-out inputs. Without it, dark materials' fits lose up to 13 of
    the 21 second-layer units, or every unit over the haze region, which then stays a constant
    (black-obsidian in the MERL-format proxy)"""
    revive_dead_share: float | None = 0.01
    """with revival on, also re-draw one unit of a layer under which more than this share of
    the probe inputs finds every unit off (``training.fit.revive``; None: only dead units)"""
    revive_probe: int = 8192
    """held-out inputs on which a unit must be zero to count as dead"""
    seed: int = 0
    """seeds the samples, the held-out set, the init and the batch order"""
    device: str = "cpu"
    """torch device for training ('cpu', 'cuda', ...)"""
    threads: int = 2
    """torch CPU threads (the project's machines have 2 cores)"""
    progress: bool = True
    """show a tqdm progress bar with the loss"""
    extra: dict = field(default_factory=dict)
    """free-form notes copied into the report"""

    def validate(self) -> FitConfig:
        from training.fit.sampling import SAMPLINGS

        def need(ok: bool, msg: str) -> None:
            if not ok:
                raise ValueError(msg)

        need(self.sampling in SAMPLINGS, f"sampling must be one of {SAMPLINGS}")
        need(16 <= self.samples <= 50_000_000, "samples must be in [16, 5e7]")
        need(16 <= self.holdout <= 5_000_000, "holdout must be in [16, 5e6]")
        need(
            1 <= len(self.hidden) <= 4 and all(1 <= h <= 512 for h in self.hidden),
            "hidden: 1 to 4 layers of width 1..512",
        )
        need(1 <= self.max_epochs <= 10_000, "max_epochs must be in [1, 10000]")
        need(1 <= self.batch_size <= 10_000_000, "batch_size must be in [1, 1e7]")
        need(0 < self.lr < 10, "lr must be in (0, 10)")
        need(0 < self.dim_lr < 10, "dim_lr must be in (0, 10)")
        need(
            self.dim_revive_until is None or 0 < self.dim_revive_until <= 1,
            "dim_revive_until must be in (0, 1] or None",
        )
        need(
            self.dim_threshold is None or 0 < self.dim_threshold <= 1,
            "dim_threshold must be in (0, 1] or None",
        )
        need(
            self.dim_haze_eps is None or 1e-8 <= self.dim_haze_eps <= 1.0,
            "dim_haze_eps must be in [1e-8, 1] or None",
        )
        need(0 < self.adam_beta2 < 1, "adam_beta2 must be in (0, 1)")
        need(self.haze_eps is None or 1e-8 <= self.haze_eps <= 1.0, "haze_eps: [1e-8, 1]")
        need(0 <= self.haze_weight <= 100, "haze_weight must be in [0, 100]")
        need(
            self.dim_haze_weight is None or 0 <= self.dim_haze_weight <= 100,
            "dim_haze_weight must be in [0, 100] or None",
        )
        need(self.schedule in SCHEDULES, f"schedule must be one of {SCHEDULES}")
        need(self.init in INITS, f"init must be one of {INITS}")
        need(self.patience is None or self.patience >= 1, "patience must be >= 1 or None")
        need(
            self.revive_until is None or 0 < self.revive_until <= 1,
            "revive_until must be in (0, 1] or None",
        )
        need(
            self.revive_dead_share is None or 0 < self.revive_dead_share < 1,
            "revive_dead_share must be in (0, 1) or None",
        )
        need(16 <= self.revive_probe <= 1_000_000, "revive_probe must be in [16, 1e6]")
        need(1 <= self.threads <= 64, "threads must be in [1, 64]")
        return self

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


PAPER_RECIPE = dict(
    sampling="rusinkiewicz",
    haze_eps=None,
    batch_size=512,
    lr=5e-4,
    adam_beta2=0.999,
    schedule="constant",
    max_epochs=100,
    patience=None,
    init="glorot",
    straight_through=False,
    revive_until=None,
    dim_threshold=None,
)
"""Sztrajman et al. 2021: Rusinkiewicz sampling, Eq. 1, Adam, lr 5e-4, batch 512, 100 epochs,
Keras init, no early stop."""


def paper_config(**overrides) -> FitConfig:
    return FitConfig(**{**PAPER_RECIPE, **overrides})
