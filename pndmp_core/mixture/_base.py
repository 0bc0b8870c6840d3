"""The fitting loop shared by the mixture estimators (docs/method.md, 4.1 and 4.7).

``_BaseMixture.fit`` owns the loop; subclasses provide ``_initial_parameters`` and
``_m_step``. One iteration:

1. E-step at the current parameters: ``_e_step`` gives ``(log_prob_norm, log_resp)`` for the
   positives and the negatives (log space, log-sum-exp).
2. M-step: candidate parameters from the subclass.
3. Objective ``L`` of the candidate. The log-densities computed for it are exactly the next
   E-step's, so each iteration factorises every covariance once and evaluates the densities
   once (as scikit-learn does), backtracking aside.
4. Accept when ``L_new >= L_old - c eps max(1, |L_old|)`` (``c = ACCEPT_ROUNDOFF``); otherwise
   backtrack along ``theta_old + beta (theta_new - theta_old)``, ``beta = 1/2, 1/4, ...,
   2^-30`` (convex combinations keep the weights normalised and the covariances positive
   definite). If no ``beta`` is accepted the fit stops with ``stalled_ = True``. Halvings
   that the objective's linear regime along the line rules out are skipped, with the same
   result (:func:`_linear_skip`): a stall is found in ~8 evaluations instead of 31.
5. Converged when the accepted improvement is below ``tol``.

The objective is ``L = mean_i log p(u_i) - lambda mean_j log p(v_j)`` evaluated in the
standardised coordinates of the positives (``objective_history_``, ``lower_bound_``);
``score`` reports it in data units.
"""
from __future__ import annotations

import logging
import warnings

import numpy as np

from ..validation import check_array, check_is_fitted, check_random_state, check_shape
from ._gaussian import Standardizer, log_gaussian_density, precision_cholesky
from ._pnkmeans import _check_negatives

__all__ = ["ConvergenceWarning"]

logger = logging.getLogger(__name__)

#: acceptance slack in units of eps * max(1, |L_old|) (plain EM shows ~1e-15 decreases)
ACCEPT_ROUNDOFF = 100.0
#: smallest backtracking step 2^-30
MIN_EXPONENT = 30
MIN_STEP = 2.0 ** -MIN_EXPONENT
#: deficit ratio band of one halving taken as the linear regime of L along the line (ideal 1/2)
LINEAR_RATIO = (0.4, 0.6)
#: steps skipped only where the linear model's deficit exceeds the slack this many times
LINEAR_MARGIN = 16.0
#: relative agreement asked of the step landed on after a skip (else every step is scanned)
LINEAR_RTOL = 0.5


class ConvergenceWarning(UserWarning):
    """The fit ran out of ``max_iter`` before the objective settled."""


def _weighted_log_prob(X, weights, means, prec_chol):
    """``log pi_k + log N_k(x_i)``, shape (n_samples, n_components)."""
    with np.errstate(divide="ignore"):
        return log_gaussian_density(X, means, prec_chol=prec_chol) + np.log(weights)


def _normalise(weighted):
    """Row-wise log-sum-exp: ``(log p(x_i), log responsibilities)``.

    A row that is all ``-inf`` (zero density under every component) gets ``log p = -inf``
    and uniform responsibilities ``-log K`` instead of NaN.
    """
    log_prob_norm, empty = _log_prob_norm(weighted)
    return log_prob_norm, _log_resp(weighted, log_prob_norm, empty)


def _log_prob_norm(weighted):
    """Row-wise log-sum-exp ``log p(x_i)`` (n,) and the mask of all ``-inf`` rows (n,)."""
    # (weighted is the (n, K) view of a (K, n) array: these reductions are contiguous)
    top = weighted.max(axis=1)
    empty = np.isneginf(top)
    shift = np.where(empty, 0.0, top)
    with np.errstate(under="ignore", divide="ignore"):
        log_prob_norm = shift + np.log(np.exp(weighted - shift[:, None]).sum(axis=1))
    return log_prob_norm, empty


def _log_resp(weighted, log_prob_norm, empty):
    """Log responsibilities (n, K) from :func:`_log_prob_norm`'s results (see _normalise)."""
    log_resp = weighted - np.where(empty, 0.0, log_prob_norm)[:, None]
    if np.any(empty):
        log_resp[empty] = -np.log(weighted.shape[1])
    return log_resp


def _e_step(X, weights, means, prec_chol):
    """E-step in log space.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    weights : ndarray of shape (n_components,)
    means : ndarray of shape (n_components, n_features)
    prec_chol : ndarray of shape (n_components, n_features, n_features)

    Returns
    -------
    log_prob_norm : ndarray of shape (n_samples,)
        ``log p(x_i)``.
    log_resp : ndarray of shape (n_samples, n_components)
        ``log pi_k N_k(x_i) - log p(x_i)``.
    """
    return _normalise(_weighted_log_prob(X, weights, means, prec_chol))


class _State:
    """Parameters with their Cholesky factors, E-step results and objective.

    The log responsibilities are computed on first use: the line search evaluates many
    candidates for their objective alone, and only the accepted one feeds an M-step.
    """

    __slots__ = ("weights", "means", "covariances", "prec_chol", "lpn_u", "weighted_u",
                 "empty_u", "resp_u", "lpn_v", "weighted_v", "empty_v", "resp_v", "objective")

    @property
    def params(self):
        return self.weights, self.means, self.covariances

    @property
    def log_resp_u(self):
        if self.resp_u is None:
            self.resp_u = _log_resp(self.weighted_u, self.lpn_u, self.empty_u)
        return self.resp_u

    @property
    def log_resp_v(self):
        if self.resp_v is None and self.weighted_v is not None:
            self.resp_v = _log_resp(self.weighted_v, self.lpn_v, self.empty_v)
        return self.resp_v


def _evaluate(U, V, params, negative_weight, stacked=None):
    """Factorise, run the E-step on both sets and compute L; returns a _State.

    ``stacked`` is ``U`` and ``V`` in one array (:func:`_stack`): both sets then go through
    one density pass (the same numbers, ~20 % less time on a DAgger refit).
    """
    s = _State()
    s.weights, s.means, s.covariances = params
    s.prec_chol = precision_cholesky(s.covariances)
    s.resp_u = s.resp_v = None
    with_negatives = V.shape[0] and negative_weight > 0
    if with_negatives and stacked is not None:
        n = U.shape[0]
        weighted = _weighted_log_prob(stacked, s.weights, s.means, s.prec_chol)
        lpn, empty = _log_prob_norm(weighted)
        s.weighted_u, s.lpn_u, s.empty_u = weighted[:n], lpn[:n], empty[:n]
        s.weighted_v, s.lpn_v, s.empty_v = weighted[n:], lpn[n:], empty[n:]
    else:
        s.weighted_u = _weighted_log_prob(U, s.weights, s.means, s.prec_chol)
        s.lpn_u, s.empty_u = _log_prob_norm(s.weighted_u)
        if with_negatives:
            s.weighted_v = _weighted_log_prob(V, s.weights, s.means, s.prec_chol)
            s.lpn_v, s.empty_v = _log_prob_norm(s.weighted_v)
        else:
            s.lpn_v = s.weighted_v = s.empty_v = None
    s.objective = float(np.mean(s.lpn_u))
    if with_negatives:
        s.objective -= negative_weight * float(np.mean(s.lpn_v))
    return s


def _stack(U, V):
    """``U`` above ``V`` in one feature-major array (n_u + n_v, n_features).

    Feature-major (each feature's column contiguous) is the layout
    :func:`log_gaussian_density` reads fastest.
    """
    n = U.shape[0]
    stacked = np.empty((U.shape[1], n + V.shape[0])).T
    stacked[:n] = U
    stacked[n:] = V
    return stacked


def _blend(old, new, beta):
    """``old + beta (new - old)`` for each of (weights, means, covariances)."""
    return tuple(o + beta * (n - o) for o, n in zip(old, new))


def _slack(l_old):
    """Round-off slack of the acceptance test at objective ``l_old``."""
    return ACCEPT_ROUNDOFF * np.finfo(float).eps * max(1.0, abs(l_old))


def _accepts(l_old, l_new):
    return l_new >= l_old - _slack(l_old)


def _linear_skip(deficits, j, slack):
    """Exponent to jump to from the rejected step ``2^-j``, or None to take the next halving.

    ``deficits`` are ``L(beta) - L_old`` of consecutive halvings ending at ``beta = 2^-j``, all
    rejected (below ``-slack``). Once the last two halvings each scaled the deficit by a ratio
    in ``LINEAR_RATIO`` (L is linear in beta there: ``L(beta) - L_old ~ g beta``, ``g < 0``),
    a step ``2^-i`` can only be accepted when ``|g| 2^-i <= slack``. The jump goes to
    ``LINEAR_MARGIN`` (16x, 4 halvings) before the first such step, or to ``2^-30`` when none
    is in range: the steps between have predicted deficits of at least 16 slacks, so the
    scan they skip would reject them. The caller checks the step it lands on against the
    model (``LINEAR_RTOL``) and scans every step when they disagree.
    """
    if len(deficits) < 3:
        return None
    d0, d1, d2 = deficits[-3:]
    low, high = LINEAR_RATIO
    if not (d0 < 0 and low <= d1 / d0 <= high and low <= d2 / d1 <= high):
        return None
    # first exponent i with |d2| 2^(j - i) <= slack, less the margin's halvings
    first = j + np.log2(-d2 / slack)
    target = int(min(np.floor(first - np.log2(LINEAR_MARGIN)), MIN_EXPONENT))
    return target if target > j + 1 else None


class _BaseMixture:
    """Loop, validation and scoring shared by the mixture estimators (private)."""

    # ------------------------------------------------------------------ hooks
    def _check_hyperparameters(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _initial_parameters(self, U, V, negative_weight, standardizer, rng):
        """Standardised initial (weights, means, covariances) and init info."""
        raise NotImplementedError  # pragma: no cover

    def _m_step(self, U, V, negative_weight, state, context):
        """Candidate standardised parameters from the E-step results in ``state``."""
        raise NotImplementedError  # pragma: no cover

    def _fallback_step(self, U, V, negative_weight, state, context):
        """Candidate parameters when the M-step direction fails; None: no fallback."""
        return None

    def _prepare(self, U, V, negative_weight, params0, standardizer):
        """Per-fit context for ``_m_step`` (e.g. the trust-region reference).

        Returns the (possibly adjusted) initial parameters and the context; default: the
        parameters unchanged and None.
        """
        return params0, None

    # ------------------------------------------------------------------ input
    def _check_data(self, X_pos, X_neg):
        U = check_array(X_pos, "X_pos", ndim=2)
        V = _check_negatives(X_neg, U.shape[1])
        if self.n_components > U.shape[0]:
            raise ValueError(
                f"n_components must be <= the number of positive samples ({U.shape[0]}), "
                f"got {self.n_components}."
            )
        return U, V

    def _check_X(self, X, name="X"):
        X = check_array(X, name, ndim=2)
        n_features = self.means_.shape[1]
        if X.shape[1] != n_features:
            raise ValueError(
                f"{name} must have {n_features} features (as the fitted model), "
                f"got {X.shape[1]}."
            )
        return X

    # ------------------------------------------------------------------ loop
    def _line_search(self, U, V, negative_weight, state, new_params, stacked=None):
        """Backtrack along ``state + beta (new - state)``; returns (candidate, beta, tries).

        The result is the first accepted of ``beta = 1, 1/2, ..., 2^-30`` (or the rejected
        candidate at 2^-30: a stall). ``tries`` counts the objective evaluations after the
        full step. Steps the objective's linear regime along the line rules out are skipped
        (:func:`_linear_skip`); a stall then costs ~8 evaluations instead of 31.
        """
        l_old = state.objective
        cand = _evaluate(U, V, new_params, negative_weight, stacked)
        slack = _slack(l_old)
        deficits = [cand.objective - l_old]     # of the consecutive halvings ending at j
        j = tries = 0
        skipping = True
        while not _accepts(l_old, cand.objective) and j < MIN_EXPONENT:
            target = _linear_skip(deficits, j, slack) if skipping else None
            if target is not None:
                jump = _evaluate(U, V, _blend(state.params, new_params, 2.0 ** -target),
                                 negative_weight, stacked)
                tries += 1
                predicted = deficits[-1] * 2.0 ** (j - target)
                # the landing must agree with the linear model, else every step is scanned
                if abs(jump.objective - l_old - predicted) <= LINEAR_RTOL * abs(predicted):
                    j, cand, deficits = target, jump, [jump.objective - l_old]
                    continue
                skipping = False
            j += 1
            tries += 1
            cand = _evaluate(U, V, _blend(state.params, new_params, 2.0 ** -j),
                             negative_weight, stacked)
            deficits.append(cand.objective - l_old)
        return cand, 2.0 ** -j, tries

    def _run(self, U, V, negative_weight, params, context, max_iter, tol, stacked=None):
        """The accept/backtrack loop in standardised coordinates; returns a result dict.

        ``stacked``: ``U`` and ``V`` in one array (:func:`_stack`), or None.
        """
        state = _evaluate(U, V, params, negative_weight, stacked)
        history = [state.objective]
        n_backtracks = n_fallback = 0
        converged = stalled = False
        n_iter = 0
        for _ in range(max_iter):
            new_params = self._m_step(U, V, negative_weight, state, context)
            cand, beta, tries = self._line_search(U, V, negative_weight, state, new_params,
                                                  stacked)
            n_backtracks += tries
            if not _accepts(state.objective, cand.objective):
                # the safeguarded M-step is not an ascent direction here (method 4.7): try the
                # subclass's fallback direction before declaring a stall
                used_fallback = False
                fallback = self._fallback_step(U, V, negative_weight, state, context)
                if fallback is not None:
                    cand, beta, tries = self._line_search(U, V, negative_weight, state,
                                                          fallback, stacked)
                    n_backtracks += tries
                    used_fallback = _accepts(state.objective, cand.objective)
                    n_fallback += int(used_fallback)
                # a fallback that no longer improves L by tol means the safeguards block
                # every direction it knows: still a stall, not convergence
                if used_fallback and cand.objective - state.objective < tol:
                    state = cand
                    n_iter += 1
                    history.append(state.objective)
                    cand = None
            if cand is None or not _accepts(state.objective, cand.objective):
                stalled = True
                logger.debug("stalled after %d iterations: no step in [2^-30, 1] keeps L >= "
                             "%.12g", n_iter, state.objective)
                break
            improvement = cand.objective - state.objective
            state = cand
            n_iter += 1
            history.append(state.objective)
            if self.verbose:
                logger.info("iteration %d: L = %.12g (step %g)", n_iter, state.objective, beta)
            else:
                logger.debug("iteration %d: L = %.12g (step %g)", n_iter, state.objective, beta)
            if improvement < tol:
                converged = True
                break
        return dict(state=state, history=history, n_iter=n_iter, converged=converged,
                    stalled=stalled, n_backtracks=n_backtracks, n_fallback=n_fallback)

    def fit(self, X_pos, X_neg=None):
        """Fit the mixture to positives (and negatives).

        Parameters
        ----------
        X_pos : array-like of shape (n_pos, n_features)
            Positive points U.
        X_neg : array-like of shape (n_neg, n_features), default=None
            Negative points V; None or empty means plain EM.

        Returns
        -------
        self
        """
        self._check_hyperparameters()
        U_data, V_data = self._check_data(X_pos, X_neg)
        std = (Standardizer.fit(U_data) if self.standardize
               else Standardizer.identity(U_data.shape[1]))
        # feature-major storage (U.T contiguous): see log_gaussian_density
        U = np.ascontiguousarray(std.transform(U_data).T).T
        V = np.ascontiguousarray(std.transform(V_data).T).T
        negative_weight = float(self.negative_weight) if V.shape[0] else 0.0
        stacked = _stack(U, V) if negative_weight > 0 else None
        rng = check_random_state(self.random_state)
        params0, init_info = self._initial_parameters(U, V, negative_weight, std, rng)
        params0, context = self._prepare(U, V, negative_weight, params0, std)
        res = self._run(U, V, negative_weight, params0, context, self.max_iter, self.tol,
                        stacked)
        state = res["state"]
        self.center_, self.scale_ = std.center.copy(), std.scale.copy()
        self._standardizer = std
        self.weights_, self.means_, self.covariances_ = std.params_to_data(*state.params)
        self.objective_history_ = res["history"]
        self.lower_bound_ = res["history"][-1]
        self.n_iter_ = res["n_iter"]
        self.converged_ = res["converged"]
        self.stalled_ = res["stalled"]
        self.n_backtracks_ = res["n_backtracks"]
        self.n_fallback_steps_ = res["n_fallback"]
        self.init_n_iter_ = init_info.get("n_iter", 0)
        self.init_cycled_ = init_info.get("cycled", False)
        self.effective_negative_weight_ = negative_weight
        self.stall_safeguards_ = (getattr(self, "_last_safeguards", None) if self.stalled_
                                  else None)
        if not self.converged_ and not self.stalled_:
            warnings.warn(
                f"{type(self).__name__} did not converge in max_iter={self.max_iter} "
                f"iterations (last improvement above tol={self.tol}); increase max_iter or "
                "tol.", ConvergenceWarning, stacklevel=2)
        return self

    # ------------------------------------------------------------------ scoring
    def _data_prec(self):
        return precision_cholesky(self.covariances_)

    def score_samples(self, X):
        """Log-density ``log p(x)`` in data units.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        check_is_fitted(self, "weights_")
        X = self._check_X(X)
        return _e_step(X, self.weights_, self.means_, self._data_prec())[0]

    def predict_proba(self, X):
        """Responsibilities ``pi_k N_k(x) / p(x)``, shape (n_samples, n_components)."""
        check_is_fitted(self, "weights_")
        X = self._check_X(X)
        return np.exp(_e_step(X, self.weights_, self.means_, self._data_prec())[1])

    def predict(self, X):
        """Most responsible component of each sample, shape (n_samples,)."""
        return np.argmax(self.predict_proba(X), axis=1)

    def score(self, X_pos, X_neg=None):
        """Objective ``L = mean log p(u) - lambda mean log p(v)`` in data units.

        Equals the standardised objective plus the log-Jacobian of the standardisation,
        ``-(1 - lambda) sum log scale_`` (``-sum log scale_`` without negatives).
        ``lambda`` is the estimator's ``negative_weight``.

        Parameters
        ----------
        X_pos : array-like of shape (n_pos, n_features)
        X_neg : array-like of shape (n_neg, n_features), default=None

        Returns
        -------
        float
        """
        check_is_fitted(self, "weights_")
        U = self._check_X(X_pos, "X_pos")
        V = _check_negatives(X_neg, U.shape[1])
        prec = self._data_prec()
        value = float(np.mean(_e_step(U, self.weights_, self.means_, prec)[0]))
        if V.shape[0] and self.negative_weight > 0:
            value -= self.negative_weight * float(
                np.mean(_e_step(V, self.weights_, self.means_, prec)[0]))
        return value


def check_given_parameters(weights, means, covariances, n_components, n_features, prefix):
    """Validate user-given mixture parameters (data units); returns float arrays.

    ``prefix`` is "" for the *_init arguments and "trust_region_reference " for the reference.
    """
    names = [f"{prefix}weights", f"{prefix}means", f"{prefix}covariances"]
    if prefix == "":
        names = ["weights_init", "means_init", "covariances_init"]
    w = check_array(weights, names[0], ndim=1)
    check_shape(w, (n_components,), names[0])
    if np.any(w < 0) or abs(w.sum() - 1.0) > 1e-8:
        raise ValueError(
            f"{names[0]} must be non-negative and sum to 1, got sum {w.sum():.10g}."
        )
    m = check_array(means, names[1], ndim=2)
    check_shape(m, (n_components, n_features), names[1])
    c = check_array(covariances, names[2], ndim=3)
    check_shape(c, (n_components, n_features, n_features), names[2])
    if not np.allclose(c, np.swapaxes(c, 1, 2), rtol=1e-10, atol=0):
        raise ValueError(f"{names[2]} must be symmetric.")
    try:
        np.linalg.cholesky(c)
    except np.linalg.LinAlgError:
        raise ValueError(f"{names[2]} must be positive definite.") from None
    return w, m, c
