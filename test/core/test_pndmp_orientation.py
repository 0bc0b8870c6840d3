"""PNDMP with orientations: the forms they come in, plans, model files, refits, errors.

``data/model_v1_0.json`` was written by ``PNDMP.save`` (format 1.0) at commit c49fcda, before
orientations existed, from :func:`old_demos` with ``OLD_PARAMS``; ``plans_before_orientation``
holds that model's plans (``OLD_START`` -> ``OLD_GOAL``) at lambda 0 and 0.3. On the machine
that wrote it they are reproduced bit for bit, by the loaded file and by a fresh fit; the
tests allow 1e-12 (file) and 1e-6 (fit: EM's last iterations may round differently on another
BLAS kernel).
"""
import json
import os
import re
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pndmp_core import PNDMP, Trajectory
from pndmp_core.dmp import (mean_quaternion, quaternion_distance, quaternion_exp,
                            quaternion_multiply)
from pndmp_core.model_io import FORMAT_VERSION, dumps_model, loads_model, model_from_dict

HERE = os.path.dirname(os.path.abspath(__file__))
OLD_PARAMS = dict(n_components=3, negative_weight=0.3, n_points=40, n_path_steps=1)
OLD_START, OLD_GOAL = [0.1, 0.0, -0.1], [0.0, 1.1, 1.2]
AXIS = np.array([0.0, 0.5, np.sqrt(3.0) / 2.0])
DOWN = np.array([1.0, 0.0, 0.0, 0.0])
PARAMS = dict(n_components=4, negative_weight=0.3, n_points=100, n_path_steps=1)
START, GOAL = np.array([0.0, 0.0, 0.2]), np.array([0.35, 0.05, 0.1])


def old_demos():
    """The demonstrations of data/model_v1_0.json (3-D, 40 samples over 2 s)."""
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 1.0, 40)
    pos = []
    for _ in range(3):
        a = 1 + 0.1 * rng.normal(size=3)
        pos.append((2.0 * x, np.stack([a[0] * np.sin(np.pi * x), a[1] * x,
                                       a[2] * (x + 0.3 * np.sin(3 * x))], 1)))
    neg = [(pos[0][0], pos[0][1] + np.array([0.0, 0.2, 0.0]))]
    return pos, neg


def reach(n_demos=4, n=120, duration=2.0, seed=0):
    """A reach that turns the hand: positions (n, 3) and minimum-jerk turns about AXIS by
    90 +- 3 degrees from DOWN, ``(times, positions, orientations)`` per demonstration, and
    one negative (the first reach pushed sideways)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, n)
    x = t / duration
    mj = 10 * x**3 - 15 * x**4 + 6 * x**5
    demos = []
    for i in range(n_demos):
        p = np.column_stack([0.3 * mj + 0.01 * i, 0.08 * np.sin(np.pi * x) * (1 + 0.1 * i),
                             0.2 - 0.1 * mj])
        angle = np.deg2rad(90.0 + rng.uniform(-3.0, 3.0))
        q = quaternion_multiply(quaternion_exp(0.5 * angle * mj[:, None] * AXIS), DOWN)
        demos.append((t, p, q))
    negative = (t, demos[0][1] + np.array([0.0, 0.04, 0.0]))
    return demos, negative


def fit(positives, negatives=(), **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # ConvergenceWarning of the tiny mixtures
        return PNDMP(**PARAMS).fit(positives, negatives, **kwargs)


def deg(q, ref):
    return np.rad2deg(quaternion_distance(q, ref))


@pytest.fixture(scope="module")
def data():
    return reach()


@pytest.fixture(scope="module")
def plain(data):
    demos, negative = data
    return fit([(t, p) for t, p, _ in demos], [negative])


@pytest.fixture(scope="module")
def oriented(data):
    demos, negative = data
    return fit(demos, [negative])


@pytest.fixture(scope="module")
def old_file():
    with open(os.path.join(HERE, "data", "model_v1_0.json"), encoding="utf-8") as fh:
        return json.load(fh)


# --- positions are what they were --------------------------------------------------------

def _same_plan(a, b):
    for name in ("t", "position", "velocity", "acceleration", "force_covariance"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.end_index == b.end_index


def test_positions_are_bit_identical_with_and_without_orientations(data, plain, oriented):
    demos, negative = data
    again = fit([(t, p) for t, p, _ in demos], [negative], orientations=None)
    for lam in (0.0, 0.3, 0.9):
        a = plain.generate(START, GOAL, negative_weight=lam)
        _same_plan(a, again.generate(START, GOAL, negative_weight=lam))
        _same_plan(a, oriented.generate(START, GOAL, negative_weight=lam))
        assert a.orientation is None and a.angular_velocity is None
    assert plain.orientation_ is None


def test_a_format_1_0_file_loads_and_plans_as_before(old_file):
    assert old_file["format_version"] == [1, 0] and "orientation" not in old_file
    model = model_from_dict(PNDMP, old_file)
    assert model.orientation_ is None
    for lam, stored in old_file["plans_before_orientation"].items():
        plan = model.generate(OLD_START, OLD_GOAL, negative_weight=float(lam))
        assert_allclose(plan.t, stored["t"], rtol=1e-12, atol=0)
        assert_allclose(plan.position, stored["position"], rtol=1e-12, atol=1e-12)
        assert_allclose(plan.velocity, stored["velocity"], rtol=1e-12, atol=1e-12)
        assert plan.end_index == stored["end_index"] and plan.orientation is None


def test_a_fit_of_the_old_demonstrations_plans_as_before(old_file):
    pos, neg = old_demos()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = PNDMP(**OLD_PARAMS).fit(pos, neg)
    assert model.get_params() == old_file["hyperparameters"]      # no new hyperparameter
    for lam, stored in old_file["plans_before_orientation"].items():
        plan = model.generate(OLD_START, OLD_GOAL, negative_weight=float(lam))
        assert_allclose(plan.position, stored["position"], rtol=0, atol=1e-6)
        assert plan.end_index == stored["end_index"]


# --- the forms orientations come in ------------------------------------------------------

def test_every_form_learns_the_same_orientation(data, oriented):
    demos, negative = data
    plans = [oriented.generate(START, GOAL)]
    as_argument = fit([(t, p) for t, p, _ in demos], [negative],
                      orientations=[q for _, _, q in demos])
    as_mapping = fit([{"times": t, "positions": p, "orientations": q} for t, p, q in demos],
                     [negative])
    as_trajectory = fit([Trajectory(t, p, p, p, None, p[0], p[-1], 0.0, orientation=q)
                         for t, p, q in demos], [negative])
    for model in (as_argument, as_mapping, as_trajectory):
        plans.append(model.generate(START, GOAL))
        assert np.array_equal(model.orientation_.means_, oriented.orientation_.means_)
    for plan in plans[1:]:
        assert np.array_equal(plan.orientation, plans[0].orientation)


def test_negatives_orientations_are_not_used(data, oriented):
    demos, negative = data
    spun = (negative[0], negative[1], quaternion_exp(np.zeros((len(negative[0]), 3)) + 0.3))
    other = fit(demos, [spun])
    _same_plan(other.generate(START, GOAL), oriented.generate(START, GOAL))
    assert np.array_equal(other.generate(START, GOAL).orientation,
                          oriented.generate(START, GOAL).orientation)


# --- plans ------------------------------------------------------------------------------

def test_plans_turn_the_hand_from_the_mean_start_to_the_mean_goal(data, oriented):
    demos, _ = data
    plan = oriented.generate(START, GOAL)
    o = plan.orientation
    assert o.shape == (len(plan.t), 4) and plan.angular_velocity.shape == (len(plan.t), 3)
    assert_allclose(oriented.orientation_.start_, mean_quaternion([q[0] for *_, q in demos]))
    assert np.array_equal(o[0], oriented.orientation_.start_)
    assert deg(o[-1], oriented.orientation_.goal_) < 0.5              # the settled plan
    # at x = 1 a DMP is near, not at, its goal (s_end f != 0; docs/method.md, 1.7)
    assert deg(o[plan.end_index], oriented.orientation_.goal_) < 1.0  # measured 0.51 (K = 4)
    assert np.max(np.abs(np.linalg.norm(o, axis=1) - 1.0)) < 1e-9
    assert np.all(np.sum(o[1:] * o[:-1], axis=1) > 0.0)
    assert deg(o[len(o) // 4], o[0]) > 10.0                        # it turns along the way
    reproduced = oriented.generate(demos[1][1][0], demos[1][1][-1], n_points=120,
                                   start_orientation=demos[1][2][0],
                                   goal_orientation=demos[1][2][-1])
    assert np.mean(deg(reproduced.orientation[:120], demos[1][2])) < 1.0


def test_given_start_and_goal_orientations_are_honoured(oriented):
    goal = quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(60.0) * np.array([0.0, 1, 0])),
                               oriented.orientation_.goal_)
    start = [0.0, 0.0, 0.0, 1.0]
    plan = oriented.generate(START, GOAL, start_orientation=start, goal_orientation=goal)
    assert np.array_equal(plan.orientation[0], start)
    assert deg(plan.orientation[-1], goal) < 0.5
    assert deg(plan.orientation[plan.end_index], goal) < 1.0                # measured 0.72


def test_the_negative_weight_leaves_the_orientation_alone(oriented):
    a = oriented.generate(START, GOAL, negative_weight=0.0)
    b = oriented.generate(START, GOAL, negative_weight=0.6)
    n = min(len(a.t), len(b.t))
    assert not np.array_equal(a.position[:n], b.position[:n])
    assert np.array_equal(a.orientation[:n], b.orientation[:n])


def test_duration_scales_time_not_the_turn(oriented):
    a = oriented.generate(START, GOAL, settle=False)
    b = oriented.generate(START, GOAL, duration=2.0 * oriented.duration_, settle=False)
    assert_allclose(b.orientation, a.orientation, rtol=0, atol=1e-12)
    assert_allclose(b.angular_velocity, a.angular_velocity / 2.0, rtol=1e-9, atol=1e-12)


def test_the_euler_integrator_rolls_the_orientation_out_by_euler(data):
    demos, negative = data
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        euler = PNDMP(**PARAMS, integrator="euler").fit(demos, [negative])
    plan = euler.generate(START, GOAL)
    expected = euler.orientation_.generate(plan.t, duration=euler.duration_, method="euler")
    assert np.array_equal(plan.orientation, expected.orientation)


# --- model files and refits --------------------------------------------------------------

def test_save_and_load_round_trip_bit_for_bit(oriented, tmp_path):
    path = tmp_path / "model.json"
    oriented.save(path)
    with open(path, encoding="utf-8") as fh:
        d = json.load(fh)
    assert d["format_version"] == list(FORMAT_VERSION) == [1, 1] and "orientation" in d
    again = PNDMP.load(path)
    goal = [0.0, 0.0, 0.0, 1.0]
    a = oriented.generate(START, GOAL, goal_orientation=goal, negative_weight=0.45)
    b = again.generate(START, GOAL, goal_orientation=goal, negative_weight=0.45)
    _same_plan(a, b)
    assert np.array_equal(a.orientation, b.orientation)
    assert np.array_equal(a.angular_velocity, b.angular_velocity)


def test_a_model_without_orientation_writes_no_orientation(plain):
    assert "orientation" not in json.loads(dumps_model(plain))
    assert loads_model(PNDMP, dumps_model(plain)).orientation_ is None


def test_partial_fit_with_negatives_keeps_the_orientation(data, oriented):
    demos, negative = data
    model = loads_model(PNDMP, dumps_model(oriented))
    before = model.generate(START, GOAL).orientation
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(negatives=[(negative[0], negative[1] + 0.01)])
    assert np.array_equal(model.generate(START, GOAL, settle=False).orientation,
                          before[:PARAMS["n_points"]])


def test_partial_fit_with_oriented_positives_refits_the_orientation(data):
    demos, negative = data
    model = fit(demos[:3], [negative])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(positives=demos[3:])
    assert len(model.orientation_.samples_) == 4
    assert np.array_equal(model.orientation_.means_, fit(demos, [negative]).orientation_.means_)


# --- errors -----------------------------------------------------------------------------

def _bad_fits(demos, negative):
    pos = [(t, p) for t, p, _ in demos]
    quats = [q for *_, q in demos]
    return [
        (dict(positives=[demos[0], pos[1]]),
         "positives[1] must carry orientations like positives[0], got none; give every "
         "positive demonstration orientations, or none."),
        (dict(positives=pos, orientations=quats[:2]),
         "orientations must have one entry per positive demonstration, got 2 for 4."),
        (dict(positives=demos, orientations=quats),
         "positives[0] carries orientations and the orientations argument is given too; give "
         "them one way."),
        (dict(positives=[{"positions": pos[0][1], "times": pos[0][0], "orientation": quats[0]}]),
         "positives[0] must hold its quaternions under the key 'orientations', got the key "
         "'orientation'."),
        (dict(positives=pos[:1], orientations=[quats[0][:50]]),
         "positives[0] orientations must have one row per position, got 50 rows for 120 "
         "positions."),
        (dict(positives=pos[:1], orientations=[quats[0][:, :3]]),
         "positives[0] orientations must have shape (n_samples, 4) (quaternions x, y, z, w), "
         "got (120, 3)."),
        (dict(positives=pos[:1], orientations=[2.0 * quats[0]]),
         "positives[0] orientations must hold unit quaternions (x, y, z, w), got norm 2.0 at "
         "row 0; normalise them"),
    ]


@pytest.mark.parametrize("case", range(7))
def test_fit_errors(data, case):
    demos, negative = data
    kwargs, msg = _bad_fits(demos, negative)[case]
    with pytest.raises(ValueError, match=re.escape(msg)):
        PNDMP(**PARAMS).fit(**kwargs)


def test_a_failed_refit_leaves_the_model_as_it_was(data):
    demos, negative = data
    model = fit(demos[:2])
    samples = model.positive_samples_
    with pytest.raises(ValueError, match="must carry orientations"):
        model.fit([demos[0], (demos[1][0], demos[1][1])])
    assert model.positive_samples_ is samples


def test_generate_errors(plain, oriented):
    with pytest.raises(ValueError, match=re.escape(
            "start_orientation and goal_orientation need a model fitted with orientations, got "
            "a model without.")):
        plain.generate(START, GOAL, goal_orientation=[0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=re.escape(
            "goal_orientation must be a unit quaternion (x, y, z, w), got norm 0.5.")):
        oriented.generate(START, GOAL, goal_orientation=[0.0, 0.0, 0.0, 0.5])
    with pytest.raises(ValueError, match=re.escape(
            "start_orientation must have shape (4,) (quaternions x, y, z, w), got (3,).")):
        oriented.generate(START, GOAL, start_orientation=[0.0, 0.0, 1.0])


def test_partial_fit_errors(data, plain, oriented):
    demos, _ = data
    with pytest.raises(ValueError, match=re.escape(
            "positives carry orientations, but this model was fitted without; call fit with "
            "all demonstrations to learn them.")):
        loads_model(PNDMP, dumps_model(plain)).partial_fit(positives=demos[:1])
    with pytest.raises(ValueError, match=re.escape(
            "positives must carry orientations: this model learned orientation from every "
            "positive demonstration.")):
        loads_model(PNDMP, dumps_model(oriented)).partial_fit(
            positives=[(demos[0][0], demos[0][1])])
