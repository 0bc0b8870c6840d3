"""Gaussian mixtures fitted with positive and negative samples (docs/method.md, 2-5).

Notation: U = {u_i} positive points (N_U), V = {v_j} negative points (N_V), lambda the
negative weight (``negative_weight``), rho the mass floor (``mass_floor``), c the covariance
cap (``covariance_cap``), kappa the trust region (``trust_region``); pi_k, mu_k, Sigma_k the
weights, means and full covariances of K components. The objective is
``L = (1/N_U) sum_i log p(u_i) - lambda (1/N_V) sum_j log p(v_j)``.
"""
from ._base import ConvergenceWarning
from ._gaussian import (Standardizer, floor_eigenvalues, log_gaussian_density,
                        precision_cholesky)
from ._match import match_components, symmetric_kl
from ._mstep import estimate_signed_parameters
from ._phase_bins import phase_bin_labels, phase_bin_mixture
from ._pnem import PNGaussianMixture
from ._pnkmeans import PNKMeans, initial_mixture, kmeans_plusplus, pn_kmeans

__all__ = [
    "ConvergenceWarning",
    "PNGaussianMixture",
    "PNKMeans",
    "Standardizer",
    "estimate_signed_parameters",
    "floor_eigenvalues",
    "initial_mixture",
    "kmeans_plusplus",
    "log_gaussian_density",
    "match_components",
    "phase_bin_labels",
    "phase_bin_mixture",
    "pn_kmeans",
    "precision_cholesky",
    "symmetric_kl",
]
