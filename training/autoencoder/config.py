"""Configuration of the NBRDF autoencoder and its training run."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class AEConfig:
    """Everything that defines one autoencoder training run (stored in checkpoints/reports)."""

    latent_dim: int = 32
    """size of the latent code (paper: 32)"""
    encoder_hidden: tuple[int, ...] = (90, 90)
    """hidden widths of the encoder 675 -> ... -> latent"""
    decoder_hidden: tuple[int, ...] = (90, 90)
    """hidden widths of the decoder latent -> ... -> 675 (90, 90: 72,585 parameters, about
    107 NBRDFs; the paper's decoder is about 105 NBRDFs)"""
    encoder_input: str = "probes"
    """'probes' (default): the encoder reads the network's log f_r at ``n_probes`` fixed
    direction pairs (``training.autoencoder.model``), which does not depend on how the
    released networks' hidden units happen to be arranged; 'weights': the standardised weights
    themselves (the paper; test SSIM 0.85 against 0.98: docs/results.md, Autoencoder)"""
    n_probes: int = 512
    """direction pairs of the 'probes' encoder input"""
    nbrdf_hidden: tuple[int, ...] = (21, 21)
    """hidden widths of the encoded NBRDFs (675 weights for (21, 21))"""
    canonical: bool = True
    """bring input weights to the function-preserving canonical form first (hidden-unit scale
    and order, ``training.autoencoder.canonical``); False = raw weights as in the paper"""
    canonical_scale: bool = False
    """with ``canonical``: also normalise each hidden unit's incoming weights to unit norm
    (measured: training then collapses to one mean material, so off by default)"""
    loss: str = "image"
    """'image': MSE of gamma-tonemapped sphere renders (the paper); 'weights': MSE of the
    standardised weights (the baseline the paper reports as failing)"""
    relative_loss: bool = True
    """divide each material's image MSE by its target's mean squared value (+ 0.01), so dark
    materials count as much as bright ones (SSIM is averaged per material); False = the
    paper's plain MSE"""
    render_size: int = 64
    """sphere image side in pixels for the image loss"""
    light_theta_deg: float = 45.0
    """directional light inclination for the image loss (paper: 45 degrees, non-frontal)"""
    extra_light_phis_deg: tuple[float, ...] = ()
    """additional light azimuths (same inclination) rendered in the loss; empty = paper"""
    highlight_patch: int = 48
    """side in pixels of the highlight patch added to the image loss (0 = off, the paper):
    a window of a ``highlight_patch_render_size`` px render around the mirror highlight
    (``training.autoencoder.metrics.LitPixelLoss``), so the loss sees lobes narrower than a
    64 px pixel. Without it no decoded network has a Blinn-Phong exponent above about 475
    (``python -m benchmarks is-decoded-labels``; docs/results.md, Autoencoder)"""
    highlight_patch_render_size: int = 512
    """sphere image side of the render the highlight patch is cut from"""
    highlight_patch_weight: float = 0.1
    """weight of the highlight patch's (relative) MSE against the main view's"""
    epochs: int = 400
    """passes over the augmented training set"""
    batch_size: int = 60
    """materials per optimisation step"""
    lr: float = 2e-3
    """Adam learning rate (cosine-decayed to lr * lr_final_ratio)"""
    lr_final_ratio: float = 0.02
    """final learning rate as a fraction of ``lr``"""
    weight_decay: float = 1e-5
    """AdamW weight decay"""
    input_noise: float = 0.02
    """std of Gaussian noise added to the standardised encoder input (denoising, regulariser)"""
    mixup: float = 0.5
    """fraction of each batch replaced by blends (1 - u) w_i + u w_j, u ~ U(0, 1), of two
    training networks (in canonical form, where blends are meaningful), with targets rendered
    from the blend itself; blends brighter than 1.5 x their brighter parent are dropped"""
    grad_clip: float = 1.0
    """gradient-norm clip"""
    permutations: bool = True
    """augment training materials with the 6 RGB-channel permutations"""
    extra_data: bool = True
    """also train on the RGL and Nielsen materials (59 more networks; the MERL test split stays
    unseen)"""
    seed: int = 0
    """torch / numpy seed of the run"""
    threads: int = 1
    """torch CPU threads (1 is several times faster than 2 on the shared 2-core machine)"""
    checkpoint_every: int = 20
    """epochs between checkpoints"""
    eval_every: int = 20
    """epochs between test-set loss evaluations"""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> AEConfig:
        known = {k: v for k, v in d.items() if k in cls.__dataclass_fields__}
        for k in ("encoder_hidden", "decoder_hidden", "nbrdf_hidden", "extra_light_phis_deg"):
            if k in known:
                known[k] = tuple(known[k])
        return cls(**known)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.encoder_input not in ("weights", "probes"):
            raise ValueError(
                f"encoder_input must be 'weights' or 'probes', got {self.encoder_input!r}"
            )
        if self.loss not in ("image", "weights"):
            raise ValueError(f"loss must be 'image' or 'weights', got {self.loss!r}")
        for name in ("latent_dim", "epochs", "batch_size", "render_size", "threads", "n_probes"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr}")
        if not 0 <= int(self.highlight_patch) <= int(self.highlight_patch_render_size):
            raise ValueError(
                f"highlight_patch must be in [0, highlight_patch_render_size], "
                f"got {self.highlight_patch}"
            )
        if not self.highlight_patch_weight >= 0:
            raise ValueError(
                f"highlight_patch_weight must be >= 0, got {self.highlight_patch_weight}"
            )
