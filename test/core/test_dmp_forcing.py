"""Tests of pndmp_core.dmp._forcing: force extraction and amplitude scaling."""
import re

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st
from numpy.testing import assert_allclose

from pndmp_core.dmp import (DMPSettings, amplitude_factors, extract_forcing, phase,
                            scaled_dimensions)


@pytest.fixture
def letter(letters_folder):
    """``letter(name, i=0)``: demo ``i`` of a 2D letter as (pos, vel, acc), each (200, 2)
    (skipped when the letters are absent)."""
    def load(name, i=0):
        with np.load(letters_folder / f"{name}.npz") as d:
            return d["pos"][i].T, d["vel"][i].T, d["acc"][i].T

    return load


def _cubic(times):
    """Cubic positions in 2-D with their analytic real-time derivatives."""
    c = np.array([[0.3, -1.2], [2.0, 0.5], [-0.7, 1.1], [0.25, -0.4]])   # coefficients of t^k
    t = times[:, None]
    y = c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3
    v = c[1] + 2 * c[2] * t + 3 * c[3] * t**2
    a = 2 * c[2] + 6 * c[3] * t
    return y, v, a


def _analytic_applied(times, y, v, a, settings, goal):
    T = times[-1] - times[0]
    return (T**2 * a - settings.stiffness * (goal - y)
            + settings.effective_damping * T * v)


def test_savgol_is_exact_on_a_cubic():
    # A polynomial of degree <= savgol_order is fitted exactly by every window (edges too).
    times = np.linspace(0.5, 2.5, 40)
    y, v, a = _cubic(times)
    settings = DMPSettings(differentiator="savgol")
    fs = extract_forcing(times, y, settings)
    expected = _analytic_applied(times, y, v, a, settings, y[-1])
    assert_allclose(fs.applied, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
    assert_allclose(fs.force, expected / phase(fs.x, settings.alpha_s)[:, None], rtol=1e-9)


def test_gradient_on_a_cubic_converges_at_second_order_inside():
    errs = []
    for n in (41, 81, 161):
        times = np.linspace(0.0, 2.0, n)
        y, v, a = _cubic(times)
        fs = extract_forcing(times, y, DMPSettings(differentiator="gradient"))
        expected = _analytic_applied(times, y, v, a, DMPSettings(), y[-1])
        errs.append(np.abs(fs.applied - expected)[3:-3].max())   # one-sided ends are first order
    slopes = -np.diff(np.log(errs)) / np.log(2.0)
    assert np.all(slopes > 1.8), slopes


def test_supplied_derivatives_match_gradient_on_letters(letter):
    # The letters' vel/acc were made with np.gradient: both paths must agree.
    pos, vel, acc = letter("B")
    times = np.arange(pos.shape[0]) * 0.01
    settings = DMPSettings(differentiator="gradient")
    a = extract_forcing(times, pos, settings, velocities=vel, accelerations=acc)
    b = extract_forcing(times, pos, settings)
    assert_allclose(a.applied, b.applied, rtol=1e-9, atol=1e-9 * np.abs(b.applied).max())


def test_fields_phase_time_and_defaults(letter):
    pos, _, _ = letter("E")
    times = 3.0 + np.arange(pos.shape[0]) * 0.01
    settings = DMPSettings(s_end=0.05)
    fs = extract_forcing(times, pos, settings)
    assert fs.x[0] == 0.0 and fs.x[-1] == 1.0
    assert fs.duration == pytest.approx(1.99, rel=1e-12)
    assert_allclose(fs.phase, np.exp(np.log(0.05) * fs.x), rtol=1e-13)
    assert_allclose(fs.applied, fs.phase[:, None] * fs.force, rtol=1e-13)
    assert_allclose(fs.start, pos[0])
    assert_allclose(fs.goal, pos[-1])
    assert not fs.scaled.any() and np.all(fs.scale == 1.0)


def test_explicit_goal_enters_linearly(letter):
    pos, _, _ = letter("B")
    times = np.arange(pos.shape[0]) * 0.01
    settings = DMPSettings()
    g = pos[-1] + np.array([1.0, -2.0])
    a = extract_forcing(times, pos, settings)
    b = extract_forcing(times, pos, settings, goal=g)
    assert_allclose(b.applied - a.applied, -settings.stiffness * (g - pos[-1]) * np.ones_like(pos),
                    rtol=1e-9, atol=1e-9)


def test_input_arrays_are_not_mutated(letter):
    pos, vel, acc = letter("B")
    times = np.arange(pos.shape[0]) * 0.01
    copies = [a.copy() for a in (times, pos, vel, acc)]
    extract_forcing(times, pos, velocities=vel, accelerations=acc)
    for a, c in zip((times, pos, vel, acc), copies):
        assert_allclose(a, c, rtol=0, atol=0)


def test_scaling_threshold_leaves_small_dimension_unscaled(letter):
    # Letter B, demo 0: |g - y0| is 0.035 of the extent in x and 0.004 in y (measured).
    pos, _, _ = letter("B")
    extent = np.ptp(pos, axis=0).max()
    rel = np.abs(pos[-1] - pos[0]) / extent
    threshold = 0.5 * (rel[0] + rel[1])
    settings = DMPSettings(amplitude_scaling=True, scaling_threshold=threshold)
    times = np.arange(pos.shape[0]) * 0.01
    fs = extract_forcing(times, pos, settings)
    plain = extract_forcing(times, pos, DMPSettings())
    big = int(np.argmax(rel))
    small = 1 - big
    assert fs.scaled[big] and not fs.scaled[small]
    assert fs.scale[small] == 1.0
    assert fs.scale[big] == pos[-1, big] - pos[0, big]
    assert_allclose(fs.force[:, small], plain.force[:, small], rtol=1e-13)
    assert_allclose(fs.force[:, big], plain.force[:, big] / fs.scale[big], rtol=1e-13)


def test_scaled_dimensions_and_factors():
    s_on = DMPSettings(amplitude_scaling=True, scaling_threshold=0.1)
    mask = scaled_dimensions([0.0, 0.0, 0.0], [1.0, 0.05, -0.2], 2.0, s_on)
    assert mask.tolist() == [True, False, False]
    assert not scaled_dimensions([0.0], [1.0], 1.0, DMPSettings()).any()
    assert_allclose(amplitude_factors([1.0, 2.0], [3.0, 5.0], [True, False]), [2.0, 1.0])


def test_explicit_mask_overrides_threshold(letter):
    pos, _, _ = letter("B")
    times = np.arange(pos.shape[0]) * 0.01
    fs = extract_forcing(times, pos, DMPSettings(amplitude_scaling=True), scaled=[True, True])
    assert fs.scaled.all()
    off = extract_forcing(times, pos, DMPSettings(), scaled=[True, True])
    assert not off.scaled.any()


@hsettings(max_examples=25, deadline=None)
@given(scale=st.floats(1e-3, 1e3), seed=st.integers(0, 2**31 - 1),
       n_dims=st.integers(1, 4), differentiator=st.sampled_from(["savgol", "gradient"]))
def test_property_force_is_linear_in_positions_and_scaled_force_invariant(
        scale, seed, n_dims, differentiator):
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 1.5, 60)
    basis = np.stack([np.sin((k + 1) * times) for k in range(3)], axis=1)
    pos = basis @ rng.normal(size=(3, n_dims)) + times[:, None] * rng.uniform(1, 2, n_dims)
    off = DMPSettings(differentiator=differentiator)
    a = extract_forcing(times, pos, off)
    b = extract_forcing(times, scale * pos, off)
    assert_allclose(b.applied, scale * a.applied, rtol=1e-9, atol=1e-12 * scale)
    on = DMPSettings(differentiator=differentiator, amplitude_scaling=True, scaling_threshold=0)
    c = extract_forcing(times, pos, on)
    d = extract_forcing(times, scale * pos, on)
    assert c.scaled.all()
    assert_allclose(d.force, c.force, rtol=1e-9, atol=1e-9 * np.abs(c.force).max())


@pytest.fixture
def demo():
    times = np.linspace(0.0, 1.0, 20)
    return times, np.column_stack([times, times**2])


@pytest.mark.parametrize("case, msg", [
    ("few", "times must have at least 3 rows, got 2."),
    ("decreasing", "times must be strictly increasing, got a step of 0.0 at index 4."),
    ("nan", "positions must contain only finite values, got 1 NaN or inf."),
    ("start", "start must have shape (2,), got (3,)."),
    ("goal", "goal must have shape (2,), got (1,)."),
    ("times_len", "times must have shape (20,), got (19,)."),
    ("vel", "velocities must have shape (20, 2), got (20, 1)."),
    ("nonuniform", "times must be uniformly spaced for differentiator='savgol'"),
    ("zero_scale", "goal - start must be nonzero in every scaled dimension, got [1. 0.]."),
])
def test_errors(demo, case, msg):
    times, pos = demo
    kwargs = {}
    if case == "few":
        times, pos = times[:2], pos[:2]
    elif case == "decreasing":
        times = times.copy()
        times[5] = times[4]
    elif case == "nan":
        pos = pos.copy()
        pos[3, 1] = np.nan
    elif case == "start":
        kwargs["start"] = [0.0, 0.0, 0.0]
    elif case == "goal":
        kwargs["goal"] = [1.0]
    elif case == "times_len":
        times = times[:-1]
    elif case == "vel":
        kwargs["velocities"] = np.zeros((20, 1))
    elif case == "nonuniform":
        times = times**2
    elif case == "zero_scale":
        kwargs.update(settings=DMPSettings(amplitude_scaling=True), goal=[1.0, 0.0],
                      start=[0.0, 0.0], scaled=[True, True])
    with pytest.raises(ValueError, match=re.escape(msg)):
        extract_forcing(times, pos, **kwargs)


def test_nonuniform_times_work_with_gradient(demo):
    times, _ = demo
    times = times**2
    pos = np.column_stack([times, times**2])
    fs = extract_forcing(times, pos, DMPSettings(differentiator="gradient"))
    assert np.all(np.isfinite(fs.force))


def test_settings_type_error(demo):
    times, pos = demo
    with pytest.raises(TypeError, match=re.escape("settings must be a DMPSettings, got dict.")):
        extract_forcing(times, pos, {"stiffness": 1.0})


@pytest.mark.parametrize("n_samples", [3, 4, 6])
def test_short_demonstration_clips_the_savgol_window(n_samples):
    # Window 11 is clipped to the largest odd length <= n_samples, the order to window - 1;
    # a quadratic is still differentiated exactly.
    times = np.linspace(0.0, 1.0, n_samples)
    y = np.column_stack([1.0 + 2.0 * times - 3.0 * times**2])
    v = np.column_stack([2.0 - 6.0 * times])
    a = np.full((n_samples, 1), -6.0)
    settings = DMPSettings()
    fs = extract_forcing(times, y, settings)
    expected = _analytic_applied(times, y, v, a, settings, y[-1])
    assert_allclose(fs.applied, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
