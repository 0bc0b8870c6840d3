"""The safeguarded signed M-step of PNEM (docs/method.md, 4.2-4.5), as pure functions.

Notation: positives u_i with weights a_i = 1/N_U, negatives v_j with b_j = -lambda/N_V;
responsibilities gamma_ik (positives) and eta_jk (negatives); N_k^+ = sum_i gamma_ik / N_U,
N_k^- = sum_j eta_jk / N_V; ubar_k, vbar_k and S_k^+, S_k^- the per-set weighted means and
scatters of component k. Write ``t_k = lambda_k N_k^- / N_k^+`` (the negative-to-positive
mass ratio actually used). The signed M-step is then, with ``d_k = ubar_k - vbar_k``,

    N_k   = N_k^+ (1 - t_k)
    mu_k  = (ubar_k - t_k vbar_k) / (1 - t_k)
    S_k   = (S_k^+ - t_k S_k^-) / (1 - t_k) - t_k / (1 - t_k)^2 d_k d_k^T

(the signed scatter about mu_k). With ``negative_covariance="positive_scatter"`` the
covariance is instead the positives' scatter about the signed mean,
``S_k = S_k^+ + (mu_k - ubar_k)(mu_k - ubar_k)^T`` (positive definite for every ``t_k``: the
covariance cap is not needed and not applied). Safeguards, in this order:

- mass floor: ``t_k <= 1 - rho``, i.e. ``lambda_k = min(lambda, (1 - rho) N_k^+ / N_k^-)``;
- covariance cap: the largest ``t_k`` with ``S_k >= c S_k^+`` (PSD order). Multiplying by
  ``(1 - t)^2``, the condition is ``M(t) = (1 - t)(1 - c + c t) S^+ - t (1 - t) S^- - t d d^T
  >= 0``; for ``0 < t < 1``, ``M(t) / (t (1 - t)) = ((1 - c)/t + c) S^+ - S^- - d d^T/(1 - t)``
  is non-increasing in the PSD order, so the admissible set is an interval ``[0, t*]`` and
  ``t*`` is found by **bisection** (52 halvings, vectorised over components, PSD tested by
  the smallest eigenvalue). It is a quadratic, not a generalised, eigenvalue problem, so we
  do not use a closed form;
- trust region: ``||mu_k - mu_k^0||`` in the Mahalanobis metric of the matched lambda = 0
  component ``<= kappa``; a projected mean adds ``(mu' - mu)(mu' - mu)^T`` to the scatter
  (the signed scatter about mu');
- a component with ``N_k^+ < POSITIVE_MASS_THRESHOLD`` keeps its mean and covariance;
- eigenvalue floor ``reg`` ("clip") or ``+ reg I`` ("add", scikit-learn's convention);
- weights ``pi_k = N_k / sum_l N_l``.

All statistics are computed in standardised coordinates.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from __future__ import annotations

import numpy as np

from ._gaussian import floor_eigenvalues

__all__ = ["POSITIVE_MASS_THRESHOLD", "estimate_signed_parameters", "gradient_mean_step",
           "largest_admissible_ratio", "project_into_trust_region", "weighted_moments"]

_EPS10 = 10 * np.finfo(float).eps
#: positive mass N_k^+ below which a component (or cluster) keeps its parameters
POSITIVE_MASS_THRESHOLD = 1e-8


# ----------------------------------------------------------------------- M-step estimators
def weighted_moments(X, resp):
    """Per-component mass, mean and scatter (about that mean) of one sample set.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    resp : ndarray of shape (n_samples, n_components)
        Non-negative weights (responsibilities or density weights).

    Returns
    -------
    mass : ndarray of shape (n_components,)
        ``(sum_i resp_ik + 10 eps) / n_samples`` (scikit-learn's ``10 eps`` guard).
    means : ndarray of shape (n_components, n_features)
    scatter : ndarray of shape (n_components, n_features, n_features)
        ``sum_i resp_ik (x_i - mean_k)(x_i - mean_k)^T / sum_i resp_ik``.
    """
    n_samples, n_features = X.shape
    counts = resp.sum(axis=0) + _EPS10
    means = (resp.T @ X) / counts[:, None]
    scatter = np.empty((resp.shape[1], n_features, n_features))
    for k in range(resp.shape[1]):
        diff = X - means[k]
        scatter[k] = (resp[:, k] * diff.T) @ diff / counts[k]
    return counts / n_samples, means, scatter


def _min_eig_ok(mats, scale):
    """Boolean (m,): smallest eigenvalue of each symmetric matrix >= -1e-12 * scale."""
    sym = 0.5 * (mats + np.swapaxes(mats, 1, 2))
    return np.linalg.eigvalsh(sym)[:, 0] >= -1e-12 * scale


def largest_admissible_ratio(t_max, scatter_pos, scatter_neg, d, cap, n_halvings=52):
    """Largest ``t in [0, t_max]`` with ``S(t) >= cap * S^+`` (see the module docstring).

    Parameters
    ----------
    t_max : ndarray of shape (m,)
        Upper bounds (from lambda and the mass floor), each < 1.
    scatter_pos, scatter_neg : ndarray of shape (m, F, F)
        ``S^+`` and ``S^-``.
    d : ndarray of shape (m, F)
        ``ubar - vbar``.
    cap : float
        ``c`` in [0, 1).
    n_halvings : int, default=52
        Bisection steps (the result is feasible, within ``t_max 2^-n_halvings`` of ``t*``).

    Returns
    -------
    t : ndarray of shape (m,)
    """
    dd = d[:, :, None] * d[:, None, :]
    scale = np.trace(scatter_pos, axis1=1, axis2=2) + np.einsum("mi,mi->m", d, d)

    def feasible(t):
        tt = t[:, None, None]
        m = (1 - tt) * (1 - cap + cap * tt) * scatter_pos - tt * (1 - tt) * scatter_neg - tt * dd
        return _min_eig_ok(m, scale)

    t = np.array(t_max, dtype=float)
    bad = ~feasible(t)
    if np.any(bad):
        lo = np.zeros(int(bad.sum()))
        hi = t[bad].copy()
        sp, sn, dd_b, sc = scatter_pos[bad], scatter_neg[bad], dd[bad], scale[bad]
        for _ in range(n_halvings):
            mid = 0.5 * (lo + hi)
            tt = mid[:, None, None]
            m = (1 - tt) * (1 - cap + cap * tt) * sp - tt * (1 - tt) * sn - tt * dd_b
            ok = _min_eig_ok(m, sc)
            lo = np.where(ok, mid, lo)
            hi = np.where(ok, hi, mid)
        t[bad] = lo
    return t


def project_into_trust_region(means, scatter, reference, trust_region):
    """Project means into ``||mu_k - mu_k^0||_{Sigma_k^0} <= kappa``; recentre the scatter.

    Parameters
    ----------
    means : ndarray of shape (K, F)
    scatter : ndarray of shape (K, F, F)
        Scatter (or covariance) about ``means``; a moved mean adds ``delta delta^T``.
    reference : tuple (means0 (K, F), prec_chol0 (K, F, F))
        The matched lambda = 0 components (precision Cholesky factors).
    trust_region : float
        kappa.

    Returns
    -------
    means, scatter : new arrays
    active : ndarray of bool, shape (K,)
        Components that were projected.
    """
    means0, prec0 = reference
    z = np.einsum("kf,kfg->kg", means - means0, prec0)
    dist = np.sqrt(np.einsum("kg,kg->k", z, z))
    active = dist > trust_region
    means, scatter = means.copy(), scatter.copy()
    if np.any(active):
        shrink = trust_region / dist[active]
        projected = means0[active] + shrink[:, None] * (means[active] - means0[active])
        delta = projected - means[active]
        scatter[active] += delta[:, :, None] * delta[:, None, :]
        means[active] = projected
    return means, scatter, active


def estimate_signed_parameters(U, resp_u, V, resp_v, negative_weight, *, mass_floor=0.5,
                               covariance_cap=0.25, reg=1e-6, reg_mode="clip",
                               previous=None, reference=None, trust_region=None,
                               negative_covariance="signed"):
    """The safeguarded signed M-step (pure function; see the module docstring).

    Parameters
    ----------
    U : ndarray of shape (n_pos, n_features)
    resp_u : ndarray of shape (n_pos, n_components)
        Responsibilities gamma of the positives.
    V : ndarray of shape (n_neg, n_features)
    resp_v : ndarray of shape (n_neg, n_components) or None
        Weights eta of the negatives (posterior responsibilities, or density weights).
    negative_weight : float
        lambda (0 or no negatives: the plain EM M-step).
    mass_floor : float, default=0.5
        rho.
    covariance_cap : float or None, default=0.25
        c; None disables the cap.
    reg : float, default=1e-6
    reg_mode : {"clip", "add"}, default="clip"
    previous : tuple (weights, means, covariances), optional
        Parameters kept by components without positive mass.
    reference : tuple (means0 (K, F), prec_chol0 (K, F, F)), optional
        Matched lambda = 0 components for the trust region.
    trust_region : float or None
        kappa; used only with ``reference``.
    negative_covariance : {"signed", "positive_scatter"}, default="signed"
        Covariance of a pushed component: the signed scatter ``S_k`` about ``mu_k`` (with the
        covariance cap), or the positives' scatter about it,
        ``S_k^+ + (mu_k - ubar_k)(mu_k - ubar_k)^T``, which is ``>= S_k^+`` whatever ``t_k``
        (so the cap never binds and is skipped).

    Returns
    -------
    (weights, means, covariances) : tuple of ndarrays of shapes (K,), (K, F), (K, F, F)
    info : dict
        ``negative_weights`` lambda_k (K,), ``ratio`` t_k (K,), ``cap_active`` (K,) bool,
        ``trust_active`` (K,) bool, ``positive_mass`` N_k^+ (K,), ``scatter_pos`` S_k^+,
        ``signed_scatter`` S_k before the floor.
    """
    n_components = resp_u.shape[1]
    n_features = U.shape[1]
    pos_mass, ubar, s_pos = weighted_moments(U, resp_u)
    active = pos_mass >= POSITIVE_MASS_THRESHOLD
    t = np.zeros(n_components)
    cap_active = np.zeros(n_components, dtype=bool)
    trust_active = np.zeros(n_components, dtype=bool)
    means, scatter = ubar, s_pos.copy()
    lam_k = np.zeros(n_components)
    if negative_weight > 0 and V.shape[0] and resp_v is not None:
        neg_mass, vbar, s_neg = weighted_moments(V, resp_v)
        neg_mass = neg_mass - _EPS10 / V.shape[0]          # no guard on the negative side
        t = np.where(active, negative_weight * neg_mass / pos_mass, 0.0)
        t = np.minimum(t, 1.0 - mass_floor)
        d = ubar - vbar
        signed = negative_covariance == "signed"
        if covariance_cap is not None and signed:
            pushed = t > 0
            if np.any(pushed):
                t_cap = largest_admissible_ratio(t[pushed], s_pos[pushed], s_neg[pushed],
                                                 d[pushed], covariance_cap)
                cap_active[pushed] = t_cap < t[pushed]
                t[pushed] = t_cap
        one_t = 1.0 - t
        means = (ubar - t[:, None] * vbar) / one_t[:, None]
        if signed:
            scatter = ((s_pos - t[:, None, None] * s_neg) / one_t[:, None, None]
                       - (t / one_t ** 2)[:, None, None] * d[:, :, None] * d[:, None, :])
        with np.errstate(divide="ignore", invalid="ignore"):
            lam_k = np.where(neg_mass > 0, t * pos_mass / neg_mass, negative_weight)
        if reference is not None and trust_region is not None:
            means, scatter, trust_active = project_into_trust_region(means, scatter, reference,
                                                                     trust_region)
        if not signed:
            # the positives' scatter about the (projected) mean
            off = means - ubar
            scatter = s_pos + off[:, :, None] * off[:, None, :]
    mass = pos_mass * (1.0 - t)
    signed_scatter = scatter.copy()
    if reg_mode == "clip":
        covariances = floor_eigenvalues(scatter, reg)
    else:
        covariances = scatter + reg * np.eye(n_features)
    if previous is not None and not np.all(active):
        means = means.copy()
        means[~active] = previous[1][~active]
        covariances[~active] = previous[2][~active]
    weights = mass / mass.sum()
    info = dict(negative_weights=lam_k, ratio=t, cap_active=cap_active,
                trust_active=trust_active, positive_mass=pos_mass, scatter_pos=s_pos,
                signed_scatter=signed_scatter)
    return (weights, means, covariances), info


def gradient_mean_step(U, resp_u, V, resp_v, negative_weight, means, *, reference=None,
                       trust_region=None):
    """Means moved along the preconditioned gradient of L (the fallback of a stalled step).

    With the true signed weights (no cap), the gradient of
    ``L = mean_i log p(u_i) - lambda mean_j log p(v_j)`` with respect to ``mu_k`` is
    ``Sigma_k^-1 r_k`` with the signed residual
    ``r_k = (1/N_U) sum_i gamma_ik (u_i - mu_k) - (lambda/N_V) sum_j eta_jk (v_j - mu_k)``.
    The step ``d_k = r_k / N_k^+`` (preconditioner ``Sigma_k / N_k^+``, positive definite) is
    therefore an ascent direction of L whatever the safeguards did to the M-step; at
    lambda = 0 it is exactly EM's mean update. Weights and covariances are left unchanged;
    the moved means are projected into the trust region when one is given (a convex set, so
    the line search between two feasible points stays feasible). Components without positive
    mass (``N_k^+ < POSITIVE_MASS_THRESHOLD``) do not move.

    Parameters
    ----------
    U, V : ndarray of shape (n_pos, F), (n_neg, F)
    resp_u, resp_v : ndarray of shape (n_pos, K), (n_neg, K)
        Posterior responsibilities at the current parameters.
    negative_weight : float
    means : ndarray of shape (K, F)
        Current means.
    reference, trust_region : see :func:`project_into_trust_region`.

    Returns
    -------
    ndarray of shape (K, F)
    """
    n_u = U.shape[0]
    pos_mass = resp_u.sum(axis=0) / n_u
    residual = (resp_u.T @ U) / n_u - pos_mass[:, None] * means
    if V.shape[0] and negative_weight > 0:
        n_v = V.shape[0]
        neg_mass = resp_v.sum(axis=0) / n_v
        residual -= negative_weight * ((resp_v.T @ V) / n_v - neg_mass[:, None] * means)
    active = pos_mass >= POSITIVE_MASS_THRESHOLD
    step = np.zeros_like(means)
    step[active] = residual[active] / pos_mass[active, None]
    moved = means + step
    if reference is not None and trust_region is not None:
        zero = np.zeros((means.shape[0],) + (means.shape[1],) * 2)
        moved, _, _ = project_into_trust_region(moved, zero, reference, trust_region)
    return moved
