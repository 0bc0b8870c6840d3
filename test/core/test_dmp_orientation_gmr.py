"""Tests of pndmp_core.dmp._orientation_gmr: the orientation forcing term learned by GMR."""
import json
import re
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pndmp_core.dmp import (DMPSettings, OrientationGMR, extract_orientation_forcing,
                            mean_quaternion, phase, quaternion_distance, quaternion_exp,
                            quaternion_multiply)
from pndmp_core.validation import NotFittedError

AXIS = np.array([0.0, 0.5, np.sqrt(3.0) / 2.0])
DOWN = np.array([1.0, 0.0, 0.0, 0.0])


def family(n_demos=5, n=200, duration=2.0, seed=0, noise=0.1):
    """Minimum-jerk turns about AXIS by 90 +- 3 degrees from DOWN, 200 samples over 2 s, with
    ``noise`` degrees of white rotation noise: lists of times (n,) and quaternions (n, 4)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, n)
    x = t / duration
    mj = 10 * x**3 - 15 * x**4 + 6 * x**5
    times, quats = [], []
    for _ in range(n_demos):
        angle = np.deg2rad(90.0 + rng.uniform(-3.0, 3.0))
        q = quaternion_multiply(quaternion_exp(0.5 * angle * mj[:, None] * AXIS), DOWN)
        jitter = quaternion_exp(0.5 * np.deg2rad(noise) * rng.normal(size=(n, 3)))
        times.append(t)
        quats.append(quaternion_multiply(jitter, q))
    return times, quats


def deg(q, ref):
    return np.rad2deg(quaternion_distance(q, ref))


@pytest.fixture(scope="module")
def fitted():
    times, quats = family()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # EM reaches max_iter on these samples
        return OrientationGMR(10).fit(times, quats), times, quats


def test_one_demonstration_is_reproduced_closely():
    times, quats = family(n_demos=1, noise=0.0)
    model = OrientationGMR(10).fit(times, quats)
    result = model.generate(times[0])
    assert np.mean(deg(result.orientation, quats[0])) < 0.1      # measured 0.058 (K = 10)
    assert_allclose(model.start_, quats[0][0], atol=1e-15)


def test_demonstrations_are_reproduced_and_their_goals_reached(fitted):
    model, times, quats = fitted
    errors = [np.mean(deg(model.generate(t, q[0], q[-1]).orientation, q))
              for t, q in zip(times, quats)]
    assert np.mean(errors) < 1.0                    # measured 0.69: the +-3 degree spread
    goals = [model.generate(t, q[0], q[-1]).goal_error for t, q in zip(times, quats)]
    assert np.rad2deg(np.max(goals)) < 0.5


def test_a_new_goal_is_reached_and_the_path_is_unit_and_continuous(fitted):
    model, times, _ = fitted
    goal = quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(50.0) * np.array([1.0, 0, 0])),
                               model.goal_)
    result = model.generate(times[0], goal=goal)
    assert np.rad2deg(result.goal_error) < 0.5
    o = result.orientation
    assert np.max(np.abs(np.linalg.norm(o, axis=1) - 1.0)) < 1e-9
    assert np.all(np.sum(o[1:] * o[:-1], axis=1) > 0.0)
    assert np.array_equal(o[0], model.start_)


def test_defaults_are_the_mean_start_and_goal(fitted):
    model, _, quats = fitted
    assert_allclose(model.start_, mean_quaternion([q[0] for q in quats]), atol=0)
    assert_allclose(model.goal_, mean_quaternion([q[-1] for q in quats]), atol=0)
    assert model.starts_.shape == model.goals_.shape == (5, 4)


def test_applied_forcing_is_gmr_then_the_phase_decay(fitted):
    model, times, _ = fitted
    t = times[0]
    tail = t[-1] + (t[1] - t[0]) * np.arange(1, 21)
    a = model.applied_forcing(np.concatenate([t, tail]), duration=2.0)
    nominal = model.applied_forcing(t)
    assert np.array_equal(a[:200], nominal)
    alpha = model.settings_.alpha_s
    assert_allclose(a[200:], nominal[-1] * np.exp(-alpha * (tail / 2.0 - 1.0))[:, None],
                    rtol=1e-15)
    mean = model._conditioner.predict(phase(t / 2.0, alpha)[:, None], return_covariance=False)
    assert_allclose(nominal, mean, rtol=1e-15)


def test_raw_target_reproduces_one_demonstration_too():
    times, quats = family(n_demos=1, noise=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # EM at max_iter on the raw target
        raw = OrientationGMR(10, force_target="raw").fit(times, quats).generate(times[0])
    assert np.mean(deg(raw.orientation, quats[0])) < 0.1          # measured 0.036


def test_round_trip_through_json_is_exact(fitted):
    model, times, _ = fitted
    again = OrientationGMR.from_dict(json.loads(json.dumps(model.to_dict())))
    a, b = model.generate(times[0]), again.generate(times[0])
    assert np.array_equal(a.orientation, b.orientation)
    assert np.array_equal(a.angular_velocity, b.angular_velocity)
    assert again.get_params() == model.get_params()
    assert again.settings_ == model.settings_


def test_partial_fit_equals_a_fit_on_everything():
    times, quats = family()
    whole = OrientationGMR(4).fit(times, quats)
    part = OrientationGMR(4).fit(times[:3], quats[:3]).partial_fit(times[3:], quats[3:])
    assert len(part.samples_) == 5
    assert np.array_equal(part.means_, whole.means_)
    assert np.array_equal(part.goal_, whole.goal_)


def test_forcing_follows_the_settings():
    times, quats = family(n_demos=1, noise=0.0)
    settings = DMPSettings(stiffness=50.0)
    model = OrientationGMR(10).fit(times, quats, settings)
    expected = extract_orientation_forcing(times[0], quats[0], settings).applied
    assert model.settings_ is settings
    assert_allclose(model.samples_[0][:, 1:], expected, rtol=0, atol=1e-11)


@pytest.mark.parametrize("args, error, msg", [
    (([], []), ValueError, "orientations must contain at least one demonstration, got 0."),
    (([np.linspace(0, 2, 200)], []), ValueError,
     "orientations must have one orientation path per time array, got 0 paths for 1 time "
     "arrays."),
    (([np.linspace(0, 2, 200)], [np.tile([0.0, 0.0, 0.0, 2.0], (200, 1))]), ValueError,
     "orientations[0] must hold unit quaternions (x, y, z, w), got norm 2.0 at row 0"),
    (([np.linspace(0, 2, 200)], [np.tile([0.0, 0.0, 0.0, 1.0], (100, 1))]), ValueError,
     "quaternions must have one row per time, got 100 quaternions for 200 times."),
    (([np.linspace(0, 2, 200)], [np.tile([0.0, 0.0, 0.0, 1.0], (200, 1))], {}), TypeError,
     "settings must be a DMPSettings, got dict."),
])
def test_fit_errors(args, error, msg):
    with pytest.raises(error, match=re.escape(msg)):
        OrientationGMR(2).fit(*args)


def test_hyperparameters_are_checked_at_fit():
    times, quats = family(n_demos=1)
    with pytest.raises(ValueError, match=re.escape("force_target must be one of 'applied', "
                                                   "'raw', got 's'.")):
        OrientationGMR(2, force_target="s").fit(times, quats)
    with pytest.raises(ValueError, match=re.escape("n_components must be in [1, inf), got 0.")):
        OrientationGMR(0).fit(times, quats)
    with pytest.raises(ValueError, match=re.escape("edges must be one of 'mirror', 'interp', "
                                                   "got 'wrap'.")):
        OrientationGMR(2, edges="wrap").fit(times, quats)


def test_an_unfitted_model_says_so():
    with pytest.raises(NotFittedError, match=re.escape("This OrientationGMR instance is not "
                                                       "fitted yet")):
        OrientationGMR().generate(np.linspace(0.0, 1.0, 10))
