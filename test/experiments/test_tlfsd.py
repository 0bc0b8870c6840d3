"""Tests of pndmp_experiments.tlfsd: the TLFSD baseline (QP solve, failure weights, estimator)."""
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from pndmp_experiments.tlfsd import TLFSD, failure_weights, tlfsd_solve


def _spd(rng, n, d, scale=1.0):
    a = rng.normal(size=(n, d, d))
    return scale * (a @ a.transpose(0, 2, 1) / d + 0.3 * np.eye(d))


def _problem(seed, n=12, d=2):
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 1, n)
    mu_s = np.column_stack([np.sin(3 * x + k) for k in range(d)]) * 2.0
    mu_f = mu_s + rng.normal(scale=1.0, size=(n, d))
    return rng, mu_s, _spd(rng, n, d, 0.2), mu_f, _spd(rng, n, d, 0.3)


def _quad(diff, cov):
    """Per point ``diff_i^T cov_i^-1 diff_i`` (one batched solve)."""
    return np.einsum("ni,ni->n", diff, np.linalg.solve(cov, diff[..., None])[..., 0])


def _objective(xi, mu_s, cov_s, start, goal, k, mu_f=None, cov_f=None, w=None):
    """The TLFSD objective written out directly (a batched linear solve per term)."""
    full = np.vstack([start, xi.reshape(-1, len(start)), goal])
    j = np.sum(_quad(full - mu_s, cov_s))
    if w is not None:
        j -= np.sum(w * _quad(full - mu_f, cov_f))
    return j + 0.5 * k * np.sum(np.diff(full, axis=0) ** 2)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 5.0), st.integers(1, 3))
def test_tlfsd_solve_matches_numerical_minimiser(seed, k, d):
    rng, mu_s, cov_s, mu_f, cov_f = _problem(seed, d=d)
    w = failure_weights(mu_s, cov_s, mu_f, cov_f, failure_weight=1.0, pd_margin=0.5)
    start, goal = mu_s[0] + 0.3, mu_s[-1] - 0.2
    xi = tlfsd_solve(mu_s, cov_s, start, goal, k, mu_f, cov_f, w)
    np.testing.assert_array_equal(xi[0], start)
    np.testing.assert_array_equal(xi[-1], goal)
    res = minimize(_objective, mu_s[1:-1].ravel(), args=(mu_s, cov_s, start, goal, k, mu_f,
                                                         cov_f, w),
                   method="BFGS", options=dict(gtol=1e-10, maxiter=5000))
    np.testing.assert_allclose(xi[1:-1].ravel(), res.x, atol=1e-5)
    assert _objective(xi[1:-1].ravel(), mu_s, cov_s, start, goal, k, mu_f, cov_f, w) \
        <= res.fun + 1e-9


def test_tlfsd_solve_without_failures_and_smoothing_is_the_success_mean():
    _, mu_s, cov_s, _, _ = _problem(3)
    xi = tlfsd_solve(mu_s, cov_s, mu_s[0], mu_s[-1], 0.0)
    np.testing.assert_allclose(xi, mu_s, atol=1e-12)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_failure_term_grows_with_its_weight(seed):
    # For J_t = F - t G with minimiser x_t, G(x_t) is non-decreasing in t (compare
    # J_t(x_t) <= J_t(x_u) and J_u(x_u) <= J_u(x_t)): the path moves away from the failures.
    _, mu_s, cov_s, mu_f, cov_f = _problem(seed)
    w = failure_weights(mu_s, cov_s, mu_f, cov_f, failure_weight=1.0, pd_margin=0.9)
    g = []
    for t in np.linspace(0.0, 1.0, 6):
        xi = tlfsd_solve(mu_s, cov_s, mu_s[0], mu_s[-1], 1.0, mu_f, cov_f, t * w)
        df = xi - mu_f
        g.append(np.sum(w * np.einsum("ni,nij,nj->n", df, np.linalg.inv(cov_f), df)))
    assert np.all(np.diff(g) >= -1e-9 * max(1.0, max(g)))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 3.0), st.floats(0.05, 0.95))
def test_failure_weights_bounded_and_convex(seed, weight, margin):
    _, mu_s, cov_s, mu_f, cov_f = _problem(seed)
    w = failure_weights(mu_s, cov_s, mu_f, cov_f, failure_weight=weight, pd_margin=margin)
    assert np.all(w >= 0) and np.all(w <= weight + 1e-15)
    # every pointwise term P_s - w P_f >= (1 - margin) P_s
    for i in range(len(w)):
        p_s, p_f = np.linalg.inv(cov_s[i]), np.linalg.inv(cov_f[i])
        eig = np.linalg.eigvalsh(p_s - w[i] * p_f - (1 - margin) * p_s)
        assert eig.min() >= -1e-9 * np.abs(eig).max()


def test_failure_weights_vanish_where_means_coincide():
    _, mu_s, cov_s, _, cov_f = _problem(1)
    np.testing.assert_allclose(failure_weights(mu_s, cov_s, mu_s, cov_f), 0.0, atol=0)


# --------------------------------------------------------------------------- estimator

def _lines(rng, n_demos, offset=0.0, bump=0.0):
    x = np.linspace(0.0, 1.0, 100)
    demos = []
    for _ in range(n_demos):
        y = offset + bump * np.sin(np.pi * x) ** 2 + rng.normal(scale=0.05) * np.sin(np.pi * x)
        demos.append((2.0 * x, np.column_stack([10 * x, y])))
    return demos


def test_tlfsd_without_failures_follows_the_success_gmr():
    rng = np.random.default_rng(0)
    pos = _lines(rng, 6)
    model = TLFSD(3, smoothness=0.0, random_state=0).fit(pos)
    traj = model.generate(pos[0][1][0], pos[0][1][-1], n_points=50)
    from pndmp_core.gmr import gmr_predict
    m = model.success_
    mean, _ = gmr_predict(m.weights_, m.means_, m.covariances_, np.linspace(0, 1, 50)[:, None],
                          [0], [1, 2])
    np.testing.assert_allclose(traj.position[1:-1], mean[1:-1], atol=1e-9)
    np.testing.assert_array_equal(traj.position[0], pos[0][1][0])
    np.testing.assert_allclose(traj.t[-1], 2.0)
    assert traj.force_covariance.shape == (50, 2, 2)


def test_tlfsd_moves_away_from_failures():
    rng = np.random.default_rng(1)
    pos = _lines(rng, 6)
    neg = _lines(rng, 2, bump=1.0)  # failures bulge upward in the middle
    start, goal = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    plain = TLFSD(3, random_state=0).fit(pos).generate(start, goal)
    model = TLFSD(3, random_state=0).fit(pos, neg)
    pushed = model.generate(start, goal)
    mid = slice(80, 120)
    assert pushed.position[mid, 1].mean() < plain.position[mid, 1].mean() - 0.01
    # negative_weight=0 at request time switches the failure term off
    np.testing.assert_allclose(model.generate(start, goal, negative_weight=0.0).position,
                               plain.position, atol=1e-9)


def test_tlfsd_partial_fit_equals_fit_with_all():
    rng = np.random.default_rng(2)
    pos = _lines(rng, 5)
    neg = _lines(rng, 2, bump=1.0)
    a = TLFSD(2, random_state=0).fit(pos, neg[:1]).partial_fit(negatives=neg[1:])
    b = TLFSD(2, random_state=0).fit(pos, neg)
    start, goal = np.zeros(2), np.array([10.0, 0.0])
    np.testing.assert_allclose(a.generate(start, goal).position, b.generate(start, goal).position,
                               atol=1e-12)


def test_tlfsd_errors():
    with pytest.raises(ValueError, match=re.escape(
            "This TLFSD instance is not fitted yet; call 'fit' before using 'generate'.")):
        TLFSD().generate([0, 0], [1, 1])
    with pytest.raises(ValueError, match=re.escape(
            "positives must contain at least one demonstration, got 0.")):
        TLFSD().fit([])
    with pytest.raises(ValueError, match=re.escape("pd_margin must be in (0, 1), got 1.0.")):
        TLFSD(pd_margin=1.0).fit([np.zeros((5, 2))])
    rng = np.random.default_rng(0)
    model = TLFSD(2, random_state=0).fit(_lines(rng, 3))
    with pytest.raises(ValueError, match=re.escape(
            "start and goal must have shape (2,), got (3,) and (2,).")):
        model.generate([0, 0, 0], [1, 1])
    with pytest.raises(ValueError, match=re.escape(
            "demonstration 1 must have 2 dimensions like the first positive, got 3.")):
        TLFSD(2).fit([np.zeros((5, 2)), np.zeros((5, 3))])
