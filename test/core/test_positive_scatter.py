"""The signed M-step with the positives' scatter as covariance (negative_covariance option)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from pndmp_core.mixture import PNGaussianMixture, estimate_signed_parameters


def _one_gaussian(seed, n_pos=80, n_neg=40, shift=1.5):
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(n_pos, 2)) @ np.array([[1.0, 0.3], [0.0, 0.5]])
    V = rng.normal(size=(n_neg, 2)) + np.array([shift, -0.5])
    return U, V


@pytest.mark.parametrize("negative_weight", [0.2, 0.45, 0.9])
def test_one_gaussian_matches_the_closed_form(negative_weight):
    U, V = _one_gaussian(0)
    ones_u, ones_v = np.ones((len(U), 1)), np.ones((len(V), 1))
    (w, m, c), info = estimate_signed_parameters(
        U, ones_u, V, ones_v, negative_weight, mass_floor=0.5, covariance_cap=0.25, reg=0.0,
        negative_covariance="positive_scatter")
    # closed form: t = min(lambda, 1 - rho), mu = (ubar - t vbar) / (1 - t),
    # Sigma = cov(U) + (mu - ubar)(mu - ubar)^T
    t = min(negative_weight, 0.5)
    ubar, vbar = U.mean(axis=0), V.mean(axis=0)
    mu = (ubar - t * vbar) / (1 - t)
    sigma = np.cov(U, rowvar=False, bias=True) + np.outer(mu - ubar, mu - ubar)
    assert_allclose(w, [1.0])
    assert_allclose(info["ratio"], [t], rtol=1e-12)
    assert_allclose(m[0], mu, rtol=1e-9)
    assert_allclose(c[0], sigma, rtol=1e-9)
    # the positives' scatter about mu, computed directly
    assert_allclose(c[0], (U - mu).T @ (U - mu) / len(U), rtol=1e-9)
    assert not info["cap_active"].any()


def test_mean_is_the_signed_mean():
    """Both variants share the mean when the cap does not bind (cap disabled here)."""
    U, V = _one_gaussian(1)
    rng = np.random.default_rng(1)
    ru, rv = rng.dirichlet(np.ones(3), len(U)), rng.dirichlet(np.ones(3), len(V))
    out = {}
    for variant in ("signed", "positive_scatter"):
        out[variant] = estimate_signed_parameters(U, ru, V, rv, 0.4, covariance_cap=None,
                                                  negative_covariance=variant)[0]
    assert_allclose(out["signed"][1], out["positive_scatter"][1], rtol=1e-12)
    assert_allclose(out["signed"][0], out["positive_scatter"][0], rtol=1e-12)


@settings(derandomize=True, max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 16), lam=st.floats(0.0, 0.99), shift=st.floats(0.0, 20.0),
       n_components=st.integers(1, 4))
def test_covariance_is_at_least_the_positive_scatter(seed, lam, shift, n_components):
    """PD invariant: Sigma_k - S_k^+ is PSD for every lambda, displacement and weighting."""
    U, V = _one_gaussian(seed, shift=shift)
    rng = np.random.default_rng(seed)
    ru = rng.dirichlet(np.ones(n_components), len(U))
    rv = rng.dirichlet(np.ones(n_components), len(V))
    (w, m, c), info = estimate_signed_parameters(U, ru, V, rv, lam, reg=1e-6,
                                                 negative_covariance="positive_scatter")
    np.linalg.cholesky(c)
    gap = np.linalg.eigvalsh(c - info["scatter_pos"])
    assert gap.min() >= -1e-9 * np.abs(c).max()
    assert_allclose(w.sum(), 1.0)


def test_lambda_zero_is_unchanged():
    U, _ = _one_gaussian(2)
    rng = np.random.default_rng(2)
    ru = rng.dirichlet(np.ones(3), len(U))
    a = estimate_signed_parameters(U, ru, np.zeros((0, 2)), None, 0.0)[0]
    b = estimate_signed_parameters(U, ru, np.zeros((0, 2)), None, 0.0,
                                   negative_covariance="positive_scatter")[0]
    for x, y in zip(a, b):
        assert_array_equal(x, y)


def test_trust_region_recentres_the_positive_scatter():
    U, V = _one_gaussian(3, shift=6.0)
    ones_u, ones_v = np.ones((len(U), 1)), np.ones((len(V), 1))
    mean0 = U.mean(axis=0)[None]
    cov0 = np.cov(U, rowvar=False, bias=True)[None]
    prec0 = np.linalg.inv(np.linalg.cholesky(cov0)).transpose(0, 2, 1)
    (_, m, c), info = estimate_signed_parameters(
        U, ones_u, V, ones_v, 0.5, reg=0.0, reference=(mean0, prec0), trust_region=0.5,
        negative_covariance="positive_scatter")
    assert info["trust_active"][0]
    z = np.linalg.solve(np.linalg.cholesky(cov0[0]), m[0] - mean0[0])
    assert_allclose(np.linalg.norm(z), 0.5, rtol=1e-9)
    assert_allclose(c[0], (U - m[0]).T @ (U - m[0]) / len(U), rtol=1e-9)


def test_fit_is_monotone_and_the_option_is_validated():
    U, V = _one_gaussian(4, shift=2.0)
    m = PNGaussianMixture(2, negative_weight=0.5, negative_covariance="positive_scatter",
                          random_state=0).fit(U, V)
    assert np.all(np.diff(m.objective_history_) >= -1e-12)
    with pytest.raises(ValueError, match="negative_covariance must be one of 'signed', "
                                         "'positive_scatter', got 'other'."):
        PNGaussianMixture(2, negative_covariance="other").fit(U)


def test_pndmp_passes_the_option_to_every_fit_on_the_path():
    import warnings

    from pndmp_core import PNDMP

    x = np.linspace(0.0, 1.0, 60)
    demos = [np.column_stack([np.sin(np.pi * x) * a + x, x ** 2]) for a in (0.9, 1.0, 1.1)]
    negative = np.column_stack([np.sin(np.pi * x) * 1.3 + x, x ** 2])
    plans = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for variant in ("signed", "positive_scatter"):
            model = PNDMP(3, negative_weight=0.5, n_path_steps=1, negative_covariance=variant,
                          settle=False).fit(demos, [negative], dt=0.01)
            assert [f.negative_covariance for f in model.fits_] == [variant] * 2
            plans[variant] = [model.generate(demos[1][0], demos[1][-1], negative_weight=lam)
                              .position for lam in (0.0, 0.5)]
    assert_array_equal(plans["signed"][0], plans["positive_scatter"][0])    # lambda = 0
    assert np.abs(plans["signed"][1] - plans["positive_scatter"][1]).max() > 1e-6
