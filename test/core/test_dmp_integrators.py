"""Tests of pndmp_core.dmp._integrators: discretisations, the recurrence, orders vs solve_ivp."""
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from pndmp_core.dmp import INTEGRATORS, discretise
from pndmp_core.dmp._integrators import integrate, propagate, propagate_loop

K, D = 100.0, 20.0   # critically damped: A has the double eigenvalue -10


def _smooth_input(x):
    """A smooth analytic applied forcing in 2-D, of the size the letters have (~1e3)."""
    return np.column_stack([800.0 * np.sin(7.0 * x) * np.exp(-2.0 * x),
                            500.0 * np.cos(4.0 * x) - 300.0 * x])


def _reference(fun_a, x_eval, z0):
    """solve_ivp of e'' = -K e - D e' + a(x), dimension by dimension, at tight tolerance."""
    n_dims = z0.shape[1]

    def rhs(x, w):
        e, v = w[:n_dims], w[n_dims:]
        return np.concatenate([v, -K * e - D * v + np.ravel(fun_a(x))])

    sol = solve_ivp(rhs, (x_eval[0], x_eval[-1]), np.concatenate([z0[0], z0[1]]),
                    method="DOP853", t_eval=x_eval, rtol=1e-11, atol=1e-12)
    assert sol.success
    return sol.y.T.reshape(-1, 2, n_dims)


def test_integrator_names():
    assert set(INTEGRATORS) == {"foh", "zoh", "euler"}


def test_unknown_method_lists_names():
    msg = "method must be one of 'foh', 'zoh', 'euler', got 'rk4'."
    with pytest.raises(ValueError, match=re.escape(msg)):
        discretise("rk4", K, D, 0.01)


def test_foh_transition_matrix_matches_closed_form():
    # Critically damped: expm(A h) = exp(-w h) [[1 + w h, h], [-w^2 h, 1 - w h]], w = sqrt(K).
    h, w = 0.037, np.sqrt(K)
    phi, _, _ = discretise("foh", K, D, h)
    closed = np.exp(-w * h) * np.array([[1 + w * h, h], [-w**2 * h, 1 - w * h]])
    assert_allclose(phi, closed, rtol=1e-13, atol=1e-16)


def test_foh_and_zoh_agree_for_a_constant_input():
    # P + Q of the FOH is the ZOH input matrix (both integrate exp(A tau) B over the step).
    for h in (1e-3, 0.02, 0.5):
        _, p, q = discretise("foh", K, D, h)
        _, pz, _ = discretise("zoh", K, D, h)
        assert_allclose(p + q, pz, rtol=1e-12, atol=1e-18)
        # and the ZOH input matrix is A^-1 (expm(A h) - I) B (A is invertible here).
        a = np.array([[0.0, 1.0], [-K, -D]])
        assert_allclose(pz, np.linalg.solve(a, (expm(a * h) - np.eye(2)) @ [0.0, 1.0]),
                        rtol=1e-10, atol=1e-18)


def test_discretisation_is_cached_and_read_only():
    a = discretise("foh", K, D, 0.0123)
    b = discretise("foh", K, D, 0.0123)
    assert all(x is y for x, y in zip(a, b))
    with pytest.raises(ValueError):
        a[0][0, 0] = 1.0


@pytest.mark.parametrize("method", sorted(INTEGRATORS))
@pytest.mark.parametrize("n", [1, 2, 3, 10, 250])
def test_propagate_matches_plain_loop(method, n):
    rng = np.random.default_rng(n)
    phi, p, q = discretise(method, K, D, 1.0 / 199)
    z0 = rng.normal(size=(2, 3))
    a = 300.0 * rng.normal(size=(n, 3))
    ref = propagate_loop(phi, p, q, z0, a)
    assert_allclose(propagate(phi, p, q, z0, a), ref, rtol=1e-10,
                    atol=1e-12 * np.abs(ref).max())


def test_euler_is_semi_implicit_euler():
    # An independent, naive implementation of the reference integrator.
    rng = np.random.default_rng(1)
    x = np.linspace(0.0, 1.0, 101)
    a = _smooth_input(x)
    z0 = rng.normal(size=(2, 2))
    e, v = z0[0].copy(), z0[1].copy()
    out = [np.stack([e, v])]
    h = x[1] - x[0]
    for k in range(100):
        v = v + h * (-K * e - D * v + a[k])
        e = e + h * v
        out.append(np.stack([e, v]))
    assert_allclose(integrate(x, a, z0, K, D, "euler"), np.array(out), rtol=1e-10, atol=1e-11)


def test_foh_is_exact_for_piecewise_linear_input_on_a_grid_with_short_last_step():
    # The FOH solves the ODE driven by the linear interpolation of the samples exactly, so it
    # must agree with solve_ivp to the reference's own accuracy. The reference is integrated
    # segment by segment so that the kinks of the input do not degrade it.
    x = np.append(np.arange(0.0, 1.0, 0.07), 1.0)           # last step 0.02, not 0.07
    rng = np.random.default_rng(2)
    a = 400.0 * rng.normal(size=(x.shape[0], 3))
    z0 = np.array([[1.0, -2.0, 0.5], [0.0, 3.0, -1.0]])
    z = integrate(x, a, z0, K, D, "foh")
    ref = [z0]
    for k in range(x.shape[0] - 1):
        def lin(xx, k=k):
            w = (xx - x[k]) / (x[k + 1] - x[k])
            return (1 - w) * a[k] + w * a[k + 1]
        ref.append(_reference(lin, x[k:k + 2], ref[-1])[-1])
    ref = np.array(ref)
    scale = np.abs(ref).max(axis=0)
    # The reference has rtol 1e-11 per segment, 15 segments: allow 1e-10 of the scale.
    assert np.all(np.abs(z - ref) <= 1e-10 * scale)


@pytest.mark.parametrize("method, order", [("foh", 2.0), ("euler", 1.0), ("zoh", 1.0)])
def test_order_of_convergence_against_solve_ivp(method, order):
    z0 = np.array([[0.5, -1.0], [0.0, 0.0]])
    n_fine = 25 * 2**5
    x_fine = np.linspace(0.0, 1.0, n_fine + 1)
    ref = _reference(_smooth_input, x_fine, z0)
    errors, hs = [], []
    for k in range(5):
        n = 25 * 2**k
        x = np.linspace(0.0, 1.0, n + 1)
        z = integrate(x, _smooth_input(x), z0, K, D, method)
        stride = n_fine // n
        errors.append(np.abs(z[:, 0] - ref[::stride, 0]).max())
        hs.append(1.0 / n)
    slope = np.polyfit(np.log(hs[1:]), np.log(errors[1:]), 1)[0]
    assert abs(slope - order) < 0.15, (slope, errors)
