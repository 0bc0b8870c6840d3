"""PNEM's backtracking line search and the evaluation behind it (docs/method.md, 4.7).

The search skips the halvings that the objective's linear regime rules out; every test here
compares it with the plain scan ``beta = 1, 1/2, ..., 2^-30`` (first accepted wins), written
out below as the reference, on directions that are accepted at once, after a few halvings,
within round-off only, or never.
"""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import pndmp_core.mixture._gaussian as gaussian
from pndmp_core.mixture import ConvergenceWarning, PNGaussianMixture
from pndmp_core.mixture._base import (MIN_EXPONENT, _accepts, _blend, _evaluate, _slack,
                                      _stack)
from pndmp_core.mixture._gaussian import log_gaussian_density, precision_cholesky


def _full_scan(U, V, lam, state, new):
    """Reference search: (exponent j of the accepted 2^-j or 30, objective there, accepted)."""
    for j in range(MIN_EXPONENT + 1):
        cand = _evaluate(U, V, new if j == 0 else _blend(state.params, new, 2.0 ** -j), lam)
        if _accepts(state.objective, cand.objective):
            return j, cand.objective, True
    return MIN_EXPONENT, cand.objective, False


def _problem(seed, k, n_features):
    """Positives, negatives and a PNEM fit of them (feature-major, as ``fit`` stores them)."""
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(60 * k, n_features)) + rng.integers(0, 4, size=(60 * k, 1))
    V = rng.normal(size=(20, n_features)) * 0.5 + 2.0
    with warnings.catch_warnings():     # a rough fit is enough: states are moved off it
        warnings.simplefilter("ignore", ConvergenceWarning)
        m = PNGaussianMixture(k, negative_weight=0.5, standardize=False, random_state=seed,
                              max_iter=20).fit(U, V)
    U, V = (np.ascontiguousarray(a.T).T for a in (U, V))
    return rng, U, V, (m.weights_, m.means_, m.covariances_)


def _moved(params, direction, step):
    weights, means, covariances = params
    return weights, means + step * direction, covariances


def _search(U, V, lam, state, new):
    return PNGaussianMixture(1)._line_search(U, V, lam, state, new)


@settings(max_examples=40)
@given(seed=st.integers(0, 2**16), k=st.integers(1, 4), n_features=st.integers(1, 4),
       log_step=st.floats(-15.0, 0.5), away=st.booleans())
def test_search_returns_what_the_full_scan_returns(seed, k, n_features, log_step, away):
    # a state off the fit along a direction and a move further away (a descent direction
    # whose deficit is linear in beta: rejected, accepted within round-off, or a stall) or
    # back towards it (accepted at once or after a few halvings)
    rng, U, V, fitted = _problem(seed, k, n_features)
    direction = rng.normal(size=fitted[1].shape)
    lam = 0.5
    state = _evaluate(U, V, _moved(fitted, direction, 0.3), lam)
    new = _moved(state.params, direction, (1.0 if away else -1.0) * 10.0 ** log_step)
    cand, beta, tries = _search(U, V, lam, state, new)
    j, objective, accepted = _full_scan(U, V, lam, state, new)
    assert _accepts(state.objective, cand.objective) == accepted
    assert cand.objective == objective
    assert beta == 2.0 ** -j
    assert tries <= j


def test_a_stall_costs_a_few_evaluations_not_thirty():
    rng, U, V, fitted = _problem(0, 2, 2)
    direction = rng.normal(size=fitted[1].shape)
    state = _evaluate(U, V, _moved(fitted, direction, 0.3), 0.5)
    new = _moved(state.params, direction, 1.0)
    j, objective, accepted = _full_scan(U, V, 0.5, state, new)
    assert not accepted and j == MIN_EXPONENT
    cand, beta, tries = _search(U, V, 0.5, state, new)
    assert cand.objective == objective and beta == 2.0 ** -MIN_EXPONENT
    assert tries < 10


def test_a_round_off_acceptance_deep_in_the_scan_is_found():
    # a move so small that its (linear) deficit falls below the acceptance slack near 2^-20
    rng, U, V, fitted = _problem(1, 2, 2)
    direction = rng.normal(size=fitted[1].shape)
    state = _evaluate(U, V, _moved(fitted, direction, 0.3), 0.5)
    probe = _evaluate(U, V, _moved(state.params, direction, 1e-6), 0.5)
    slope = (probe.objective - state.objective) / 1e-6
    step = _slack(state.objective) * 2.0 ** 20 / abs(slope)
    new = _moved(state.params, direction, step)
    j, objective, accepted = _full_scan(U, V, 0.5, state, new)
    assert accepted and 15 <= j < MIN_EXPONENT
    cand, beta, tries = _search(U, V, 0.5, state, new)
    assert cand.objective == objective and beta == 2.0 ** -j
    assert tries < j


@settings(max_examples=20)
@given(seed=st.integers(0, 2**16), k=st.integers(1, 5), n_features=st.integers(1, 5))
def test_stacked_evaluation_is_the_separate_one(seed, k, n_features):
    rng, U, V, fitted = _problem(seed, k, n_features)
    separate = _evaluate(U, V, fitted, 0.7)
    stacked = _evaluate(U, V, fitted, 0.7, _stack(U, V))
    assert stacked.objective == separate.objective
    for name in ("lpn_u", "lpn_v", "log_resp_u", "log_resp_v"):
        np.testing.assert_array_equal(getattr(stacked, name), getattr(separate, name))


@settings(max_examples=20)
@given(seed=st.integers(0, 2**16), k=st.integers(1, 8), n_features=st.integers(1, 5),
       n_samples=st.integers(1, 400), fortran=st.booleans())
def test_density_one_stacked_product_equals_the_per_component_loop(seed, k, n_features,
                                                                   n_samples, fortran):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_samples, n_features)) * 3.0
    X = np.asfortranarray(X) if fortran else X
    means = rng.normal(size=(k, n_features))
    a = rng.normal(size=(k, n_features, n_features))
    prec = precision_cholesky(a @ a.transpose(0, 2, 1) + 0.1 * np.eye(n_features))
    stacked = log_gaussian_density(X, means, prec_chol=prec)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(gaussian, "_STACKED_MAX", 0)
        looped = log_gaussian_density(X, means, prec_chol=prec)
    np.testing.assert_array_equal(stacked, looped)
