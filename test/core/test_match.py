"""Tests of pndmp_core.mixture._match (component matching by symmetric KL)."""
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
from scipy.stats import multivariate_normal

from pndmp_core.mixture import match_components, symmetric_kl


def _kl(m0, c0, m1, c1):
    """KL(N0 || N1) by the textbook formula with slogdet and solve."""
    f = len(m0)
    d = m1 - m0
    return 0.5 * (np.trace(np.linalg.solve(c1, c0)) + d @ np.linalg.solve(c1, d) - f
                  + np.linalg.slogdet(c1)[1] - np.linalg.slogdet(c0)[1])


def test_symmetric_kl_matches_textbook_formula(rng, mixture_factory):
    _, ma, ca = mixture_factory(rng, 3, 3)
    _, mb, cb = mixture_factory(rng, 4, 3)
    got = symmetric_kl(ma, ca, mb, cb)
    expected = np.array([[_kl(ma[k], ca[k], mb[j], cb[j]) + _kl(mb[j], cb[j], ma[k], ca[k])
                          for j in range(4)] for k in range(3)])
    assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


def test_symmetric_kl_against_monte_carlo(rng):
    m0, c0 = np.zeros(2), np.array([[1.0, 0.3], [0.3, 0.5]])
    m1, c1 = np.array([0.5, -0.2]), np.array([[0.8, 0.0], [0.0, 1.2]])
    x0 = rng.multivariate_normal(m0, c0, size=50000)
    x1 = rng.multivariate_normal(m1, c1, size=50000)
    p0, p1 = multivariate_normal(m0, c0), multivariate_normal(m1, c1)
    mc = np.mean(p0.logpdf(x0) - p1.logpdf(x0)) + np.mean(p1.logpdf(x1) - p0.logpdf(x1))
    got = symmetric_kl(m0[None], c0[None], m1[None], c1[None])[0, 0]
    assert abs(got - mc) < 0.02          # ~4 Monte Carlo standard errors at 5e4 samples


def test_match_recovers_a_permutation(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 6, 3)
    perm = rng.permutation(6)
    noisy = mu[perm] + 1e-3 * rng.normal(size=mu.shape)
    found = match_components((w, mu, cov), (w[perm], noisy, cov[perm]))
    # component found[k] of b is component k of a
    assert_array_equal(perm[found], np.arange(6))
