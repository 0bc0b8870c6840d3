"""Tests of the phase-binned initialisation (pndmp_core.mixture._phase_bins) and its use."""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from pndmp_core import PNDMP
from pndmp_core.mixture import PNGaussianMixture, phase_bin_labels, phase_bin_mixture


def _joint(rng, n_demos=4, n_points=50):
    """[s, f1, f2] rows of n_demos noisy copies of one curve on a shared phase grid."""
    s = np.exp(-4.6 * np.linspace(0.0, 1.0, n_points))
    rows = [np.column_stack([s, np.sin(6 * s) + 0.05 * rng.normal(size=n_points),
                             s ** 2 + 0.05 * rng.normal(size=n_points)])
            for _ in range(n_demos)]
    return np.concatenate(rows)


@settings(derandomize=True, max_examples=40, deadline=None)
@given(n_samples=st.integers(1, 120), data=st.data())
def test_bins_have_equal_counts_and_ordered_values(n_samples, data):
    n_bins = data.draw(st.integers(1, n_samples))
    seed = data.draw(st.integers(0, 2 ** 16))
    X = np.random.default_rng(seed).normal(size=(n_samples, 3))
    X[:, 1] = np.round(X[:, 1], 1)                         # ties in the binned feature
    labels = phase_bin_labels(X, n_bins, feature=1)
    counts = np.bincount(labels, minlength=n_bins)
    assert counts.sum() == n_samples and counts.max() - counts.min() <= 1
    # every value of bin k is <= every value of bin k + 1
    for k in range(n_bins - 1):
        assert X[labels == k, 1].max() <= X[labels == k + 1, 1].min()


def test_mixture_matches_the_per_bin_moments(rng):
    X = _joint(rng)
    w, m, c = phase_bin_mixture(X, 5, reg=0.0)
    ranks = np.empty(len(X), dtype=int)
    ranks[np.argsort(X[:, 0], kind="stable")] = np.arange(len(X))
    for k in range(5):                                     # 200 rows: 40 per bin
        rows = X[(ranks >= 40 * k) & (ranks < 40 * (k + 1))]
        assert_allclose(w[k], 0.2)
        assert_allclose(m[k], rows.mean(axis=0), rtol=1e-12)
        assert_allclose(c[k], np.cov(rows, rowvar=False, bias=True), rtol=1e-10, atol=1e-15)


def test_phase_means_are_ordered_and_covariances_positive_definite(rng):
    X = _joint(rng)
    X = np.concatenate([X, np.repeat(X[:1], 30, axis=0)])  # a bin of identical rows
    w, m, c = phase_bin_mixture(X, 12, reg=1e-6)
    assert np.all(np.diff(m[:, 0]) >= 0)
    assert_allclose(w.sum(), 1.0)
    eig = np.linalg.eigvalsh(c)
    assert eig.min() >= 1e-6 * (1 - 1e-9)
    np.linalg.cholesky(c)


def test_add_mode_adds_the_floor_to_the_diagonal(rng):
    X = _joint(rng)
    _, _, clip0 = phase_bin_mixture(X, 4, reg=0.0)
    _, _, add = phase_bin_mixture(X, 4, reg=1e-3, reg_mode="add")
    assert_allclose(add - clip0, 1e-3 * np.broadcast_to(np.eye(3), add.shape), atol=1e-15)


def test_estimator_starts_from_the_bins_whatever_the_seed(rng):
    X = _joint(rng)
    fits = [PNGaussianMixture(4, init="phase_bins", random_state=seed, max_iter=1,
                              tol=0.0, standardize=False).fit(X) for seed in (0, 1, 2)]
    for f in fits[1:]:
        assert_array_equal(f.means_, fits[0].means_)
    # the initial objective is L at the binned parameters
    w, m, c = phase_bin_mixture(X, 4)
    ref = PNGaussianMixture(4, init="given", weights_init=w, means_init=m, covariances_init=c,
                            max_iter=1, tol=0.0, standardize=False).fit(X)
    assert_allclose(fits[0].objective_history_, ref.objective_history_, rtol=1e-12)
    assert fits[0].init_n_iter_ == 0


@pytest.mark.parametrize("value, exc, msg", [
    (3, ValueError, "bin_feature must be < n_features (3), got 3."),
    (-1, ValueError, "bin_feature must be in [0, inf), got -1."),
    (0.5, TypeError, "bin_feature must be an integer"),
])
def test_bad_bin_feature_raises(rng, value, exc, msg):
    with pytest.raises(exc, match=msg.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace(".", r"\.")):
        PNGaussianMixture(2, init="phase_bins", bin_feature=value).fit(_joint(rng))


# ---------------------------------------------------------------- PNDMP's default

def _plans(demos, seeds, negatives=(), **kwargs):
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for seed in seeds:
            model = PNDMP(n_components=10, random_state=seed, n_path_steps=1, path_tol=1e-6,
                          settle=False, **kwargs).fit(demos, list(negatives), dt=0.01)
            out.append(model.generate(demos[0][0], demos[0][-1]).position)
    return out


@pytest.mark.parametrize("negative_weight", [0.0, 0.4])
def test_default_plans_do_not_depend_on_random_state(letter_b_demos, negative_weight):
    negatives = [letter_b_demos[9] + 0.5] if negative_weight else []
    plans = _plans(letter_b_demos[:9], (0, None), negatives, negative_weight=negative_weight)
    for p in plans[1:]:
        assert_array_equal(p, plans[0])


def test_pnkmeans_init_plans_do_depend_on_random_state(letter_b_demos):
    """The control: with k-means++ seeding the same fit varies with the seed (method 5.2)."""
    plans = _plans(letter_b_demos, (0, 1), init="pnkmeans")
    extent = np.ptp(np.vstack(letter_b_demos), axis=0).max()
    assert np.abs(plans[1] - plans[0]).max() > 1e-3 * extent
