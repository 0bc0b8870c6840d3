"""Tests of pndmp_core.demonstration: every accepted form parses to the same thing."""
import re

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from pndmp_core.demonstration import as_demonstration, demo_positions
from pndmp_core.trajectory import Trajectory


def path(n=11, d=2):
    x = np.linspace(0, 1, n)
    return np.stack([np.sin(x * (k + 1)) for k in range(d)], axis=1)


def test_array_tuple_and_mapping_forms_agree():
    y = path()
    t = np.arange(11) * 0.1
    forms = [as_demonstration(y, dt=0.1), as_demonstration((t, y)),
             as_demonstration({"positions": y, "times": t})]
    for d in forms:
        assert_array_equal(d.positions, y)
        np.testing.assert_allclose(d.times, t)
        assert_array_equal(d.start, y[0])
        assert_array_equal(d.goal, y[-1])
        assert d.duration == pytest.approx(1.0)


def test_array_without_dt_lasts_one_second():
    assert as_demonstration(path(n=5)).duration == pytest.approx(1.0)


def test_times_are_shifted_to_start_at_zero():
    d = as_demonstration((np.linspace(3.0, 4.0, 11), path()))
    assert d.times[0] == 0.0 and d.duration == pytest.approx(1.0)


def test_mapping_carries_a_planned_goal():
    y = path()
    d = as_demonstration({"positions": y, "goal": [5.0, 6.0]})
    assert_array_equal(d.goal, [5.0, 6.0])
    assert_array_equal(d.start, y[0])


def test_trajectory_gives_its_nominal_part_and_requested_goal():
    y = path(n=15)
    traj = Trajectory(t=np.arange(15) * 0.1, position=y, velocity=y, acceleration=y,
                      force_covariance=np.zeros((15, 2, 2)), start=y[0],
                      goal=np.array([9.0, 9.0]), negative_weight=0.0, end_index=10)
    d = as_demonstration(traj)
    assert_array_equal(d.positions, y[:11])
    assert_array_equal(d.goal, [9.0, 9.0])
    assert_array_equal(demo_positions(traj), y[:11])


@pytest.mark.parametrize("demo, msg", [
    ((np.arange(3.0), path(n=4)),
     "demo times must have one entry per position, got 3 times for 4 positions."),
    ((np.array([0.0, 1.0, 1.0, 2.0]), path(n=4)),
     "demo times must increase strictly, got a non-increasing step."),
    ({"times": np.arange(4.0)}, "a demonstration mapping must have a 'positions' entry, "
                                "got keys ['times']."),
    ({"positions": path(n=4), "goal": [1.0]}, "demo goal must have shape (2,), got (1,)."),
    (np.zeros((1, 2)), "demo must have at least 2 rows, got 1."),
])
def test_bad_demonstrations_raise(demo, msg):
    with pytest.raises(ValueError, match=re.escape(msg)):
        as_demonstration(demo, "demo")
