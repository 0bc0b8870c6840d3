"""Tests of pndmp_core.dmp._rollout: reproduction, goal convergence, settling, units."""
import re

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st
from numpy.testing import assert_allclose

from pndmp_core.dmp import (DMPSettings, amplitude_factors, differentiate, discretise,
                            extract_forcing, rollout, time_grid)


@pytest.fixture(scope="module")
def b_positions(letters_folder):
    """Letter B's positions, (n_demos, 2, 200) (skipped when the letters are absent)."""
    with np.load(letters_folder / "B.npz") as d:
        return d["pos"]


@pytest.fixture
def b_demo(b_positions):
    """Letter B's demo 0: times (200,) in s (dt = 0.01), positions (200, 2), a fresh copy."""
    pos = b_positions[0].T.copy()
    return np.arange(pos.shape[0]) * 0.01, pos


def _synthetic():
    """A smooth 3-D curve that starts and ends at rest, 200 samples over 2 s."""
    t = np.linspace(0.0, 2.0, 200)
    w = 0.5 - 0.5 * np.cos(np.pi * t / 2.0)                       # 0 -> 1, at rest at the ends
    pos = np.column_stack([3.0 * w + 0.8 * np.sin(2 * np.pi * w),
                           -1.0 + 2.0 * w**2,
                           0.5 * np.sin(np.pi * w) ** 2])
    return t, pos


def _extent(pos):
    return float(np.max(np.ptp(pos, axis=0)))


@pytest.mark.parametrize("make", ["letter_B", "synthetic"])
@pytest.mark.parametrize("method", ["foh", "euler"])
def test_reproduces_demonstration_with_its_own_forcing(make, method, request):
    times, pos = request.getfixturevalue("b_demo") if make == "letter_B" else _synthetic()
    settings = DMPSettings()
    fs = extract_forcing(times, pos, settings)
    r = rollout(fs.start, fs.goal, times, fs.applied, settings, method=method)
    rmse = np.sqrt(np.mean((r.position - pos) ** 2))
    assert rmse < 0.01 * _extent(pos)


def test_moving_start_is_reproduced_with_its_initial_velocity(b_positions):
    # Letter B demo 7 is already moving at its first sample: from rest the reproduction is off
    # near x = 1/sqrt(K); with the estimated initial velocity it is accurate.
    pos = b_positions[7].T
    times = np.arange(pos.shape[0]) * 0.01
    settings = DMPSettings()
    fs = extract_forcing(times, pos, settings)
    d1, _ = differentiate(fs.x, pos, settings)
    v0 = d1[0] / fs.duration
    r = rollout(fs.start, fs.goal, times, fs.applied, settings, initial_velocity=v0)
    assert_allclose(r.velocity[0], v0, rtol=1e-13)
    rmse = np.sqrt(np.mean((r.position - pos) ** 2))
    assert rmse < 0.01 * _extent(pos)


def test_foh_reproduction_is_more_accurate_than_euler_on_letter_b(b_demo):
    times, pos = b_demo
    fs = extract_forcing(times, pos)
    err = {m: np.sqrt(np.mean((rollout(fs.start, fs.goal, times, fs.applied, method=m).position
                               - pos) ** 2)) for m in ("foh", "euler")}
    assert err["foh"] < err["euler"]


def test_new_goal_is_reached_with_settle(b_demo):
    times, pos = b_demo
    fs = extract_forcing(times, pos)
    start = fs.start + np.array([2.0, -1.0])
    goal = fs.goal + np.array([-4.0, 3.0])
    r = rollout(start, goal, times, fs.applied, settle=True)
    extent = _extent(np.vstack([r.position[:r.end_index + 1], start, goal]))
    assert r.settled is True
    assert np.all(np.abs(r.position[-1] - goal) < 1e-3 * extent)
    assert r.end_index == times.shape[0] - 1
    assert_allclose(r.goal_error, r.position[r.end_index] - goal, rtol=0, atol=1e-15)


def test_settle_extends_past_t_with_decaying_forcing():
    # A forcing that is large at x = 1 leaves the system far from the goal there.
    settings = DMPSettings()
    times = time_grid(1.5, n_points=101)
    applied = np.full((101, 2), 300.0)
    plain = rollout([0.0, 1.0], [1.0, 1.0], times, applied, settings)
    tol = 1e-6
    r = rollout([0.0, 1.0], [1.0, 1.0], times, applied, settings, settle=tol)
    assert np.all(np.abs(plain.goal_error) > 1.0)             # 300 / K = 3 away
    assert r.settled is True and r.t.shape[0] > 101
    assert_allclose(r.position[:101], plain.position, rtol=1e-13)
    assert_allclose(np.diff(r.t[100:]), 0.015, rtol=1e-9)
    assert np.all(np.abs(r.position[-1] - [1.0, 1.0]) < tol)
    # The continued forcing is a_end * exp(-alpha (x - 1)); recover it from the ODE.
    x = r.t[100:] / 1.5
    e, v = r.position[100:] - 1.0, r.velocity[100:] * 1.5
    a = r.acceleration[100:] * 1.5**2 + settings.stiffness * e + settings.effective_damping * v
    expected = 300.0 * np.exp(-settings.alpha_s * (x - 1.0))
    assert_allclose(a, np.column_stack([expected, expected]), rtol=1e-9)


def test_settle_reports_failure_when_not_settled():
    # 1e-300 cannot be reached in 10 extra durations.
    r = rollout([0.0], [1.0], time_grid(1.0, n_points=11), np.zeros((11, 1)), settle=1e-300)
    assert r.settled is False
    assert r.t[-1] == pytest.approx(11.0, rel=1e-9)


def test_zero_forcing_matches_critically_damped_closed_form():
    # e(x) = e0 (1 + w x) exp(-w x) for e'' = -K e - D e', D = 2 w, e(0) = e0, e'(0) = 0.
    settings = DMPSettings(stiffness=64.0)
    times = time_grid(2.0, dt=0.03)                            # short last step
    r = rollout([1.0, -3.0], [0.0, 1.0], times, np.zeros((times.shape[0], 2)), settings)
    x = times / 2.0
    e0 = np.array([1.0, -4.0])
    e = e0 * ((1 + 8.0 * x) * np.exp(-8.0 * x))[:, None]
    de = e0 * (-64.0 * x * np.exp(-8.0 * x))[:, None]
    assert_allclose(r.position - [0.0, 1.0], e, rtol=1e-12, atol=1e-14)
    assert_allclose(r.velocity * 2.0, de, rtol=1e-12, atol=1e-13)


def test_initial_velocity_matches_closed_form():
    # e(x) = (e0 + (v0 + w e0) x) exp(-w x) with v0 = T * initial velocity (normalised).
    times = time_grid(0.5, n_points=41)
    r = rollout([2.0], [0.0], times, np.zeros((41, 1)), initial_velocity=[3.0])
    x = times / 0.5
    w, e0, v0 = 10.0, 2.0, 3.0 * 0.5
    assert_allclose(r.position[:, 0], (e0 + (v0 + w * e0) * x) * np.exp(-w * x), rtol=1e-12,
                    atol=1e-14)


def test_real_time_units_scale_with_duration(b_demo):
    # The same applied forcing over 2T: same path, velocity / 2, acceleration / 4.
    times, pos = b_demo
    fs = extract_forcing(times, pos)
    r1 = rollout(fs.start, fs.goal, times, fs.applied)
    r2 = rollout(fs.start, fs.goal, 2.0 * times, fs.applied)
    assert_allclose(r2.position, r1.position, rtol=1e-13)
    assert_allclose(r2.velocity, r1.velocity / 2.0, rtol=1e-13, atol=1e-15)
    assert_allclose(r2.acceleration, r1.acceleration / 4.0, rtol=1e-12, atol=1e-12)


def test_velocity_and_acceleration_are_derivatives_of_position():
    times, pos = _synthetic()
    fs = extract_forcing(times, pos)
    r = rollout(fs.start, fs.goal, times, fs.applied)
    h = times[1] - times[0]
    # Central differences err by h^2 |y^(3)| / 6; y^(3) is estimated from the acceleration.
    jerk = np.gradient(r.acceleration, times, axis=0)
    fd = np.gradient(r.position, times, axis=0)
    assert_allclose(r.velocity[1:-1], fd[1:-1], rtol=0, atol=2 * h**2 * np.abs(jerk).max() / 6)
    snap = np.gradient(jerk, times, axis=0)
    fd2 = np.gradient(r.velocity, times, axis=0)
    assert_allclose(r.acceleration[2:-2], fd2[2:-2], rtol=0,
                    atol=2 * h**2 * np.abs(snap).max() / 6)


def test_amplitude_scaling_on_is_affine_equivariant(b_demo):
    # With every dimension scaled, a new start/goal gives the reproduction mapped by
    # y -> y0' + c (y - y0), c = (g' - y0') / (g - y0): reversible.
    times, pos = b_demo
    on = DMPSettings(amplitude_scaling=True, scaling_threshold=0.0)
    fs = extract_forcing(times, pos, on)
    assert fs.scaled.all()
    r = rollout(fs.start, fs.goal, times, fs.applied * fs.scale, on)
    start, goal = np.array([1.0, 2.0]), np.array([-3.0, 5.0])
    c = (goal - start) / (fs.goal - fs.start)
    r_new = rollout(start, goal, times, fs.applied * amplitude_factors(start, goal, fs.scaled),
                    on)
    assert_allclose(r_new.position, start + c * (r.position - fs.start), rtol=1e-9,
                    atol=1e-9 * _extent(r_new.position))
    # and learning again from the new trajectory gives the same scaled force as learning
    # from the reproduction of the original start and goal.
    f_new = extract_forcing(times, r_new.position, on).force
    f_old = extract_forcing(times, r.position, on).force
    assert_allclose(f_new, f_old, rtol=1e-7, atol=1e-7 * np.abs(f_old).max())


def test_amplitude_scaling_off_is_affine_in_the_goal(b_demo):
    # Continuity: with scaling off the rollout depends affinely on (start, goal).
    times, pos = b_demo
    fs = extract_forcing(times, pos)
    g1, g2 = fs.goal + [5.0, 0.0], fs.goal + [-5.0, 2.0]
    r1 = rollout(fs.start, g1, times, fs.applied)
    r2 = rollout(fs.start, g2, times, fs.applied)
    rm = rollout(fs.start, 0.3 * g1 + 0.7 * g2, times, fs.applied)
    assert_allclose(rm.position, 0.3 * r1.position + 0.7 * r2.position, rtol=1e-12, atol=1e-11)


@hsettings(max_examples=30, deadline=None)
@given(n_dims=st.integers(1, 4), n_steps=st.integers(2, 300), seed=st.integers(0, 2**31 - 1),
       scale=st.floats(1e-3, 1e3), method=st.sampled_from(["foh", "euler", "zoh"]))
def test_property_shapes_and_linearity(n_dims, n_steps, seed, scale, method):
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 1.0 + rng.uniform(), n_steps)
    start, goal = rng.normal(size=n_dims), rng.normal(size=n_dims)
    applied = 100 * rng.normal(size=(n_steps, n_dims))
    r = rollout(start, goal, times, applied, method=method)
    for arr in (r.position, r.velocity, r.acceleration):
        assert arr.shape == (n_steps, n_dims)
    assert r.goal_error.shape == (n_dims,)
    assert_allclose(r.position[0], start, rtol=0, atol=0)
    assert_allclose(r.velocity[0], 0.0, rtol=0, atol=0)
    rs = rollout(scale * start, scale * goal, times, scale * applied, method=method)
    tol = 1e-10 * scale * max(1.0, np.abs(r.position).max())
    assert_allclose(rs.position, scale * r.position, rtol=1e-10, atol=tol)


@hsettings(max_examples=25, deadline=None)
@given(n_dims=st.integers(1, 4), scale=st.floats(1e-3, 1e3), seed=st.integers(0, 2**31 - 1),
       differentiator=st.sampled_from(["savgol", "gradient"]))
def test_property_extract_then_rollout_is_scale_equivariant(n_dims, scale, seed,
                                                            differentiator):
    # Positions scaled by c give trajectories scaled by c (scaling off: everything is linear).
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, rng.uniform(0.5, 3.0), 80)
    w = 0.5 - 0.5 * np.cos(np.pi * times / times[-1])
    pos = np.stack([np.sin((k + 1) * np.pi * w) for k in range(3)], axis=1)
    pos = pos @ rng.normal(size=(3, n_dims)) + w[:, None] * rng.normal(size=n_dims)
    settings = DMPSettings(differentiator=differentiator)
    results = []
    for c in (1.0, scale):
        fs = extract_forcing(times, c * pos, settings)
        results.append(rollout(fs.start, fs.goal, times, fs.applied, settings))
    r1, rc = results
    ext = _extent(pos)
    assert_allclose(rc.position, scale * r1.position, rtol=1e-9, atol=1e-9 * scale * ext)
    assert_allclose(rc.velocity, scale * r1.velocity, rtol=1e-9,
                    atol=1e-9 * scale * np.abs(r1.velocity).max())


@hsettings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_steps=st.integers(3, 40),
       method=st.sampled_from(["foh", "euler"]))
def test_property_irregular_grid_matches_step_by_step(seed, n_steps, method):
    # Every step of an irregular grid gets its own discretisation: compose them one by one.
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.5, 1.5, n_steps)) - 0.7
    applied = 50 * rng.normal(size=(n_steps, 2))
    start, goal = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    settings = DMPSettings()
    r = rollout(start, goal, times, applied, settings, method=method)
    T = times[-1] - times[0]
    z = np.stack([start - goal, np.zeros(2)])
    expected = [z]
    for k in range(n_steps - 1):
        phi, p, q = discretise(method, settings.stiffness, settings.effective_damping,
                               (times[k + 1] - times[k]) / T)
        z = phi @ z + np.outer(p, applied[k]) + np.outer(q, applied[k + 1])
        expected.append(z)
    expected = np.array(expected)
    assert_allclose(r.position, expected[:, 0] + goal, rtol=1e-9, atol=1e-9)
    assert_allclose(r.velocity * T, expected[:, 1], rtol=1e-9, atol=1e-8)


@pytest.fixture
def grid():
    return time_grid(1.0, n_points=10)


@pytest.mark.parametrize("case, exc, msg", [
    ("start", ValueError, "start must have shape (2,), got (3,)."),
    ("goal", ValueError, "goal must have shape (2,), got (1,)."),
    ("nan", ValueError, "applied_forcing must contain only finite values, got 1 NaN or inf."),
    ("nan_start", ValueError, "start must contain only finite values, got 1 NaN or inf."),
    ("method", ValueError, "method must be one of 'foh', 'zoh', 'euler', got 'rk4'."),
    ("decreasing", ValueError,
     "times must be strictly increasing, got a step of -0.5 at index 3."),
    ("short", ValueError, "times must have at least 2 rows, got 1."),
    ("rows", ValueError, "applied_forcing must have shape (10, 2), got (9, 2)."),
    ("settle", ValueError, "settle must be in (0, inf), got -1.0."),
    ("settings", TypeError, "settings must be a DMPSettings, got float."),
    ("velocity", ValueError, "initial_velocity must have shape (2,), got (3,)."),
])
def test_errors(grid, case, exc, msg):
    start, goal = np.zeros(2), np.ones(2)
    applied = np.zeros((10, 2))
    kwargs = {}
    times = grid
    if case == "start":
        start = np.zeros(3)
    elif case == "goal":
        goal = np.ones(1)
    elif case == "nan":
        applied[4, 1] = np.nan
    elif case == "nan_start":
        start = np.array([0.0, np.inf])
    elif case == "method":
        kwargs["method"] = "rk4"
    elif case == "decreasing":
        times = grid.copy()
        times[4] = times[3] - 0.5
    elif case == "short":
        times, applied = grid[:1], applied[:1]
    elif case == "rows":
        applied = applied[:9]
    elif case == "settle":
        kwargs["settle"] = -1.0
    elif case == "settings":
        kwargs["settings"] = 1.0
    elif case == "velocity":
        kwargs["initial_velocity"] = np.zeros(3)
    with pytest.raises(exc, match=re.escape(msg)):
        rollout(start, goal, times, applied, **kwargs)


def test_inputs_are_not_mutated(b_demo):
    times, pos = b_demo
    fs = extract_forcing(times, pos)
    applied, t0 = fs.applied.copy(), times.copy()
    rollout(fs.start, fs.goal, times, fs.applied, settle=True)
    assert_allclose(fs.applied, applied, rtol=0, atol=0)
    assert_allclose(times, t0, rtol=0, atol=0)
