"""Tests of pndmp_core.pndmp.PNDMP: fitting, generation, lambda path, bad input."""
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from pndmp_core import PNDMP
from pndmp_core.validation import NotFittedError
from pndmp_core.dmp import DMPSettings, phase, rollout, time_grid
from pndmp_core.gmr import gmr_predict

LETTERS_DT = 0.01


def synthetic_demos(n_demos=4, n_points=100, n_dims=2, seed=0, scale=1.0):
    """Smooth S-shaped demonstrations with small random variations."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n_points)
    demos = []
    for _ in range(n_demos):
        amp = 1.0 + 0.1 * rng.normal(size=n_dims)
        phase = 0.2 * rng.normal(size=n_dims)
        y = np.stack([amp[d] * np.sin(np.pi * (d + 1) * x + phase[d]) + x * (d + 1)
                      for d in range(n_dims)], axis=1)
        demos.append(scale * y)
    return demos


def rmse(a, b):
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def quiet_fit(model, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return model.fit(*args, **kwargs)


# ---------------------------------------------------------------- reproduction and goals

def _affine_target_demo(force_target):
    """A DMP rollout whose regression target (f, or s f) is affine in the phase s."""
    settings = DMPSettings()
    t = time_grid(2.0, n_points=200)
    s = phase(t / 2.0, settings.alpha_s)
    target = np.column_stack([300.0 * s - 40.0, -150.0 * s + 10.0])
    applied = target if force_target == "applied" else s[:, None] * target
    demo = rollout(np.array([0.0, 1.0]), np.array([2.0, -1.0]), t, applied, settings).position
    model = quiet_fit(PNDMP(n_components=1, force_target=force_target, random_state=0),
                      [(t, demo)])
    traj = model.generate(demo[0], demo[-1], settle=False)
    return demo, model, rmse(traj.position, demo) / np.ptp(demo, axis=0).max()


def test_forcing_that_one_component_represents_is_reproduced():
    # GMR with one component is exactly linear regression on s, so a demonstration whose
    # applied forcing s f is affine in s comes back up to the differentiator's error, and the
    # affine law is recovered.
    demo, model, rel_err = _affine_target_demo("applied")
    assert rel_err < 1e-3
    fitted = model.path_.at(0.0)
    slope = fitted.covariances[0, 1:, 0] / fitted.covariances[0, 0, 0]
    assert_allclose(slope, [300.0, -150.0], rtol=1e-2)


def test_modelling_f_itself_amplifies_the_differentiator_error():
    # docs/method.md, 1.4: f = (s f) / s divides the derivative error by s (up to
    # 1/s_end = 100x late in the motion), so with the same representable law the raw target
    # reproduces worse than the applied one; it still meets the 1 % reproduction bound.
    _, _, err_applied = _affine_target_demo("applied")
    _, _, err_raw = _affine_target_demo("raw")
    assert err_raw > err_applied
    assert err_raw < 1e-2


def test_generate_reaches_a_new_goal(letter_b_demos):
    model = quiet_fit(PNDMP(n_components=8, random_state=0), letter_b_demos, dt=LETTERS_DT)
    extent = np.ptp(np.vstack(letter_b_demos), axis=0).max()
    start = letter_b_demos[0][0] + np.array([1.0, -2.0])
    goal = letter_b_demos[0][-1] + np.array([-3.0, 1.5])
    traj = model.generate(start, goal)
    # s_end f != 0, so the rollout settles past x = 1 (PNDMP(settle=True), the default)
    assert traj.goal_error < 1e-3 * extent
    assert np.abs(traj.velocity[-1]).max() < 1e-2 * extent / model.duration_
    assert_allclose(traj.position[0], start, atol=1e-12)
    assert traj.end_index == model.n_points - 1
    assert traj.t[traj.end_index] == pytest.approx(model.duration_)


def test_trajectory_units_and_shapes():
    demos = synthetic_demos(n_dims=3)
    model = quiet_fit(PNDMP(n_components=3, random_state=0), demos, dt=0.02)
    traj = model.generate(np.zeros(3), np.ones(3), duration=2.5, n_points=51, settle=False)
    assert traj.t.shape == (51,)
    assert traj.position.shape == traj.velocity.shape == traj.acceleration.shape == (51, 3)
    assert traj.force_covariance.shape == (51, 3, 3)
    assert traj.t[-1] == pytest.approx(2.5)
    # velocities are in real units: compare with a finite difference of the positions
    fd = np.gradient(traj.position, traj.t, axis=0)
    assert_allclose(traj.velocity[5:-5], fd[5:-5], rtol=0.05, atol=0.02 * np.abs(fd).max())
    assert np.all(np.linalg.eigvalsh(traj.force_covariance) >= -1e-9)


def test_duration_defaults_to_the_mean_of_the_positives():
    demos = synthetic_demos(n_points=101)
    model = quiet_fit(PNDMP(n_components=2, random_state=0), demos, dt=0.03)
    assert model.duration_ == pytest.approx(3.0)
    traj = model.generate(demos[0][0], demos[0][-1])
    assert traj.t[traj.end_index] == pytest.approx(3.0)


def test_timed_demonstrations_are_resampled():
    demos = synthetic_demos(n_points=80)
    rng = np.random.default_rng(0)
    timed = []
    for y in demos:
        t = np.sort(rng.uniform(0, 2.0, size=len(y)))
        t[0], t[-1] = 0.0, 2.0
        timed.append((t, y))
    model = quiet_fit(PNDMP(n_components=2, n_points=60, random_state=0), timed)
    assert model.positive_paths_[0].shape == (60, 2)
    assert model.duration_ == pytest.approx(2.0)


# ---------------------------------------------------------------- negatives and lambda

def test_lambda_zero_ignores_the_negatives(letter_b_demos):
    negatives = [letter_b_demos[0] + np.array([0.0, 2.0])]
    plain = quiet_fit(PNDMP(n_components=5, random_state=0), letter_b_demos[:5], dt=LETTERS_DT)
    with_neg = quiet_fit(PNDMP(n_components=5, negative_weight=0.4, random_state=0),
                         letter_b_demos[:5], negatives, dt=LETTERS_DT)
    y0, g = letter_b_demos[0][0], letter_b_demos[0][-1]
    a = plain.generate(y0, g, settle=False).position
    b = with_neg.generate(y0, g, negative_weight=0.0, settle=False).position
    assert_allclose(a, b, rtol=0, atol=1e-12)


def test_grid_points_equal_the_trained_fits(letter_b_demos):
    negatives = [letter_b_demos[1] + np.array([1.0, 0.0])]
    model = quiet_fit(PNDMP(n_components=4, negative_weight=0.4, n_path_steps=2,
                            random_state=0), letter_b_demos[:4], negatives, dt=LETTERS_DT)
    assert_allclose(model.path_.negative_weights, [0.0, 0.2, 0.4])
    s = np.linspace(0.01, 1.0, 7)[:, None]
    for lam, fit in zip(model.path_.negative_weights, model.fits_):
        p = model.path_.at(float(lam))
        expected, _ = gmr_predict(fit.weights_, fit.means_, fit.covariances_, s, [0], [1, 2])
        got, _ = gmr_predict(p.weights, p.means, p.covariances, s, [0], [1, 2])
        # the path keeps the fits up to a component permutation and the standardiser round trip
        assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_trajectory_is_continuous_in_negative_weight(letter_b_demos):
    negatives = [letter_b_demos[2] + np.array([0.0, 1.5])]
    model = quiet_fit(PNDMP(n_components=5, negative_weight=0.3, random_state=0),
                      letter_b_demos[:6], negatives, dt=LETTERS_DT)
    y0, g = letter_b_demos[0][0], letter_b_demos[0][-1]
    lams = np.linspace(0.0, 0.9, 91)
    paths = np.array([model.generate(y0, g, negative_weight=float(x), settle=False).position
                      for x in lams])
    jumps = np.abs(np.diff(paths, axis=0)).max(axis=(1, 2))
    extent = np.ptp(np.vstack(letter_b_demos), axis=0).max()
    # Lipschitz-like bound: no step of 0.01 in lambda moves any point by more than 2 % of the
    # letter's extent, and no step jumps more than 5x the median step (no kinks or blow-ups)
    assert jumps.max() < 0.02 * extent
    assert jumps.max() < 5 * np.median(jumps) + 1e-12


def test_partial_fit_keeps_the_lambda_zero_model(letter_b_demos):
    model = quiet_fit(PNDMP(n_components=4, negative_weight=0.3, random_state=0),
                      letter_b_demos[:4], [letter_b_demos[5] + 1.0], dt=LETTERS_DT)
    before = model.path_.at(0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(negatives=[letter_b_demos[6] - 1.0], dt=LETTERS_DT)
    after = model.path_.at(0.0)
    assert len(model.negative_samples_) == 2
    assert_allclose(after.means, before.means, rtol=0, atol=1e-12)


def test_cached_forcing_follows_refits_and_stays_the_models(letter_b_demos):
    """generate caches the forcing per (lambda, T, n): a refit must not see the old one, and
    a caller writing into a returned array must not change the next plan."""
    model = quiet_fit(PNDMP(n_components=4, negative_weight=0.5, random_state=0),
                      letter_b_demos[:4], [letter_b_demos[5] + 1.0], dt=LETTERS_DT)
    start, goal = letter_b_demos[0][0], letter_b_demos[0][-1]
    first = model.generate(start, goal, settle=False)
    first.force_covariance[:] = 0.0
    first.position[:] = 0.0
    again = model.generate(start, goal, settle=False)
    fresh = quiet_fit(PNDMP(n_components=4, negative_weight=0.5, random_state=0),
                      letter_b_demos[:4], [letter_b_demos[5] + 1.0], dt=LETTERS_DT)
    assert_allclose(again.position, fresh.generate(start, goal, settle=False).position,
                    rtol=0, atol=0)
    assert np.all(np.diagonal(again.force_covariance, axis1=1, axis2=2) > 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(negatives=[letter_b_demos[6] - 1.0], dt=LETTERS_DT)
        both = quiet_fit(PNDMP(n_components=4, negative_weight=0.5, random_state=0),
                         letter_b_demos[:4], [letter_b_demos[5] + 1.0], dt=LETTERS_DT)
        both.partial_fit(negatives=[letter_b_demos[6] - 1.0], dt=LETTERS_DT)
    after = model.generate(start, goal, settle=False).position
    assert_allclose(after, both.generate(start, goal, settle=False).position, rtol=0, atol=0)
    assert np.max(np.abs(after - again.position)) > 1e-6      # the refit changed the plan


# ---------------------------------------------------------------- equivariance (hypothesis)

@settings(max_examples=6, deadline=None)
@given(scale=st.floats(1e-3, 1e3), seed=st.integers(0, 1000))
def test_generate_is_scale_equivariant(scale, seed):
    demos = synthetic_demos(n_demos=3, n_points=60, seed=seed)
    a = quiet_fit(PNDMP(n_components=2, random_state=seed), demos, dt=0.02)
    b = quiet_fit(PNDMP(n_components=2, random_state=seed), [scale * d for d in demos], dt=0.02)
    ya = a.generate(demos[0][0], demos[0][-1], settle=False).position
    yb = b.generate(scale * demos[0][0], scale * demos[0][-1], settle=False).position
    assert_allclose(yb, scale * ya, rtol=1e-5, atol=1e-7 * scale * np.abs(ya).max())


# ---------------------------------------------------------------- bad input

def test_generate_before_fit_raises():
    msg = "This PNDMP instance is not fitted yet; call 'fit' before using 'generate'."
    with pytest.raises(NotFittedError, match=re.escape(msg)):
        PNDMP().generate([0, 0], [1, 1])


@pytest.mark.parametrize("positives, msg", [
    ([], "positives must contain at least one demonstration, got 0."),
    ([np.zeros((0, 2))], "positives[0] must have at least 2 rows, got 0."),
    ([np.zeros((1, 2))], "positives[0] must have at least 2 rows, got 1."),
    ([np.array([[0.0, 0.0], [np.nan, 1.0], [1.0, 1.0]])],
     "positives[0] must contain only finite values, got 1 NaN or inf."),
    ([np.zeros((5, 2)), np.zeros((5, 3))],
     "positives[1] must have 2 dimensions like the first positive demonstration, got 3."),
])
def test_bad_positives_raise(positives, msg):
    with pytest.raises(ValueError, match=re.escape(msg)):
        PNDMP(n_components=1).fit(positives)


def test_mixed_dimension_negatives_raise():
    demos = synthetic_demos()
    msg = "negatives[0] must have 2 dimensions like the first positive demonstration, got 3."
    with pytest.raises(ValueError, match=re.escape(msg)):
        PNDMP(n_components=1).fit(demos, [np.zeros((10, 3))])


@pytest.mark.parametrize("weight", [-0.1, 1.0, 1.5])
def test_negative_weight_outside_unit_interval_raises(weight):
    msg = f"negative_weight must be in [0, 1), got {weight!r}."
    with pytest.raises(ValueError, match=re.escape(msg)):
        PNDMP(negative_weight=weight).fit(synthetic_demos())


def test_too_many_components_raise():
    demos = synthetic_demos(n_demos=1, n_points=10)
    with pytest.raises(ValueError, match=re.escape("n_components must be <=")):
        PNDMP(n_components=50, n_points=10).fit(demos)


@pytest.mark.parametrize("start, goal, msg", [
    ([0.0, 0.0, 0.0], [1.0, 1.0], "start must have shape (2,), got (3,)."),
    ([0.0, 0.0], [1.0], "goal must have shape (2,), got (1,)."),
    ([0.0, np.inf], [1.0, 1.0], "start must contain only finite values, got 1 NaN or inf."),
])
def test_bad_start_goal_raise(start, goal, msg):
    model = quiet_fit(PNDMP(n_components=2, random_state=0), synthetic_demos())
    with pytest.raises(ValueError, match=re.escape(msg)):
        model.generate(start, goal)


def test_generate_rejects_lambda_beyond_the_extrapolation_limit(letter_b_demos):
    model = quiet_fit(PNDMP(n_components=3, negative_weight=0.2, max_negative_weight=1.0,
                            random_state=0), letter_b_demos[:3], [letter_b_demos[4]],
                      dt=LETTERS_DT)
    msg = ("negative_weight must be in [0, 1] (the extrapolation limit max_negative_weight), "
           "got 1.2.")
    with pytest.raises(ValueError, match=re.escape(msg)):
        model.generate(letter_b_demos[0][0], letter_b_demos[0][-1], negative_weight=1.2)


def test_partial_fit_with_nothing_new_keeps_the_model():
    """A refit with no new demonstration (a second retrain with nothing labelled) is a no-op."""
    demos = synthetic_demos()
    model = quiet_fit(PNDMP(n_components=3, n_points=60), demos)
    before = model.generate(demos[0][0], demos[0][-1]).position
    mixture = model.mixture_
    model.partial_fit()
    assert model.mixture_ is mixture
    assert_allclose(model.generate(demos[0][0], demos[0][-1]).position, before, rtol=0, atol=0)


@pytest.mark.parametrize("path_top", [None, 0.0])
def test_partial_fit_with_negatives_at_lambda_zero_keeps_a_usable_model(path_top):
    """negative_weight = 0 (and a path top of 0) with new negatives: nothing to refit on the
    path, and the model still plans (this used to raise IndexError)."""
    demos = synthetic_demos(n_demos=4, n_points=80)
    model = quiet_fit(PNDMP(n_components=3, negative_weight=0.0, path_top=path_top), demos,
                      dt=0.01)
    before = model.generate(demos[0][0], demos[0][-1], settle=False).position
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(negatives=[0.5 * demos[1]], dt=0.01)
    assert len(model.negative_samples_) == 1
    after = model.generate(demos[0][0], demos[0][-1], settle=False).position
    assert_allclose(after, before, rtol=0, atol=1e-9)      # lambda 0 ignores the negatives
