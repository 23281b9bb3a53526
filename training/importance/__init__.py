"""BRDF importance sampling for NBRDFs: exact samplers, fitted labels, a latent -> parameters
predictor, the JSON schema for renderers, a convergence benchmark and a Mitsuba 3 plugin."""
