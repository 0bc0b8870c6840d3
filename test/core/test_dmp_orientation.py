"""Tests of pndmp_core.dmp._orientation: the quaternion DMP's force extraction and rollout.

References: about one fixed axis the orientation DMP is the position DMP of the angle (a
closed form: the same linear system, which the first-order-hold rollout integrates exactly);
a reproduction of a demonstration from its own forcing; the convergence orders of the two
integrators against a fine-step run.
"""
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pndmp_core.dmp import (ORIENTATION_INTEGRATORS, DMPSettings, extract_forcing,
                            extract_orientation_forcing, orientation_rollout,
                            quaternion_distance, quaternion_exp, quaternion_multiply, rollout)

AXIS = np.array([0.0, 0.5, np.sqrt(3.0) / 2.0])         # 30 degrees from the vertical
DOWN = np.array([1.0, 0.0, 0.0, 0.0])                   # gripper down: half a turn about x


def turn(n=200, duration=2.0, angle=90.0, wobble=0.4):
    """A minimum-jerk turn by ``angle`` degrees about AXIS from DOWN, with a wobble of
    ``wobble`` rad about x that, like the turn, starts and ends at rest (zero velocity and
    acceleration): times (n,), quaternions (n, 4)."""
    t = np.linspace(0.0, duration, n)
    x = t / duration
    mj = 10 * x**3 - 15 * x**4 + 6 * x**5
    w = wobble * np.sin(np.pi * mj) ** 2
    q = quaternion_multiply(
        quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(angle) * mj[:, None] * AXIS),
                            quaternion_exp(0.5 * w[:, None] * np.array([1.0, 0.0, 0.0]))),
        DOWN)
    return t, q


def angle_from(q, ref):
    """Signed angle of q about AXIS relative to ref, for a turn about AXIS only."""
    d = quaternion_multiply(q, np.append(-ref[:3], ref[3]))
    return 2.0 * np.arctan2(d[:, :3] @ AXIS, d[:, 3])


def deg(q, ref):
    return np.rad2deg(quaternion_distance(q, ref))


def test_about_one_axis_it_is_the_position_dmp_of_the_angle():
    t, q = turn(wobble=0.0)
    theta = angle_from(q, DOWN)
    forcing = extract_orientation_forcing(t, q, edges="interp")     # the positions' edges
    reference = extract_forcing(t, theta[:, None])
    x, total = t / 2.0, np.deg2rad(90.0)
    exact = (total * (60 * x - 180 * x**2 + 120 * x**3)                 # theta''
             - 100.0 * total * (1 - (10 * x**3 - 15 * x**4 + 6 * x**5))  # - K (g - theta)
             + 20.0 * total * (30 * x**2 - 60 * x**3 + 30 * x**4))       # + D theta'
    # both differentiate with Savitzky-Golay 11/4: the same edge error, 2e-3 of a peak of 157
    assert_allclose(forcing.applied @ AXIS, exact, rtol=0, atol=5e-3)
    assert_allclose(forcing.applied @ AXIS, reference.applied[:, 0], rtol=0, atol=1e-4)
    # mirrored edges (the default): the same inside, biased by the jerk at the two ends
    mirrored = extract_orientation_forcing(t, q).applied @ AXIS
    assert_allclose(mirrored[5:-5], forcing.applied[5:-5] @ AXIS, rtol=0, atol=1e-10)
    assert_allclose(mirrored, exact, rtol=0, atol=0.5)                  # measured 0.34
    assert np.max(np.abs(forcing.applied - np.outer(forcing.applied @ AXIS, AXIS))) < 1e-9
    assert_allclose(forcing.phase, reference.phase, rtol=1e-15)
    exact = rollout([0.0], theta[-1:], t, reference.applied).position[:, 0]
    got = orientation_rollout(q[0], q[-1], t, forcing.applied)
    assert np.max(np.abs(angle_from(got.orientation, DOWN) - exact)) < np.deg2rad(0.01)


def test_a_demonstration_is_reproduced_from_its_own_forcing():
    t, q = turn()
    forcing = extract_orientation_forcing(t, q)
    result = orientation_rollout(q[0], q[-1], t, forcing.applied)
    assert np.mean(deg(result.orientation, q)) < 0.01          # measured 0.003 degrees
    assert np.max(deg(result.orientation, q)) < 0.01
    assert np.array_equal(result.orientation[0], q[0])
    assert result.end_index == len(t) - 1
    assert result.goal_error < np.deg2rad(0.01)


@pytest.mark.parametrize("method", sorted(ORIENTATION_INTEGRATORS))
def test_a_new_goal_is_reached_within_half_a_degree(method):
    t, q = turn()
    forcing = extract_orientation_forcing(t, q)
    goal = quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(40.0) * np.array([1.0, 0, 0])),
                               q[-1])
    result = orientation_rollout(q[0], goal, t, forcing.applied, method=method)
    assert np.rad2deg(result.goal_error) < 0.5                 # 0.16 (splitting), 0.20 (euler)
    assert_allclose(result.goal_error, quaternion_distance(result.orientation[-1], goal))


def test_orientations_are_unit_and_sign_continuous_from_either_hemisphere():
    t, q = turn(angle=170.0)
    forcing = extract_orientation_forcing(t, q)
    for start in (q[0], -q[0]):                                 # -q[0]: dot with the goal < 0
        o = orientation_rollout(start, q[-1], t, forcing.applied).orientation
        assert np.max(np.abs(np.linalg.norm(o, axis=1) - 1.0)) < 1e-9
        assert np.all(np.sum(o[1:] * o[:-1], axis=1) > 0.0)
        assert deg(o[-1], q[-1]) < 0.01
        assert np.array_equal(o[0], start)


def test_temporal_scaling_keeps_the_path_and_divides_the_velocity():
    t, q = turn()
    forcing = extract_orientation_forcing(t, q)
    base = orientation_rollout(q[0], q[-1], t, forcing.applied)
    slow = orientation_rollout(q[0], q[-1], 3.0 * t, forcing.applied)
    assert_allclose(slow.orientation, base.orientation, rtol=0, atol=1e-12)
    assert_allclose(slow.angular_velocity, base.angular_velocity / 3.0, rtol=1e-9, atol=1e-12)
    assert_allclose(slow.angular_acceleration, base.angular_acceleration / 9.0, rtol=1e-9,
                    atol=1e-10)
    # extraction too: the forcing is a function of normalised time
    assert_allclose(extract_orientation_forcing(3.0 * t, q).applied, forcing.applied,
                    rtol=1e-9, atol=1e-9)


def test_angular_velocity_is_the_demonstrations():
    """About one axis: omega = dtheta/dt along the axis (min-jerk peak 1.875 * angle / T)."""
    t, q = turn(wobble=0.0)
    forcing = extract_orientation_forcing(t, q)
    result = orientation_rollout(q[0], q[-1], t, forcing.applied)
    x = t / 2.0
    expected = np.deg2rad(90.0) * (30 * x**2 - 60 * x**3 + 30 * x**4) / 2.0
    assert_allclose(result.angular_velocity, np.outer(expected, AXIS), rtol=0, atol=5e-4)


def test_splitting_is_second_order_and_euler_first():
    t, q = turn()
    applied = extract_orientation_forcing(t, q).applied

    def run(n, method):
        grid = np.linspace(0.0, 2.0, n + 1)
        a = np.column_stack([np.interp(grid, t, applied[:, i]) for i in range(3)])
        return orientation_rollout(q[0], q[-1], grid, a, method=method).orientation

    fine = run(6400, "splitting")
    for method, order in (("splitting", 2), ("euler", 1)):
        errors = [np.max(quaternion_distance(run(n, method), fine[::6400 // n]))
                  for n in (100, 200, 400)]
        ratios = np.array(errors[:-1]) / np.array(errors[1:])
        assert np.all(np.abs(np.log2(ratios) - order) < 0.3), ratios


def test_a_grid_past_the_duration_ends_at_x_equal_1():
    t, q = turn()
    applied = extract_orientation_forcing(t, q).applied
    tail = t[-1] + (t[1] - t[0]) * np.arange(1, 51)
    grid = np.concatenate([t, tail])
    a = np.concatenate([applied, np.zeros((50, 3))])
    long = orientation_rollout(q[0], q[-1], grid, a, duration=2.0)
    short = orientation_rollout(q[0], q[-1], t, applied)
    assert long.end_index == len(t) - 1
    assert_allclose(long.orientation[:len(t)], short.orientation, rtol=0, atol=1e-15)
    assert long.goal_error == short.goal_error


def test_initial_velocity_is_used():
    t, q = turn()
    forcing = extract_orientation_forcing(t, q)
    spun = orientation_rollout(q[0], q[-1], t, forcing.applied, initial_velocity=[0.0, 0.0, 1.0])
    assert_allclose(spun.angular_velocity[0], [0.0, 0.0, 1.0])
    assert deg(spun.orientation[5], q[5]) > 0.1


def test_mirrored_edges_damp_the_noise_of_the_end_samples():
    """Savitzky-Golay 11/4's second derivative at the last sample has 5x the centre's noise
    gain; mirrored edges give the end samples the centre's (docs/decisions.md)."""
    t, q = turn(wobble=0.0)
    rng = np.random.default_rng(0)
    noisy = quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(0.1) * rng.normal(size=(200, 3))),
                                q)
    clean = extract_orientation_forcing(t, q).applied
    spread = {e: np.abs(extract_orientation_forcing(t, noisy, edges=e).applied - clean)[-5:].max()
              for e in ("mirror", "interp")}
    assert spread["mirror"] < 0.5 * spread["interp"], spread


def test_gradient_differentiator_takes_non_uniform_times():
    t, q = turn(n=400)
    keep = np.sort(np.random.default_rng(0).choice(np.arange(1, 399), 200, replace=False))
    keep = np.concatenate([[0], keep, [399]])
    forcing = extract_orientation_forcing(t[keep], q[keep],
                                          DMPSettings(differentiator="gradient"))
    assert forcing.applied.shape == (202, 3)
    with pytest.raises(ValueError, match=re.escape("times must be uniformly spaced for "
                                                   "differentiator='savgol'")):
        extract_orientation_forcing(t[keep], q[keep])


@pytest.mark.parametrize("change, msg", [
    (dict(quaternions=np.zeros((200, 3))),
     "quaternions must have shape (n_samples, 4) (quaternions x, y, z, w), got (200, 3)."),
    (dict(quaternions="half"), "quaternions must hold unit quaternions (x, y, z, w), got norm "
     "0.5 at row 0; normalise them"),
    (dict(times=np.linspace(0.0, 2.0, 150)),
     "quaternions must have one row per time, got 200 quaternions for 150 times."),
    (dict(times=np.r_[0.0, 0.0, np.linspace(0.1, 2.0, 198)]),
     "times must be strictly increasing, got a step of 0.0 at index 0."),
    (dict(goal=[0.0, 0.0, 0.0, 3.0]),
     "goal must be a unit quaternion (x, y, z, w), got norm 3.0."),
    (dict(edges="reflect"), "edges must be one of 'mirror', 'interp', got 'reflect'."),
])
def test_extraction_errors(change, msg):
    t, q = turn()
    kwargs = dict(times=t, quaternions=q)
    kwargs.update(change)
    if isinstance(kwargs["quaternions"], str):
        kwargs["quaternions"] = 0.5 * q
    with pytest.raises(ValueError, match=re.escape(msg)):
        extract_orientation_forcing(**kwargs)


@pytest.mark.parametrize("change, msg", [
    (dict(applied_forcing=np.zeros((200, 2))),
     "applied_forcing must have shape (200, 3), got (200, 2)."),
    (dict(start=[0.0, 0.0, 0.0, 0.5]),
     "start must be a unit quaternion (x, y, z, w), got norm 0.5."),
    (dict(goal=[0.0, 0.0, 1.0]),
     "goal must have shape (4,) (quaternions x, y, z, w), got (3,)."),
    (dict(method="rk4"), "method must be one of 'splitting', 'euler', got 'rk4'."),
    (dict(duration=2.5), "duration must be at most the span of times (2.0 s), got 2.5."),
    (dict(times=np.linspace(2.0, 0.0, 200)),
     "times must be strictly increasing, got a step of"),
    (dict(initial_velocity=[1.0, 2.0]), "initial_velocity must have shape (3,), got (2,)."),
])
def test_rollout_errors(change, msg):
    t, q = turn()
    kwargs = dict(start=q[0], goal=q[-1], times=t, applied_forcing=np.zeros((200, 3)))
    kwargs.update(change)
    with pytest.raises(ValueError, match=re.escape(msg)):
        orientation_rollout(**kwargs)


def test_settings_must_be_dmp_settings():
    t, q = turn()
    with pytest.raises(TypeError, match=re.escape("settings must be a DMPSettings, got dict.")):
        orientation_rollout(q[0], q[-1], t, np.zeros((200, 3)), {})
