"""Gaussian mixture regression (docs/method.md, section 2.3).

A mixture ``p(S) = sum_k pi_k N(S | mu_k, Sigma_k)`` over a joint variable ``S`` is split into an
input block ``I`` and an output block ``O`` given as index lists (any split works: GMR is
symmetric). At an input value ``x``:

- responsibilities ``h_k(x) = pi_k N(x | mu_k^I, Sigma_k^II) / sum_j pi_j N(x | mu_j^I,
  Sigma_j^II)``, computed in log space with a max-shifted log-sum-exp;
- conditional means ``m_k(x) = mu_k^O + Sigma_k^OI (Sigma_k^II)^-1 (x - mu_k^I)`` and the
  mixture mean ``E[y | x] = sum_k h_k m_k``;
- covariance by the law of total covariance in its cancellation-free form
  ``Cov[y | x] = sum_k h_k (Sigma_k^{O|I} + (m_k - E)(m_k - E)^T)``, a sum of positive
  semi-definite terms with non-negative weights, so positive semi-definite by construction
  (the textbook ``sum_k h_k (C_k + m_k m_k^T) - E E^T`` subtracts large nearly equal numbers).

All per-component quantities (Cholesky factors of ``Sigma^II``, regression coefficients,
Schur complements) depend only on the mixture, not on the queries: :func:`gmr_condition`
computes them once into a :class:`GMRConditioner`, whose ``predict`` is a handful of
vectorised array operations over (queries x components). :func:`gmr_predict` does both in one
call. The hot path of trajectory generation keeps a conditioner and calls ``predict``.
:func:`gmr_condition_stack` does the same for a stack of mixtures of one shape (the lambda
path at several lambdas): one :class:`GMRConditionerStack` whose ``predict`` conditions every
mixture at the same queries in one pass, each mixture's result equal to its own
:class:`GMRConditioner`'s to the bit.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from __future__ import annotations

import numbers

import numpy as np
from scipy.linalg.lapack import dtrtri as _trtri

from .validation import check_array

__all__ = ["GMRConditioner", "GMRConditionerStack", "gmr_condition", "gmr_condition_stack",
           "gmr_predict"]

_LOG_2PI = np.log(2.0 * np.pi)
#: queries per block in GMRConditioner.predict (temporaries of a few hundred kB)
_CHUNK = 2048


def _in_out_indices(input_indices, output_indices, n_features):
    """Return the checked ``(input, output)`` index arrays; outputs default to the rest.

    Raises ``ValueError`` when either is bad, the outputs would be empty, or they overlap.
    """
    idx_in = _check_indices(input_indices, n_features, "input_indices")
    if output_indices is None:
        idx_out = np.setdiff1d(np.arange(n_features), idx_in)
        if idx_out.size == 0:
            raise ValueError(
                "output_indices must be non-empty; input_indices covers all "
                f"{n_features} features."
            )
    else:
        idx_out = _check_indices(output_indices, n_features, "output_indices")
    common = np.intersect1d(idx_in, idx_out)
    if common.size:
        raise ValueError(
            f"input_indices and output_indices must be disjoint, got both containing "
            f"{common.tolist()}."
        )
    return idx_in, idx_out


def _check_indices(indices, n_features, name):
    """Return ``indices`` as a 1-D int array of unique values in [0, n_features)."""
    if isinstance(indices, (numbers.Integral, np.integer)) and not isinstance(indices, bool):
        indices = [indices]
    arr = np.asarray(indices)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D list of integers, got {indices!r}.")
    if not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name} must be a non-empty 1-D list of integers, got {indices!r}.")
    arr = arr.astype(int)
    if np.any(arr < 0) or np.any(arr >= n_features):
        raise ValueError(
            f"{name} must be in [0, {n_features - 1}], got {arr.tolist()}."
        )
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must not repeat an index, got {arr.tolist()}.")
    return arr


def _check_mixture(weights, means, covariances):
    """Validate mixture parameters; return float arrays (copies)."""
    means = check_array(means, "means", ndim=2)
    n_components, n_features = means.shape
    weights = check_array(weights, "weights", ndim=1)
    if weights.shape != (n_components,):
        raise ValueError(
            f"weights must have shape ({n_components},), got {weights.shape}."
        )
    if np.any(weights < 0) or not np.any(weights > 0):
        raise ValueError(
            f"weights must be non-negative with a positive sum, got {weights.tolist()}."
        )
    covariances = check_array(covariances, "covariances", ndim=3)
    if covariances.shape != (n_components, n_features, n_features):
        raise ValueError(
            f"covariances must have shape {(n_components, n_features, n_features)}, "
            f"got {covariances.shape}."
        )
    return weights / weights.sum(), means, covariances


class GMRConditioner:
    """Per-component quantities of a mixture for one input/output split.

    Built by :func:`gmr_condition`; do not construct directly. Attributes (K = n_components,
    n_in = number of input variables, n_out = number of output variables):

    Attributes
    ----------
    log_weights : ndarray of shape (K,)
        ``log pi_k`` (``-inf`` for a zero weight).
    means_in : ndarray of shape (K, n_in)
        ``mu_k^I``.
    means_out : ndarray of shape (K, n_out)
        ``mu_k^O``.
    prec_chol_in : ndarray of shape (K, n_in, n_in)
        Upper triangular ``P_k = L_k^-T`` with ``Sigma_k^II = L_k L_k^T``, so that
        ``(x - mu)^T (Sigma^II)^-1 (x - mu) = ||P_k^T (x - mu)||^2``.
    log_norm_in : ndarray of shape (K,)
        ``log pi_k - n_in/2 log(2 pi) - 1/2 log det Sigma_k^II``.
    coef : ndarray of shape (K, n_out, n_in)
        Regression coefficients ``Sigma_k^OI (Sigma_k^II)^-1``.
    cond_cov : ndarray of shape (K, n_out, n_out)
        Schur complements ``Sigma_k^OO - Sigma_k^OI (Sigma_k^II)^-1 Sigma_k^IO`` (symmetrised).
    """

    def __init__(self, log_weights, means_in, means_out, prec_chol_in, coef, cond_cov):
        self.log_weights = log_weights
        self.means_in = means_in
        self.means_out = means_out
        self.prec_chol_in = prec_chol_in
        self.coef = coef
        self.cond_cov = cond_cov
        log_det_prec = np.log(np.diagonal(prec_chol_in, axis1=1, axis2=2)).sum(axis=1)
        self.log_norm_in = log_weights - 0.5 * means_in.shape[1] * _LOG_2PI + log_det_prec

    @property
    def n_inputs(self):
        """Number of input variables n_in."""
        return self.means_in.shape[1]

    @property
    def n_outputs(self):
        """Number of output variables n_out."""
        return self.means_out.shape[1]

    def _log_resp(self, X_in):
        """Log responsibilities (K, n) and the input differences (n_in, K, n).

        Arrays are feature-major and component-major, with the query axis last: every
        element-wise operation then runs over contiguous rows of length n, and reductions over
        components run along a leading axis. (With the short feature axis last, numpy's inner
        loops have length n_out and are several times slower at 1e5 queries.)
        """
        diff = X_in.T[:, None, :] - self.means_in.T[:, :, None]       # (n_in, K, n)
        if self.n_inputs == 1:
            z2 = np.square(diff[0] * self.prec_chol_in[:, 0, 0][:, None])
        else:
            z = np.einsum("ikn,kij->jkn", diff, self.prec_chol_in)     # P^T d
            z2 = np.einsum("jkn,jkn->kn", z, z)
        log_joint = self.log_norm_in[:, None] - 0.5 * z2              # (K, n)
        top = np.max(log_joint, axis=0)
        empty = np.isneginf(top)        # no component has any weight there: uniform, not NaN
        shift = np.where(empty, 0.0, top)
        with np.errstate(under="ignore", divide="ignore"):
            log_norm = shift + np.log(np.exp(log_joint - shift).sum(axis=0))
        log_resp = log_joint - np.where(empty, 0.0, log_norm)
        if np.any(empty):
            log_resp[:, empty] = -np.log(log_joint.shape[0])
        return log_resp, diff

    def responsibilities(self, X_in):
        """Responsibilities ``h_k(x)`` for trusted input of shape (n, n_in) -> (n, K)."""
        return np.exp(self._log_resp(X_in)[0]).T

    def predict(self, X_in, return_covariance=True):
        """Conditional mean and covariance at every query.

        Parameters
        ----------
        X_in : ndarray of shape (n_samples, n_in)
            Input values (trusted: no validation here; :func:`gmr_predict` validates).
        return_covariance : bool, default=True
            Also return the conditional covariance.

        Returns
        -------
        mean : ndarray of shape (n_samples, n_out)
        covariance : ndarray of shape (n_samples, n_out, n_out)
            Only when ``return_covariance``.
        """
        n = X_in.shape[0]
        if n > _CHUNK:
            # Blocks of queries keep the (n_out, K, block) temporaries in cache; the Python
            # loop runs over blocks, not samples.
            parts = [self.predict(X_in[i:i + _CHUNK], return_covariance)
                     for i in range(0, n, _CHUNK)]
            if not return_covariance:
                return np.concatenate(parts, axis=0)
            return (np.concatenate([p[0] for p in parts], axis=0),
                    np.concatenate([p[1] for p in parts], axis=0))
        log_h, diff = self._log_resp(X_in)
        h = np.exp(log_h)                                              # (K, n)
        # conditional means m_k(x) = mu_k^O + coef_k (x - mu_k^I), shape (n_out, K, n)
        if self.n_inputs == 1:
            cond_means = self.coef[:, :, 0].T[:, :, None] * diff[0][None]
        else:
            cond_means = np.einsum("koi,ikn->okn", self.coef, diff)
        cond_means += self.means_out.T[:, :, None]
        mean = np.einsum("kn,okn->no", h, cond_means)                  # (n, n_out)
        if not return_covariance:
            return mean
        n_comp = h.shape[0]
        n_out = self.n_outputs
        dev = cond_means - mean.T[:, None, :]                          # (n_out, K, n)
        hdev = h[None] * dev
        cov = (h.T @ self.cond_cov.reshape(n_comp, n_out * n_out)).reshape(n, n_out, n_out)
        for a in range(n_out):
            for b in range(a, n_out):
                term = np.einsum("kn,kn->n", hdev[a], dev[b])
                cov[:, a, b] += term
                if b != a:
                    cov[:, b, a] += term
        return mean, cov


def gmr_condition(weights, means, covariances, input_indices, output_indices=None):
    """Precompute the per-component GMR quantities for one input/output split.

    Parameters
    ----------
    weights : array-like of shape (n_components,)
        Mixture weights pi_k (non-negative; renormalised to sum to 1).
    means : array-like of shape (n_components, n_features)
        Component means mu_k.
    covariances : array-like of shape (n_components, n_features, n_features)
        Full component covariances Sigma_k; each input block must be positive definite.
    input_indices : int or array-like of int
        Indices of the conditioning variables I (e.g. ``[0]`` for the phase s).
    output_indices : array-like of int, default=None
        Indices of the predicted variables O; None means all variables not in I.

    Returns
    -------
    GMRConditioner

    Raises
    ------
    ValueError
        Bad shapes, bad or overlapping indices, or an input block that is not positive definite.
    """
    weights, means, covariances = _check_mixture(weights, means, covariances)
    n_components, n_features = means.shape
    idx_in, idx_out = _in_out_indices(input_indices, output_indices, n_features)
    n_in = idx_in.size
    s_ii = covariances[:, idx_in[:, None], idx_in[None, :]]            # (K, n_in, n_in)
    s_oi = covariances[:, idx_out[:, None], idx_in[None, :]]           # (K, n_out, n_in)
    s_oo = covariances[:, idx_out[:, None], idx_out[None, :]]          # (K, n_out, n_out)
    try:
        chol = np.linalg.cholesky(0.5 * (s_ii + s_ii.transpose(0, 2, 1)))
    except np.linalg.LinAlgError:
        raise ValueError(
            "covariances must have a positive definite input block for every component; "
            "raise the eigenvalue floor of the mixture."
        ) from None
    if n_in == 1:
        prec_chol = 1.0 / chol
    else:
        prec_chol = np.empty_like(chol)
        for k in range(n_components):
            # P_k = L_k^-T: inverse of the triangular factor by LAPACK trtri (what a
            # triangular solve against the identity computes, without its per-call overhead).
            inv_l, info = _trtri(chol[k], lower=1)
            prec_chol[k] = inv_l.T
    w = s_oi @ prec_chol                                               # Sigma^OI L^-T
    coef = w @ prec_chol.transpose(0, 2, 1)                            # Sigma^OI Sigma^II^-1
    cond_cov = s_oo - w @ w.transpose(0, 2, 1)
    cond_cov = 0.5 * (cond_cov + cond_cov.transpose(0, 2, 1))
    with np.errstate(divide="ignore"):
        log_weights = np.log(weights)
    return GMRConditioner(log_weights, means[:, idx_in], means[:, idx_out], prec_chol, coef,
                          cond_cov)


class GMRConditionerStack:
    """Per-component quantities of a stack of L mixtures of one shape, for one split.

    Built by :func:`gmr_condition_stack`; do not construct directly. The attributes are those
    of :class:`GMRConditioner` with a leading axis of length L (``log_weights`` (L, K),
    ``means_in`` (L, K, n_in), ..., ``cond_cov`` (L, K, n_out, n_out)); row ``l`` of each is
    what :func:`gmr_condition` gives for mixture ``l``, to the bit.
    """

    def __init__(self, log_weights, means_in, means_out, prec_chol_in, coef, cond_cov):
        self.log_weights = log_weights
        self.means_in = means_in
        self.means_out = means_out
        self.prec_chol_in = prec_chol_in
        self.coef = coef
        self.cond_cov = cond_cov
        log_det_prec = np.log(np.diagonal(prec_chol_in, axis1=2, axis2=3)).sum(axis=2)
        self.log_norm_in = log_weights - 0.5 * means_in.shape[2] * _LOG_2PI + log_det_prec

    def __len__(self):
        """Return the number of mixtures L."""
        return self.means_in.shape[0]

    @property
    def n_inputs(self):
        """Number of input variables n_in."""
        return self.means_in.shape[2]

    @property
    def n_outputs(self):
        """Number of output variables n_out."""
        return self.means_out.shape[2]

    def _log_resp(self, X_in):
        """Return the log responsibilities (L, K, n) and input differences (L, n_in, K, n).

        The differences are an array when n_in = 1, else a list of L arrays (n_in, K, n).

        :meth:`GMRConditioner._log_resp` with a leading mixture axis: the same element-wise
        operations, the same reductions over components along the same (non-innermost) axis.
        """
        if self.n_inputs == 1:
            diff = X_in.T[None, :, None, :] - self.means_in.transpose(0, 2, 1)[:, :, :, None]
            z2 = np.square(diff[:, 0] * self.prec_chol_in[:, :, 0, 0][:, :, None])
        else:
            # the differences and their einsums one mixture at a time, as GMRConditioner's:
            # einsum's order of summation follows its operands' memory layout, which a
            # stacked array changes (the last bit differs when K = 1)
            diff = [X_in.T[:, None, :] - m.T[:, :, None] for m in self.means_in]
            z2 = np.stack([np.einsum("jkn,jkn->kn", z, z) for z in (
                np.einsum("ikn,kij->jkn", d, p) for d, p in zip(diff, self.prec_chol_in))])
        log_joint = self.log_norm_in[:, :, None] - 0.5 * z2           # (L, K, n)
        top = np.max(log_joint, axis=1)                                # (L, n)
        empty = np.isneginf(top)
        shift = np.where(empty, 0.0, top)
        with np.errstate(under="ignore", divide="ignore"):
            log_norm = shift + np.log(np.exp(log_joint - shift[:, None]).sum(axis=1))
        log_resp = log_joint - np.where(empty, 0.0, log_norm)[:, None]
        if np.any(empty):
            log_resp.transpose(0, 2, 1)[empty] = -np.log(log_joint.shape[1])
        return log_resp, diff

    def predict(self, X_in, return_covariance=True):
        """Return the conditional means and covariances of every mixture at the same queries.

        Parameters
        ----------
        X_in : ndarray of shape (n_samples, n_in)
            Input values, shared by the L mixtures (trusted: no validation here).
        return_covariance : bool, default=True
            Also return the conditional covariances.

        Returns
        -------
        mean : ndarray of shape (L, n_samples, n_out)
            ``mean[l]`` is ``GMRConditioner.predict`` of mixture ``l``, to the bit.
        covariance : ndarray of shape (L, n_samples, n_out, n_out)
            Only when ``return_covariance``.
        """
        n = X_in.shape[0]
        size = max(1, _CHUNK // min(n, _CHUNK))         # mixtures per block
        if n > _CHUNK or len(self) > size:
            # the query blocks of GMRConditioner.predict, so that every product has its
            # shape; and blocks of mixtures, so that the temporaries stay as small as its
            parts = [self.rows(lo, lo + size)._predict(X_in[i:i + _CHUNK], return_covariance)
                     for lo in range(0, len(self), size) for i in range(0, n, _CHUNK)]
            n_blocks = -(-n // _CHUNK)
            rows = [parts[j:j + n_blocks] for j in range(0, len(parts), n_blocks)]
            if not return_covariance:
                return np.concatenate([np.concatenate(r, axis=1) for r in rows])
            return tuple(np.concatenate([np.concatenate([p[m] for p in r], axis=1)
                                         for r in rows]) for m in (0, 1))
        return self._predict(X_in, return_covariance)

    def rows(self, lo, hi):
        """Return the stack of mixtures ``lo`` to ``hi`` (views; their results unchanged)."""
        part = object.__new__(GMRConditionerStack)
        for name in ("log_weights", "means_in", "means_out", "prec_chol_in", "coef",
                     "cond_cov", "log_norm_in"):
            setattr(part, name, getattr(self, name)[lo:hi])
        return part

    def _predict(self, X_in, return_covariance):
        """Return :meth:`predict` for at most ``_CHUNK`` queries, in one pass."""
        log_h, diff = self._log_resp(X_in)
        h = np.exp(log_h)                                              # (L, K, n)
        # conditional means m_k(x) = mu_k^O + coef_k (x - mu_k^I), shape (L, n_out, K, n)
        if self.n_inputs == 1:
            cond_means = (self.coef[:, :, :, 0].transpose(0, 2, 1)[:, :, :, None]
                          * diff[:, 0][:, None])
        else:                           # per mixture (see _log_resp)
            cond_means = np.stack([np.einsum("koi,ikn->okn", c, d)
                                   for c, d in zip(self.coef, diff)])
        cond_means += self.means_out.transpose(0, 2, 1)[:, :, :, None]
        mean = np.einsum("lkn,lokn->lno", h, cond_means)               # (L, n, n_out)
        if not return_covariance:
            return mean
        n_mix, n_comp, n = h.shape
        n_out = self.n_outputs
        dev = cond_means - mean.transpose(0, 2, 1)[:, :, None, :]     # (L, n_out, K, n)
        hdev = h[:, None] * dev
        cov = np.matmul(h.transpose(0, 2, 1),
                        self.cond_cov.reshape(n_mix, n_comp, n_out * n_out)).reshape(
                            n_mix, n, n_out, n_out)
        for a in range(n_out):
            for b in range(a, n_out):
                term = np.einsum("lkn,lkn->ln", hdev[:, a], dev[:, b])
                cov[:, :, a, b] += term
                if b != a:
                    cov[:, :, b, a] += term
        return mean, cov


def gmr_condition_stack(weights, means, covariances, input_indices, output_indices=None):
    """Precompute the GMR quantities of a stack of mixtures of one shape, for one split.

    :func:`gmr_condition` for L mixtures at once (the lambda path's mixtures at L lambdas):
    every per-component quantity is computed for all mixtures and components in one array
    operation, and row ``l`` of the result is :func:`gmr_condition` of mixture ``l`` to the
    bit.

    Parameters
    ----------
    weights : array-like of shape (L, n_components)
        Mixture weights (non-negative; each row renormalised to sum to 1).
    means : array-like of shape (L, n_components, n_features)
    covariances : array-like of shape (L, n_components, n_features, n_features)
    input_indices, output_indices
        As for :func:`gmr_condition`.

    Returns
    -------
    GMRConditionerStack

    Raises
    ------
    ValueError
        As :func:`gmr_condition`, for any mixture of the stack.
    """
    means = check_array(means, "means", ndim=3)
    n_mix, n_components, n_features = means.shape
    weights = check_array(weights, "weights", ndim=2)
    if weights.shape != (n_mix, n_components):
        raise ValueError(
            f"weights must have shape ({n_mix}, {n_components}), got {weights.shape}."
        )
    if np.any(weights < 0) or not np.all(np.any(weights > 0, axis=1)):
        raise ValueError("weights must be non-negative with a positive sum in every row.")
    covariances = check_array(covariances, "covariances", ndim=4)
    if covariances.shape != (n_mix, n_components, n_features, n_features):
        raise ValueError(
            "covariances must have shape "
            f"{(n_mix, n_components, n_features, n_features)}, got {covariances.shape}."
        )
    weights = weights / weights.sum(axis=1, keepdims=True)
    idx_in, idx_out = _in_out_indices(input_indices, output_indices, n_features)
    n_in = idx_in.size
    s_ii = covariances[:, :, idx_in[:, None], idx_in[None, :]]         # (L, K, n_in, n_in)
    s_oi = covariances[:, :, idx_out[:, None], idx_in[None, :]]        # (L, K, n_out, n_in)
    s_oo = covariances[:, :, idx_out[:, None], idx_out[None, :]]       # (L, K, n_out, n_out)
    try:
        chol = np.linalg.cholesky(0.5 * (s_ii + s_ii.transpose(0, 1, 3, 2)))
    except np.linalg.LinAlgError:
        raise ValueError(
            "covariances must have a positive definite input block for every component; "
            "raise the eigenvalue floor of the mixture."
        ) from None
    if n_in == 1:
        prec_chol = 1.0 / chol
    else:
        prec_chol = np.empty_like(chol)
        for index in np.ndindex(n_mix, n_components):
            inv_l, info = _trtri(chol[index], lower=1)
            prec_chol[index] = inv_l.T
    w = s_oi @ prec_chol                                               # Sigma^OI L^-T
    coef = w @ prec_chol.transpose(0, 1, 3, 2)                         # Sigma^OI Sigma^II^-1
    cond_cov = s_oo - w @ w.transpose(0, 1, 3, 2)
    cond_cov = 0.5 * (cond_cov + cond_cov.transpose(0, 1, 3, 2))
    with np.errstate(divide="ignore"):
        log_weights = np.log(weights)
    return GMRConditionerStack(log_weights, means[:, :, idx_in], means[:, :, idx_out],
                               prec_chol, coef, cond_cov)


def gmr_predict(weights, means, covariances, X_in, input_indices, output_indices=None):
    """Gaussian mixture regression: mean and covariance of the outputs given the inputs.

    Parameters
    ----------
    weights : array-like of shape (n_components,)
        Mixture weights pi_k.
    means : array-like of shape (n_components, n_features)
        Component means.
    covariances : array-like of shape (n_components, n_features, n_features)
        Full component covariances.
    X_in : array-like of shape (n_samples, n_in)
        Query values of the input variables, in the order of ``input_indices``. A 1-D array
        is accepted when there is a single input variable (one query per entry).
    input_indices : int or array-like of int
        Indices of the input variables I.
    output_indices : array-like of int, default=None
        Indices of the output variables O, in the order wanted; None = all the others.

    Returns
    -------
    mean : ndarray of shape (n_samples, n_out)
        ``E[S_O | S_I = x]``.
    covariance : ndarray of shape (n_samples, n_out, n_out)
        ``Cov[S_O | S_I = x]`` (positive semi-definite by construction).

    Raises
    ------
    ValueError
        Bad shapes or indices (see :func:`gmr_condition`), or ``X_in`` with the wrong number
        of columns.

    Examples
    --------
    >>> import numpy as np
    >>> mean, cov = gmr_predict([1.0], [[0.0, 1.0]], [[[1.0, 0.5], [0.5, 1.0]]],
    ...                         [[2.0]], [0], [1])
    >>> mean.round(6).tolist(), cov.round(6).tolist()
    ([[2.0]], [[[0.75]]])
    """
    cond = gmr_condition(weights, means, covariances, input_indices, output_indices)
    try:
        ndim = np.ndim(X_in)
    except ValueError:  # ragged nested lists: let check_array word the error
        ndim = 2
    if ndim == 1 and cond.n_inputs == 1:
        X = check_array(X_in, "X_in", ndim=1)[:, None]
    else:
        X = check_array(X_in, "X_in", ndim=2)
    if X.shape[1] != cond.n_inputs:
        raise ValueError(
            f"X_in must have {cond.n_inputs} columns (one per input index), "
            f"got {X.shape[1]}."
        )
    return cond.predict(X)
