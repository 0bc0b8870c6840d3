"""PNEM: EM with negative demonstrations (docs/method.md, 4); EM is ``negative_weight=0``.

The estimator only holds state: the loop (E-step, accept/backtrack, convergence) is
``_base._BaseMixture.fit``, the safeguarded signed M-step (mass floor, covariance cap by
bisection, trust region, floor) is the pure function ``_mstep.estimate_signed_parameters``,
and the initialisation is PNKmeans (``_pnkmeans``) or phase bins (``_phase_bins``). Everything
runs in the standardised coordinates of the positives unless ``standardize=False``.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from __future__ import annotations

import numbers

import numpy as np

from ..validation import check_option, check_scalar
from ._base import MIN_STEP, _BaseMixture, _blend, _evaluate, check_given_parameters
from ._gaussian import precision_cholesky
from ._match import match_components
from ._mstep import (estimate_signed_parameters, gradient_mean_step,
                     project_into_trust_region)
from ._phase_bins import phase_bin_mixture
from ._pnkmeans import initial_mixture, pn_kmeans

__all__ = ["PNGaussianMixture"]

#: inner iterations of the density-weighted (MM) variant per outer iteration
MM_INNER_ITER = 5


# ----------------------------------------------------------------------- the estimator
_OPTIONS = dict(init=("pnkmeans", "kmeans", "phase_bins", "given"),
                negative_covariance=("signed", "positive_scatter"),
                negative_weighting=("posterior", "density"),
                reg_mode=("clip", "add"))


class PNGaussianMixture(_BaseMixture):
    """Gaussian mixture fitted by PNEM: maximum likelihood on positives, pushed off negatives.

    Maximises ``L(theta) = mean_i log p(u_i) - lambda mean_j log p(v_j)`` (method 3) by the
    safeguarded signed EM of method section 4, with monotone acceptance and backtracking. With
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
        c in [0, 1): ``S_k >= c S_k^+``; None disables the cap. Applies to
        ``negative_covariance="signed"`` only.
    negative_covariance : {"signed", "positive_scatter"}, default="signed"
        Covariance of the signed M-step: the signed scatter about the signed mean (method 4.4,
        with ``covariance_cap``), or the positives' scatter about the signed mean,
        ``S_k^+ + (mu_k - ubar_k)(mu_k - ubar_k)^T`` (never below ``S_k^+``; the cap is not
        applied). Same result at lambda = 0.
    trust_region : float or None, default=3.0
        kappa > 0, in lambda = 0 standard deviations (Mahalanobis); None disables it. Only
        active when ``negative_weight > 0`` and negatives exist. Components are matched to
        the reference once, at the start of the fit (Hungarian assignment on the symmetric
        KL divergence between the initial and the reference components), and the initial
        means are projected into the region too, so every iterate respects it.
    negative_weighting : {"posterior", "density"}, default="posterior"
        Weights of the negatives in the M-step: E-step posteriors, or the MM variant's
        density weights ``pi_k N_k(v) / p_old(v)``: up to ``MM_INNER_ITER`` signed updates
        per iteration with the weights recomputed at the current parameters, each
        backtracked (beta = 1/2, ..., 2^-30) until the minoriser
        ``H = mean log p(u) - lambda mean p(v) / p_old(v)`` of L increases; if the first one
        cannot be, the plain signed step goes to the outer line search on L.
    gradient_fallback : bool, default=False
        When no step along the safeguarded M-step direction keeps L from decreasing (the
        stall of method 4.7: a cap or the trust region can turn it into a descent direction), try
        the means along the preconditioned gradient of L before stopping
        (:func:`~pndmp_core.mixture._mstep.gradient_mean_step`: ``d_k = r_k / N_k^+`` with the
        uncapped signed residual, an ascent direction; weights and covariances unchanged;
        projected into the trust region), with the same backtracking. The fit is still
        reported as stalled when that step improves L by less than ``tol``. Off by default
        (the formulation's PNEM); ``PNDMP`` turns it on (docs/decisions/mix.md).
    reg : float, default=1e-6
        Eigenvalue floor (standardised units, or data units with ``standardize=False``).
    reg_mode : {"clip", "add"}, default="clip"
        "clip": eigenvalues clipped at ``reg``; "add": ``reg`` added to the diagonal
        (scikit-learn's ``reg_covar``).
    tol : float, default=1e-6
        Stop when the accepted improvement of L is below tol (absolute, L is per-sample).
    max_iter : int, default=100
    init : {"pnkmeans", "kmeans", "phase_bins", "given"}, default="pnkmeans"
        PNKmeans on positives and negatives (lambda, rho as here), plain k-means on the
        positives, K equal-count bins of the positives along feature ``bin_feature``
        (:func:`~pndmp_core.mixture.phase_bin_mixture`, deterministic), or the given
        ``*_init`` parameters (any ``*_init`` implies "given").
    bin_feature : int, default=0
        Feature binned by ``init="phase_bins"`` (the phase of ``[s, f]`` samples).
    random_state : None, int or numpy Generator
        Seed of the k-means++ draw (unused by "phase_bins" and "given").
    warm_start : bool, default=False
        Start the next ``fit`` from the current parameters.
    weights_init, means_init, covariances_init : array-like, optional
        Initial parameters in data units, shapes (K,), (K, F), (K, F, F).
    trust_region_reference : tuple (weights, means, covariances), optional
        The lambda = 0 mixture in data units; default: an internal EM fit from the same
        initialisation (which roughly doubles the cost of a fit: pass the lambda = 0 fit
        when you have it, e.g. along a lambda path).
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
        Objective evaluations of backtracking steps over the fit (the line search skips the
        halvings that cannot be accepted, so a stall costs ~7, not 30).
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
    stall_safeguards_ : dict or None
        For a stalled fit, how many components had the mass floor binding, the covariance
        cap active and the trust region active in the M-step that could not be accepted.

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
                 covariance_cap=0.25, negative_covariance="signed", trust_region=3.0,
                 negative_weighting="posterior",
                 gradient_fallback=False, reg=1e-6, reg_mode="clip", tol=1e-6, max_iter=100,
                 init="pnkmeans", bin_feature=0,
                 random_state=None, warm_start=False, weights_init=None, means_init=None,
                 covariances_init=None, trust_region_reference=None, standardize=True,
                 verbose=0):
        self.n_components = n_components
        self.negative_weight = negative_weight
        self.mass_floor = mass_floor
        self.covariance_cap = covariance_cap
        self.negative_covariance = negative_covariance
        self.trust_region = trust_region
        self.negative_weighting = negative_weighting
        self.gradient_fallback = gradient_fallback
        self.reg = reg
        self.reg_mode = reg_mode
        self.tol = tol
        self.max_iter = max_iter
        self.init = init
        self.bin_feature = bin_feature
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
        if not isinstance(self.gradient_fallback, bool):
            raise TypeError(
                f"gradient_fallback must be a bool, got {self.gradient_fallback!r}.")
        check_scalar(self.reg, "reg", low=0.0)
        check_scalar(self.tol, "tol", low=0.0)
        check_scalar(self.max_iter, "max_iter", kind=numbers.Integral, low=1)
        check_scalar(self.bin_feature, "bin_feature", kind=numbers.Integral, low=0)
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
        if self.init == "phase_bins":
            if self.bin_feature >= n_features:
                raise ValueError(
                    f"bin_feature must be < n_features ({n_features}), got {self.bin_feature}."
                )
            return phase_bin_mixture(U, self.n_components, feature=self.bin_feature,
                                     reg=self.reg, reg_mode=self.reg_mode), {}
        lam = negative_weight if self.init == "pnkmeans" else 0.0
        res = pn_kmeans(U, V if lam > 0 else None, self.n_components, negative_weight=lam,
                        mass_floor=self.mass_floor, random_state=rng)
        params = initial_mixture(U, V, res["labels_pos"], res["labels_neg"], res["centres"],
                                 lam, self.mass_floor, self.reg,
                                 covariance_cap=self.covariance_cap, reg_mode=self.reg_mode,
                                 negative_covariance=self.negative_covariance)
        return params, dict(n_iter=res["n_iter"], cycled=res["cycled"])

    def _prepare(self, U, V, negative_weight, params0, std):
        self.cap_engaged_ = 0
        self.trust_engaged_ = 0
        self._last_safeguards = None
        if negative_weight == 0 or self.trust_region is None:
            return params0, dict(reference=None)
        if self.trust_region_reference is not None:
            ref = check_given_parameters(*self.trust_region_reference, self.n_components,
                                         U.shape[1], "trust_region_reference ")
            ref = std.params_to_standard(*ref)
        else:
            res = self._run(U, V, 0.0, params0, dict(reference=None), self.max_iter, self.tol)
            ref = res["state"].params
            self.reference_n_iter_ = res["n_iter"]
        perm = match_components(params0, ref)
        reference = (ref[1][perm], precision_cholesky(ref[2][perm]))
        # The initial parameters are projected too, so that every iterate (a convex
        # combination of feasible points once backtracking starts) respects the region.
        means, covs, active = project_into_trust_region(params0[1], params0[2], reference,
                                                        self.trust_region)
        self.trust_engaged_ += int(active.sum())
        return (params0[0], means, covs), dict(reference=reference)

    def _signed_step(self, U, V, negative_weight, resp_u, resp_v, previous, context):
        params, info = estimate_signed_parameters(
            U, resp_u, V, resp_v, negative_weight, mass_floor=self.mass_floor,
            covariance_cap=self.covariance_cap, reg=self.reg, reg_mode=self.reg_mode,
            previous=previous, reference=context["reference"], trust_region=self.trust_region,
            negative_covariance=self.negative_covariance)
        self.cap_engaged_ += int(info["cap_active"].sum())
        self.trust_engaged_ += int(info["trust_active"].sum())
        floor_bound = info["ratio"] >= (1.0 - self.mass_floor) * (1 - 1e-12)
        self._last_safeguards = dict(mass_floor=int(np.sum(floor_bound & (info["ratio"] > 0))),
                                     covariance_cap=int(info["cap_active"].sum()),
                                     trust_region=int(info["trust_active"].sum()))
        return params

    def _fallback_step(self, U, V, negative_weight, state, context):
        """Means along the preconditioned gradient of L when the M-step direction fails."""
        if negative_weight == 0 or not self.gradient_fallback:
            return None
        resp_v = np.exp(state.log_resp_v) if state.log_resp_v is not None else None
        means = gradient_mean_step(U, np.exp(state.log_resp_u), V, resp_v, negative_weight,
                                   state.means, reference=context["reference"],
                                   trust_region=self.trust_region)
        return state.weights, means, state.covariances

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
            with np.errstate(over="ignore"):   # an overflow means -inf: rejected below
                ratio = np.exp(s.lpn_v - log_p_old)
            return float(np.mean(s.lpn_u)) - negative_weight * float(np.mean(ratio))

        cur, best, first = state, surrogate(state), None
        for _ in range(MM_INNER_ITER):
            dens = np.exp(cur.weighted_v - log_p_old[:, None])
            params = self._signed_step(U, V, negative_weight, np.exp(cur.log_resp_u), dens,
                                       cur.params, context)
            if first is None:
                first = params
            # backtrack on the surrogate: theta_cur + beta (theta_new - theta_cur)
            beta, cand = 1.0, _evaluate(U, V, params, negative_weight)
            value = surrogate(cand)
            while not (np.isfinite(value) and value >= best):
                beta *= 0.5
                if beta < MIN_STEP:
                    break
                cand = _evaluate(U, V, _blend(cur.params, params, beta), negative_weight)
                value = surrogate(cand)
            if not (np.isfinite(value) and value >= best):
                break
            improved = value - best
            cur, best = cand, value
            if improved < self.tol:
                break
        return cur.params if cur is not state else first
