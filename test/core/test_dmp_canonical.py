"""Tests of pndmp_core.dmp._canonical: phase and time grids."""
import re

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from pndmp_core.dmp import DMPSettings, phase, phase_to_time, time_grid


def test_phase_closed_form_end_points():
    s = DMPSettings(s_end=0.03)
    assert phase(0.0, s.alpha_s) == 1.0
    assert_allclose(phase(1.0, s.alpha_s), 0.03, rtol=1e-14)


def test_phase_solves_the_canonical_ode():
    # s' = -alpha s, s(0) = 1, integrated independently.
    alpha = DMPSettings().alpha_s
    x = np.linspace(0.0, 1.0, 11)
    sol = solve_ivp(lambda _, s: -alpha * s, (0.0, 1.0), [1.0], t_eval=x, rtol=1e-12,
                    atol=1e-14)
    assert_allclose(phase(x, alpha), sol.y[0], rtol=1e-9)


def test_phase_to_time_inverts_phase():
    alpha = 3.7
    x = np.linspace(-0.5, 2.0, 17)
    assert_allclose(phase_to_time(phase(x, alpha), alpha), x, atol=1e-14)


def test_phase_to_time_rejects_nonpositive_phase():
    with pytest.raises(ValueError, match=re.escape("s must be > 0, got minimum 0.0.")):
        phase_to_time([0.5, 0.0], 1.0)


def test_phase_rejects_bad_alpha():
    with pytest.raises(ValueError, match=re.escape("alpha must be in (0, inf), got -1.0.")):
        phase(0.5, -1.0)


def test_time_grid_n_points_is_linspace():
    t = time_grid(2.0, n_points=5)
    assert_allclose(t, [0.0, 0.5, 1.0, 1.5, 2.0], rtol=0, atol=0)


def test_time_grid_short_last_step_ends_at_duration():
    t = time_grid(1.0, dt=0.3)
    assert t[-1] == 1.0
    assert_allclose(np.diff(t), [0.3, 0.3, 0.3, 0.1], rtol=1e-12)


def test_time_grid_integer_ratio_has_no_tiny_last_step():
    # 1.0 / 0.1 is 10 in exact arithmetic; round-off must not create an 11th tiny step.
    t = time_grid(1.0, dt=0.1)
    assert t.shape == (11,)
    assert t[-1] == 1.0
    assert_allclose(np.diff(t), 0.1, rtol=1e-9)


@hsettings(max_examples=40, deadline=None)
@given(duration=st.floats(1e-3, 1e3), ratio=st.floats(1.0, 500.0))
def test_time_grid_property_ends_at_duration_with_steps_at_most_dt(duration, ratio):
    dt = duration / ratio
    t = time_grid(duration, dt=dt)
    steps = np.diff(t)
    assert t[0] == 0.0 and t[-1] == duration
    assert np.all(steps > 0)
    assert np.all(steps <= dt * (1 + 1e-9))
    assert_allclose(steps[:-1], dt, rtol=1e-9)


@pytest.mark.parametrize("kwargs, msg", [
    ({}, "exactly one of n_points and dt must be given, got n_points=None, dt=None."),
    ({"n_points": 5, "dt": 0.1},
     "exactly one of n_points and dt must be given, got n_points=5, dt=0.1."),
    ({"n_points": 1}, "n_points must be in [2, inf), got 1."),
    ({"dt": 0.0}, "dt must be in (0, 2], got 0.0."),
    ({"dt": 3.0}, "dt must be in (0, 2], got 3.0."),
])
def test_time_grid_errors(kwargs, msg):
    with pytest.raises(ValueError, match=re.escape(msg)):
        time_grid(2.0, **kwargs)


def test_time_grid_rejects_nonpositive_duration():
    with pytest.raises(ValueError, match=re.escape("duration must be in (0, inf), got 0.0.")):
        time_grid(0.0, n_points=3)
