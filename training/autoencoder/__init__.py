"""The NBRDF autoencoder (Sztrajman et al. 2021, section 3.2): 675 flat weights -> 32-D latent
-> 675 weights, trained with an image loss on differentiable sphere renders.

Modules: ``config`` (AEConfig), ``model`` (NBRDFAutoencoder), ``data`` (split, loading, RGB
permutations), ``metrics`` (renderer, loss, image metrics), ``train`` (Trainer, checkpoints),
``evaluate`` (Table 2 vs PCA), ``albedo`` (Monte Carlo albedo, physical check), ``stability``,
``bundle_build`` (the default bundle). Import the submodules directly (torch is heavy).
"""
