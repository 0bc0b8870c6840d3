"""Adjusting the negative weight at request time: the lambda path (docs/method.md, section 6).

Training at one lambda gives one trajectory. To let an operator dial "how far from the
negatives" continuously, without retraining and beyond the lambda where PNEM is stable, the
mixture is trained on a grid lambda_0 = 0 < lambda_1 < ... < lambda_m (each fit warm-started
from the previous one, components matched to the previous step), and any query lambda* is
answered by interpolating the parameters in the log-Euclidean chart

    phi(theta) = [log pi_k - mean_k log pi_k,  mu_k,  logm(Sigma_k)]

piecewise linearly for lambda* <= lambda_m and linearly along the last segment beyond it, up
to ``max_negative_weight``. The chart is not coordinate-invariant, so every parameter set on
the path is kept in the one standardised frame of the positives; ``LambdaPath.at`` maps the
result back to data units. Positive definiteness survives the way back (softmax and the
symmetric matrix exponential), and the eigenvalue floor is applied again afterwards.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .validation import check_scalar

__all__ = [
    "MixtureParams",
    "LambdaPath",
    "to_chart",
    "from_chart",
    "sym_logm",
    "sym_expm",
]


@dataclass(frozen=True)
class MixtureParams:
    """Parameters of a Gaussian mixture: weights (K,), means (K, F), covariances (K, F, F)."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray

    def permuted(self, permutation):
        p = np.asarray(permutation)
        return MixtureParams(self.weights[p], self.means[p], self.covariances[p])

    def to_dict(self):
        return {
            "weights": self.weights.tolist(),
            "means": self.means.tolist(),
            "covariances": self.covariances.tolist(),
        }

    @classmethod
    def from_dict(cls, d):
        return cls(
            np.asarray(d["weights"], dtype=float),
            np.asarray(d["means"], dtype=float),
            np.asarray(d["covariances"], dtype=float),
        )


def sym_logm(matrices):
    """Matrix logarithm of symmetric positive-definite matrices, shape (..., F, F), via eigh."""
    w, v = np.linalg.eigh(matrices)
    return np.einsum("...ij,...j,...kj->...ik", v, np.log(w), v)


def sym_expm(matrices, floor=0.0):
    """Matrix exponential of symmetric matrices via eigh, eigenvalues floored at ``floor``."""
    sym = 0.5 * (matrices + np.swapaxes(matrices, -1, -2))
    w, v = np.linalg.eigh(sym)
    w = np.maximum(np.exp(w), floor)
    return np.einsum("...ij,...j,...kj->...ik", v, w, v)


def to_chart(params):
    """Map mixture parameters to the log-Euclidean chart.

    Returns
    -------
    tuple of ndarray
        ``(centred_log_weights (K,), means (K, F), log_covariances (K, F, F))``.
    """
    log_w = np.log(params.weights)
    return log_w - log_w.mean(), params.means.copy(), sym_logm(params.covariances)


def from_chart(chart, floor=0.0):
    """Inverse of :func:`to_chart`: softmax of the weights, ``expm`` of the log-covariances.

    The chart's arrays may carry leading axes (stacked mixtures: weights (..., K), means
    (..., K, F), log-covariances (..., K, F, F)); each mixture's result is the unstacked one's.
    """
    log_w, means, log_cov = chart
    w = np.exp(log_w - log_w.max(axis=-1, keepdims=True))
    return MixtureParams(w / w.sum(axis=-1, keepdims=True), np.array(means, copy=True),
                         sym_expm(log_cov, floor))


@dataclass
class LambdaPath:
    """Mixture parameters along a grid of negative weights, in standardised coordinates.

    Parameters
    ----------
    negative_weights : ndarray of shape (n_grid,)
        Strictly increasing grid, starting at 0.
    params : list of MixtureParams
        Parameters at each grid point, in the standardised frame of the positives.
    center, scale : ndarray of shape (n_features,)
        The standardiser: data = center + scale * standardised.
    max_negative_weight : float
        Largest lambda* that :meth:`at` accepts (extrapolation limit).
    reg : float
        Eigenvalue floor re-applied after mapping back from the chart (standardised units).
    permutations : list of list of int
        Non-identity component permutations applied while matching grid steps (for the record).
    """

    negative_weights: np.ndarray
    params: list
    center: np.ndarray
    scale: np.ndarray
    max_negative_weight: float = 2.0
    reg: float = 1e-6
    permutations: list = field(default_factory=list)

    def __post_init__(self):
        self.negative_weights = np.asarray(self.negative_weights, dtype=float)
        if self.negative_weights.ndim != 1 or len(self.negative_weights) != len(self.params):
            raise ValueError(
                "negative_weights must be 1-D with one entry per parameter set, got "
                f"{self.negative_weights.shape} for {len(self.params)} sets."
            )
        if self.negative_weights[0] != 0.0 or np.any(np.diff(self.negative_weights) <= 0):
            raise ValueError(
                "negative_weights must start at 0 and increase strictly, got "
                f"{self.negative_weights.tolist()}."
            )
        self._charts = [to_chart(p) for p in self.params]
        self._cache = {}

    @property
    def trained_max(self):
        """Largest negative weight on the trained grid (lambda_m)."""
        return float(self.negative_weights[-1])

    def standardised_at(self, negative_weight):
        """Parameters at ``negative_weight`` in standardised coordinates."""
        lam = check_scalar(negative_weight, "negative_weight", low=0.0)
        if lam > self.max_negative_weight and len(self.params) > 1:
            raise ValueError(
                f"negative_weight must be in [0, {self.max_negative_weight:g}] (the "
                f"extrapolation limit max_negative_weight), got {lam!r}."
            )
        grid = self.negative_weights
        if len(grid) == 1:
            return self.params[0]
        hit = np.flatnonzero(grid == lam)
        if hit.size:
            return self.params[int(hit[0])]
        # segment index: interpolation inside the grid, the last segment beyond it
        i = min(int(np.searchsorted(grid, lam, side="right")) - 1, len(grid) - 2)
        t = (lam - grid[i]) / (grid[i + 1] - grid[i])
        a, b = self._charts[i], self._charts[i + 1]
        chart = tuple((1.0 - t) * pa + t * pb for pa, pb in zip(a, b))
        return from_chart(chart, floor=self.reg)

    def standardised_at_many(self, negative_weights):
        """Return the parameters at several negative weights, standardised, stacked.

        Row ``l`` of each array is :meth:`standardised_at` ``(negative_weights[l])`` to the
        bit: the same interpolation, softmax and symmetric matrix exponential, each computed
        for all the lambdas (and components) in one call.

        Parameters
        ----------
        negative_weights : array-like of float, shape (n_lambdas,)
            Each in [0, max_negative_weight] (any value when the grid has one point).

        Returns
        -------
        weights : ndarray of shape (n_lambdas, n_components)
        means : ndarray of shape (n_lambdas, n_components, n_features)
        covariances : ndarray of shape (n_lambdas, n_components, n_features, n_features)

        Raises
        ------
        ValueError
            If a negative weight is not finite, negative or above ``max_negative_weight``.
        """
        lams = np.asarray(negative_weights, dtype=float)
        if lams.ndim != 1:
            raise ValueError(f"negative_weights must be 1-D, got shape {lams.shape}.")
        if lams.size and not (np.isfinite(lams).all() and lams.min() >= 0.0):
            for lam in lams[~np.isfinite(lams) | (lams < 0.0)]:
                check_scalar(float(lam), "negative_weight", low=0.0)    # its message
        grid = self.negative_weights
        if len(grid) > 1 and lams.size and lams.max() > self.max_negative_weight:
            lam = float(lams[np.argmax(lams > self.max_negative_weight)])
            raise ValueError(
                f"negative_weight must be in [0, {self.max_negative_weight:g}] (the "
                f"extrapolation limit max_negative_weight), got {lam!r}."
            )
        if len(grid) == 1:
            p = self.params[0]
            return tuple(np.repeat(a[None], len(lams), axis=0)
                         for a in (p.weights, p.means, p.covariances))
        # the first grid point >= lam: lam itself (a trained fit) or the segment's end
        hit = np.searchsorted(grid, lams, side="left")
        on_grid = grid[np.minimum(hit, len(grid) - 1)] == lams
        off = ~on_grid
        if off.any():
            lam = lams[off]
            # segment index: interpolation inside the grid, the last segment beyond it
            i = np.minimum(hit[off] - 1, len(grid) - 2)
            t = (lam - grid[i]) / (grid[i + 1] - grid[i])
            stacks = getattr(self, "_chart_stacks", None)
            if stacks is None:
                stacks = self._chart_stacks = tuple(
                    np.stack([chart[j] for chart in self._charts]) for j in range(3))
            chart = []
            for stack in stacks:
                ti = t.reshape((-1,) + (1,) * (stack.ndim - 1))
                chart.append((1.0 - ti) * stack[i] + ti * stack[i + 1])
            p = from_chart(chart, floor=self.reg)
            if not on_grid.any():
                return p.weights, p.means, p.covariances
        first = self.params[0]
        L, (K, F) = len(lams), first.means.shape
        weights = np.empty((L, K))
        means = np.empty((L, K, F))
        covariances = np.empty((L, K, F, F))
        if off.any():
            weights[off], means[off], covariances[off] = p.weights, p.means, p.covariances
        for g in set(hit[on_grid].tolist()):
            rows = on_grid & (hit == g)
            p = self.params[g]
            weights[rows], means[rows], covariances[rows] = p.weights, p.means, p.covariances
        return weights, means, covariances

    def at_many(self, negative_weights):
        """Return the parameters at several negative weights in data units, stacked.

        Row ``l`` of each array is the corresponding array of :meth:`at`
        ``(negative_weights[l])`` to the bit (see :meth:`standardised_at_many`).

        Returns
        -------
        weights : ndarray of shape (n_lambdas, n_components)
        means : ndarray of shape (n_lambdas, n_components, n_features)
            Data units.
        covariances : ndarray of shape (n_lambdas, n_components, n_features, n_features)
            Data units squared.
        """
        weights, means, covariances = self.standardised_at_many(negative_weights)
        return (weights, self.center + means * self.scale,
                covariances * np.outer(self.scale, self.scale))

    def at(self, negative_weight):
        """Parameters at ``negative_weight`` in data units (cached per value).

        Raises
        ------
        ValueError
            If ``negative_weight`` is negative or above ``max_negative_weight``.
        """
        key = float(negative_weight) if np.isscalar(negative_weight) else negative_weight
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        p = self.standardised_at(negative_weight)
        out = MixtureParams(
            p.weights.copy(),
            self.center + p.means * self.scale,
            p.covariances * np.outer(self.scale, self.scale),
        )
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out
        return out

    def to_dict(self):
        return {
            "negative_weights": self.negative_weights.tolist(),
            "params": [p.to_dict() for p in self.params],
            "center": self.center.tolist(),
            "scale": self.scale.tolist(),
            "max_negative_weight": self.max_negative_weight,
            "reg": self.reg,
            "permutations": [list(map(int, p)) for p in self.permutations],
        }

    @classmethod
    def from_dict(cls, d):
        return cls(
            negative_weights=np.asarray(d["negative_weights"], dtype=float),
            params=[MixtureParams.from_dict(p) for p in d["params"]],
            center=np.asarray(d["center"], dtype=float),
            scale=np.asarray(d["scale"], dtype=float),
            max_negative_weight=float(d["max_negative_weight"]),
            reg=float(d["reg"]),
            permutations=[list(p) for p in d.get("permutations", [])],
        )


def _params_of(mixture):
    return MixtureParams(mixture.weights_.copy(), mixture.means_.copy(),
                         mixture.covariances_.copy())


def fit_lambda_path(X_pos, X_neg, negative_weights, *, n_components, mixture_kwargs=None,
                    path_tol=1e-8, max_negative_weight=2.0, lambda0=None, lambda0_warm=None):
    """Train the mixture along a grid of negative weights by continuation.

    Parameters
    ----------
    X_pos : ndarray of shape (n_pos, n_features)
        Positive samples.
    X_neg : ndarray of shape (n_neg, n_features) or None
        Negative samples (None or empty: only the lambda = 0 fit is made).
    negative_weights : array-like of shape (n_grid,)
        Grid starting at 0, strictly increasing, every value < 1.
    n_components : int
        Mixture components.
    mixture_kwargs : dict or None
        Further :class:`~pndmp_core.mixture.PNGaussianMixture` settings.
    path_tol : float
        Tolerance of the fits at lambda > 0 (tighter than usual: the extrapolation slope
        amplifies convergence error).
    max_negative_weight : float
        Extrapolation limit stored in the returned path.
    lambda0 : MixtureParams or None
        Use these data-unit parameters as the lambda = 0 model instead of fitting it (the
        lambda = 0 fit depends only on the positives, so a refit with new negatives keeps it).
    lambda0_warm : MixtureParams or None
        Warm start of the lambda = 0 fit (refit after new positives).

    Returns
    -------
    path : LambdaPath
        Parameters on the grid in the standardised frame of the positives.
    fits : list of PNGaussianMixture
        The fitted estimators (lambda = 0 first; absent when ``lambda0`` was given).
    """
    from .mixture import PNGaussianMixture, Standardizer, match_components

    kwargs = dict(mixture_kwargs or {})
    grid = np.asarray(negative_weights, dtype=float)
    fits = []
    if lambda0 is None:
        kw0 = dict(kwargs)
        if lambda0_warm is not None:
            kw0.update(init="given", weights_init=lambda0_warm.weights,
                       means_init=lambda0_warm.means, covariances_init=lambda0_warm.covariances)
        m0 = PNGaussianMixture(n_components, negative_weight=0.0, **kw0).fit(X_pos)
        fits.append(m0)
        lambda0 = _params_of(m0)
    params = [lambda0]
    permutations = []
    has_negatives = X_neg is not None and len(X_neg) > 0
    if len(grid) > 1 and not has_negatives:
        grid = grid[:1]
    reference = (lambda0.weights, lambda0.means, lambda0.covariances)
    for lam in grid[1:]:
        prev = params[-1]
        kw = dict(kwargs, tol=path_tol, init="given", weights_init=prev.weights,
                  means_init=prev.means, covariances_init=prev.covariances,
                  trust_region_reference=reference)
        m = PNGaussianMixture(n_components, negative_weight=float(lam), **kw).fit(X_pos, X_neg)
        fits.append(m)
        p = _params_of(m)
        perm = np.asarray(match_components(
            (prev.weights, prev.means, prev.covariances), (p.weights, p.means, p.covariances)))
        if np.any(perm != np.arange(len(perm))):
            p = p.permuted(perm)
            permutations.append(perm.tolist())
        params.append(p)
    # the one frame of the chart: the positives' standardiser (the mixture's own)
    std = Standardizer.fit(X_pos)
    center, scale = std.center, std.scale
    standardised = [MixtureParams(*std.params_to_standard(p.weights, p.means, p.covariances))
                    for p in params]
    reg = float(kwargs.get("reg", 1e-6))
    path = LambdaPath(grid, standardised, center, scale, max_negative_weight=max_negative_weight,
                      reg=reg, permutations=permutations)
    return path, fits
