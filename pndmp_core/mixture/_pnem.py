"""PNEM: EM with negative demonstrations (spec section 4); EM is ``negative_weight=0``.

Notation: positives u_i with weights a_i = 1/N_U, negatives v_j with b_j = -lambda/N_V;
responsibilities gamma_ik (positives) and eta_jk (negatives); N_k^+ = sum_i gamma_ik / N_U,
N_k^- = sum_j eta_jk / N_V; ubar_k, vbar_k and S_k^+, S_k^- the per-set weighted means and
scatters of component k. Write ``t_k = lambda_k N_k^- / N_k^+`` (the negative-to-positive
mass ratio actually used). The signed M-step is then, with ``d_k = ubar_k - vbar_k``,

    N_k   = N_k^+ (1 - t_k)
    mu_k  = (ubar_k - t_k vbar_k) / (1 - t_k)
    S_k   = (S_k^+ - t_k S_k^-) / (1 - t_k) - t_k / (1 - t_k)^2 d_k d_k^T

(the signed scatter about mu_k). Safeguards, in this order:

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

import numbers

import numpy as np

from .._validation import check_option, check_scalar
from ._base import _BaseMixture, _evaluate, check_given_parameters
from ._gaussian import floor_eigenvalues, precision_cholesky
from ._match import match_components
from ._pnkmeans import POSITIVE_MASS_THRESHOLD, initial_mixture, pn_kmeans

__all__ = ["PNGaussianMixture", "estimate_signed_parameters", "largest_admissible_ratio",
           "weighted_moments"]

_EPS10 = 10 * np.finfo(float).eps
#: inner iterations of the density-weighted (MM) variant per outer iteration
MM_INNER_ITER = 5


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


def estimate_signed_parameters(U, resp_u, V, resp_v, negative_weight, *, mass_floor=0.5,
                               covariance_cap=0.25, reg=1e-6, reg_mode="clip",
                               previous=None, reference=None, trust_region=None):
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
        if covariance_cap is not None:
            pushed = t > 0
            if np.any(pushed):
                t_cap = largest_admissible_ratio(t[pushed], s_pos[pushed], s_neg[pushed],
                                                 d[pushed], covariance_cap)
                cap_active[pushed] = t_cap < t[pushed]
                t[pushed] = t_cap
        one_t = 1.0 - t
        means = (ubar - t[:, None] * vbar) / one_t[:, None]
        scatter = ((s_pos - t[:, None, None] * s_neg) / one_t[:, None, None]
                   - (t / one_t ** 2)[:, None, None] * d[:, :, None] * d[:, None, :])
        with np.errstate(divide="ignore", invalid="ignore"):
            lam_k = np.where(neg_mass > 0, t * pos_mass / neg_mass, negative_weight)
        if reference is not None and trust_region is not None:
            means0, prec0 = reference
            z = np.einsum("kf,kfg->kg", means - means0, prec0)
            dist = np.sqrt(np.einsum("kg,kg->k", z, z))
            trust_active = dist > trust_region
            if np.any(trust_active):
                shrink = trust_region / dist[trust_active]
                projected = means0[trust_active] + shrink[:, None] * (
                    means[trust_active] - means0[trust_active])
                delta = projected - means[trust_active]
                scatter[trust_active] += delta[:, :, None] * delta[:, None, :]
                means = means.copy()
                means[trust_active] = projected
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


# ----------------------------------------------------------------------- the estimator
_OPTIONS = dict(init=("pnkmeans", "kmeans", "given"),
                negative_weighting=("posterior", "density"),
                reg_mode=("clip", "add"))


class PNGaussianMixture(_BaseMixture):
    """Gaussian mixture fitted by PNEM: maximum likelihood on positives, pushed off negatives.

    Maximises ``L(theta) = mean_i log p(u_i) - lambda mean_j log p(v_j)`` (spec 3) by the
    safeguarded signed EM of spec 4, with monotone acceptance and backtracking. With
    ``negative_weight=0`` (or no negatives) it is EM and its iterates are scikit-learn's
    ``GaussianMixture(covariance_type="full")`` iterates under the same regularisation.

    Parameters
    ----------
    n_components : int, default=1
        K.
    negative_weight : float, default=0.0
        lambda in [0, 1).
    mass_floor : float, default=0.5
        rho in (0, 1]: ``N_k >= rho N_k^+``.
    covariance_cap : float or None, default=0.25
        c in [0, 1): ``S_k >= c S_k^+``; None disables the cap (the prototype's behaviour).
    trust_region : float or None, default=3.0
        kappa > 0, in lambda = 0 standard deviations (Mahalanobis); None disables it. Only
        active when ``negative_weight > 0`` and negatives exist.
    negative_weighting : {"posterior", "density"}, default="posterior"
        Weights of the negatives in the M-step: E-step posteriors, or the MM variant's
        density weights ``pi_k N_k(v) / p_old(v)`` (up to ``MM_INNER_ITER`` signed updates
        per iteration, each accepted only if the minorising surrogate increases).
    reg : float, default=1e-6
        Eigenvalue floor (standardised units, or data units with ``standardize=False``).
    reg_mode : {"clip", "add"}, default="clip"
        "clip": eigenvalues clipped at ``reg``; "add": ``reg`` added to the diagonal
        (scikit-learn's ``reg_covar``).
    tol : float, default=1e-6
        Stop when the accepted improvement of L is below tol (absolute, L is per-sample).
    max_iter : int, default=100
    init : {"pnkmeans", "kmeans", "given"}, default="pnkmeans"
        PNKmeans on positives and negatives (lambda, rho as here), plain k-means on the
        positives, or the given ``*_init`` parameters (any ``*_init`` implies "given").
    random_state : None, int or numpy Generator
        Seed of the k-means++ draw.
    warm_start : bool, default=False
        Start the next ``fit`` from the current parameters.
    weights_init, means_init, covariances_init : array-like, optional
        Initial parameters in data units, shapes (K,), (K, F), (K, F, F).
    trust_region_reference : tuple (weights, means, covariances), optional
        The lambda = 0 mixture in data units; default: an internal EM fit from the same
        initialisation.
    standardize : bool, default=True
        Fit in the standardised coordinates of the positives (centre and scale per feature);
        False fits in data coordinates (then ``reg`` is in data units).
    verbose : int, default=0
        Log every iteration at INFO level when > 0 (DEBUG otherwise).

    Attributes
    ----------
    weights_ : ndarray of shape (n_components,)
    means_ : ndarray of shape (n_components, n_features)
        Data units.
    covariances_ : ndarray of shape (n_components, n_features, n_features)
        Data units.
    center_, scale_ : ndarray of shape (n_features,)
        The standardiser (zeros and ones with ``standardize=False``).
    objective_history_ : list of float
        L at the initial parameters and after every accepted iteration, in standardised
        coordinates (length ``n_iter_ + 1``); non-decreasing.
    lower_bound_ : float
        The last entry of ``objective_history_``.
    n_iter_ : int
        Accepted iterations.
    converged_ : bool
    stalled_ : bool
        No backtracking step down to 2^-30 kept L from decreasing (a cap made the M-step a
        descent direction); the fit stopped there, not converged.
    n_backtracks_ : int
        Backtracking halvings over the fit.
    init_n_iter_ : int
        Iterations of the (PN)Kmeans initialisation (0 for given parameters).
    init_cycled_ : bool
        The PNKmeans initialisation stopped on an assignment cycle.
    effective_negative_weight_ : float
        lambda used (0 when no negatives were given).
    cap_engaged_ : int
        Component-iterations where the covariance cap lowered lambda_k (accepted or not).
    trust_engaged_ : int
        Component-iterations where the trust region projected a mean.

    See Also
    --------
    pndmp_core.mixture.PNKMeans : the initialisation.
    pndmp_core.gmr.gmr_predict : regression with the fitted mixture.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = np.concatenate([rng.normal(-2, 1, (100, 2)), rng.normal(2, 1, (100, 2))])
    >>> model = PNGaussianMixture(2, random_state=0).fit(X)
    >>> bool(model.converged_), model.means_.shape
    (True, (2, 2))
    """

    def __init__(self, n_components=1, *, negative_weight=0.0, mass_floor=0.5,
                 covariance_cap=0.25, trust_region=3.0, negative_weighting="posterior",
                 reg=1e-6, reg_mode="clip", tol=1e-6, max_iter=100, init="pnkmeans",
                 random_state=None, warm_start=False, weights_init=None, means_init=None,
                 covariances_init=None, trust_region_reference=None, standardize=True,
                 verbose=0):
        self.n_components = n_components
        self.negative_weight = negative_weight
        self.mass_floor = mass_floor
        self.covariance_cap = covariance_cap
        self.trust_region = trust_region
        self.negative_weighting = negative_weighting
        self.reg = reg
        self.reg_mode = reg_mode
        self.tol = tol
        self.max_iter = max_iter
        self.init = init
        self.random_state = random_state
        self.warm_start = warm_start
        self.weights_init = weights_init
        self.means_init = means_init
        self.covariances_init = covariances_init
        self.trust_region_reference = trust_region_reference
        self.standardize = standardize
        self.verbose = verbose

    # ------------------------------------------------------------------ validation
    def _check_hyperparameters(self):
        check_scalar(self.n_components, "n_components", kind=numbers.Integral, low=1)
        check_scalar(self.negative_weight, "negative_weight", low=0.0, high=1.0,
                     high_closed=False)
        check_scalar(self.mass_floor, "mass_floor", low=0.0, high=1.0, low_closed=False)
        check_scalar(self.covariance_cap, "covariance_cap", low=0.0, high=1.0,
                     high_closed=False, allow_none=True)
        check_scalar(self.trust_region, "trust_region", low=0.0, low_closed=False,
                     allow_none=True)
        check_scalar(self.reg, "reg", low=0.0)
        check_scalar(self.tol, "tol", low=0.0)
        check_scalar(self.max_iter, "max_iter", kind=numbers.Integral, low=1)
        for name, options in _OPTIONS.items():
            check_option(getattr(self, name), name, options)
        given = [n for n in ("weights_init", "means_init", "covariances_init")
                 if getattr(self, n) is not None]
        if given and len(given) < 3:
            raise ValueError(
                "weights_init, means_init and covariances_init must be given together, "
                f"got only {', '.join(given)}."
            )
        if self.init == "given" and not given:
            raise ValueError(
                "init='given' requires weights_init, means_init and covariances_init."
            )

    # ------------------------------------------------------------------ hooks
    def _initial_parameters(self, U, V, negative_weight, std, rng):
        n_features = U.shape[1]
        if self.warm_start and hasattr(self, "weights_"):
            if self.means_.shape != (self.n_components, n_features):
                raise ValueError(
                    f"warm_start needs the fitted shape {(self.n_components, n_features)}, "
                    f"got means_ of shape {self.means_.shape}."
                )
            return std.params_to_standard(self.weights_, self.means_, self.covariances_), {}
        if self.weights_init is not None:
            w, m, c = check_given_parameters(self.weights_init, self.means_init,
                                             self.covariances_init, self.n_components,
                                             n_features, "")
            return std.params_to_standard(w, m, c), {}
        lam = negative_weight if self.init == "pnkmeans" else 0.0
        res = pn_kmeans(U, V if lam > 0 else None, self.n_components, negative_weight=lam,
                        mass_floor=self.mass_floor, random_state=rng)
        params = initial_mixture(U, V, res["labels_pos"], res["labels_neg"], res["centres"],
                                 lam, self.mass_floor, self.reg)
        return params, dict(n_iter=res["n_iter"], cycled=res["cycled"])

    def _prepare(self, U, V, negative_weight, params0, std):
        self.cap_engaged_ = 0
        self.trust_engaged_ = 0
        if negative_weight == 0 or self.trust_region is None:
            return dict(reference=None)
        if self.trust_region_reference is not None:
            ref = check_given_parameters(*self.trust_region_reference, self.n_components,
                                         U.shape[1], "trust_region_reference ")
            ref = std.params_to_standard(*ref)
        else:
            res = self._run(U, V, 0.0, params0, dict(reference=None), self.max_iter, self.tol)
            ref = res["state"].params
            self.reference_n_iter_ = res["n_iter"]
        perm = match_components(params0, ref)
        means0 = ref[1][perm]
        cov0 = ref[2][perm]
        return dict(reference=(means0, precision_cholesky(cov0)))

    def _signed_step(self, U, V, negative_weight, resp_u, resp_v, previous, context):
        params, info = estimate_signed_parameters(
            U, resp_u, V, resp_v, negative_weight, mass_floor=self.mass_floor,
            covariance_cap=self.covariance_cap, reg=self.reg, reg_mode=self.reg_mode,
            previous=previous, reference=context["reference"], trust_region=self.trust_region)
        self.cap_engaged_ += int(info["cap_active"].sum())
        self.trust_engaged_ += int(info["trust_active"].sum())
        return params

    def _m_step(self, U, V, negative_weight, state, context):
        resp_u = np.exp(state.log_resp_u)
        if negative_weight == 0:
            return self._signed_step(U, V, 0.0, resp_u, None, state.params, context)
        if self.negative_weighting == "posterior":
            return self._signed_step(U, V, negative_weight, resp_u, np.exp(state.log_resp_v),
                                     state.params, context)
        # MM variant: surrogate H = mean log p(u) - lambda mean p(v) / p_old(v) (+ const),
        # a minoriser of L that touches it at theta_old.
        log_p_old = state.lpn_v

        def surrogate(s):
            return float(np.mean(s.lpn_u)) - negative_weight * float(
                np.mean(np.exp(s.lpn_v - log_p_old)))

        cur, best, first = state, surrogate(state), None
        for _ in range(MM_INNER_ITER):
            dens = np.exp(cur.weighted_v - log_p_old[:, None])
            params = self._signed_step(U, V, negative_weight, np.exp(cur.log_resp_u), dens,
                                       cur.params, context)
            cand = _evaluate(U, V, params, negative_weight)
            value = surrogate(cand)
            if first is None:
                first = params
            if value < best or not np.isfinite(value):
                break
            improved = value - best
            cur, best = cand, value
            if improved < self.tol:
                break
        return cur.params if cur is not state else first
