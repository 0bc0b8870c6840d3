"""Tests of pndmp_core.dagger: informative negatives, the 2-D executor, the DAgger loop."""
import re
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_experiments.executors import CircleObstacleExecutor
from pndmp_core.dagger import (Contact,
                               Outcome, informative_negative, shape_rmse)


def _line(n=200, start=(0.0, 0.0), goal=(10.0, 0.0)):
    x = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(start) + x * (np.asarray(goal) - np.asarray(start))


def _traj(path, duration=2.0):
    """A trajectory value as the executor reads it (t and position only)."""
    return SimpleNamespace(t=np.linspace(0.0, duration, len(path)), position=path)


# --------------------------------------------------------------------------- informative_negative

def test_informative_negative_single_contact_closed_form():
    plan = _line()
    contact = Contact(index=100, point=plan[100], normal=np.array([0.0, 2.0]), depth=0.8)
    neg = informative_negative(plan, [contact], push=0.5, window=30)
    # at the contact: displaced by push * depth along the unit normal
    np.testing.assert_allclose(neg[100] - plan[100], [0.0, 0.4], atol=1e-12)
    # raised cosine: half the displacement at half the window, none beyond it
    np.testing.assert_allclose(neg[115] - plan[115], [0.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(neg[:70], plan[:70], atol=0)
    np.testing.assert_allclose(neg[131:], plan[131:], atol=0)


def test_informative_negative_keeps_only_the_part_across_the_path():
    plan = _line()                                   # along +x
    tilted = Contact(index=100, point=plan[100], normal=np.array([1.0, 1.0]), depth=0.8)
    neg = informative_negative(plan, [tilted], push=0.5, window=30, perpendicular=True)
    # the unit normal (1, 1)/sqrt(2) without its x part: (0, 1/sqrt(2)), times push * depth
    np.testing.assert_allclose(neg[100] - plan[100], [0.0, 0.4 / np.sqrt(2)], atol=1e-12)
    head_on = Contact(index=100, point=plan[100], normal=np.array([1.0, 0.0]), depth=0.8)
    np.testing.assert_allclose(informative_negative(plan, [head_on], perpendicular=True), plan,
                               atol=1e-12)
    # the default: the normals as given
    raw = informative_negative(plan, [tilted], push=0.5, window=30)
    np.testing.assert_allclose(raw[100] - plan[100], [0.4 / np.sqrt(2)] * 2, atol=1e-12)


def test_informative_negative_tangent_follows_a_curved_path():
    a = np.linspace(0.0, np.pi, 181)
    arc = np.column_stack([np.cos(a), np.sin(a)])    # unit half circle
    i = 60
    tangent = np.array([-np.sin(a[i]), np.cos(a[i])])
    inward = -arc[i]
    normal = inward + 3.0 * tangent                   # mostly along the motion
    neg = informative_negative(arc, [Contact(i, arc[i], normal, 1.0)], push=1.0, window=20,
                               perpendicular=True)
    d = neg[i] - arc[i]
    # what is left is the inward part only: |normal| = sqrt(10), inward component 1
    np.testing.assert_allclose(d, inward / np.sqrt(10.0), atol=1e-3)


def test_informative_negative_does_not_mutate_inputs():
    plan = _line()
    keep = plan.copy()
    normal = np.array([0.0, 1.0])
    informative_negative(plan, [Contact(50, plan[50], normal, 1.0)], executed=plan[:60])
    np.testing.assert_array_equal(plan, keep)
    np.testing.assert_array_equal(normal, [0.0, 1.0])


def test_informative_negative_extends_cut_path_with_plan():
    plan = _line()
    executed = plan[:80] + np.array([0.0, 0.3])  # deflected and cut at waypoint 79
    neg = informative_negative(plan, [Contact(79, plan[79], [0.0, 1.0], 0.2)], window=5,
                               executed=executed)
    np.testing.assert_allclose(neg[:74], executed[:74])
    np.testing.assert_allclose(neg[85:], plan[85:])


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 199), st.floats(0.0, 2.0),
                          st.floats(-np.pi, np.pi)), min_size=1, max_size=6),
       st.integers(1, 60), st.floats(0.05, 2.0))
def test_informative_negative_bounded_and_smooth(raw, window, push):
    plan = _line()
    contacts = [Contact(i, plan[i], np.array([np.cos(a), np.sin(a)]), d) for i, d, a in raw]
    neg = informative_negative(plan, contacts, push=push, window=window)
    disp = np.linalg.norm(neg - plan, axis=1)
    # never more than push * the deepest contact (a convex combination times an envelope <= 1)
    assert disp.max() <= push * max(d for _, d, _ in raw) + 1e-12
    # zero outside every window
    far = np.ones(len(plan), bool)
    for i, _, _ in raw:
        far[max(0, i - window + 1): i + window] = False
    assert np.all(disp[far] == 0)
    # continuity: neighbour steps bounded by the bump's largest slope (pi/2 per half-width)
    # plus the blending of directions between contacts
    step = np.linalg.norm(np.diff(neg - plan, axis=0), axis=1)
    assert step.max() <= push * max(d for _, d, _ in raw) * (np.pi / window + 2.0) + 1e-9


@pytest.mark.parametrize("kwargs, message", [
    (dict(contacts=[]), "contacts must not be empty, got 0 contacts."),
    (dict(push=0.0), "push must be in (0, inf), got 0.0."),
    (dict(window=0), "window must be in [1, inf), got 0."),
    (dict(contacts=[Contact(200, [0, 0], [0, 1], 1.0)]),
     "contact indices must be in [0, 199], got [200.0]."),
    (dict(contacts=[Contact(5, [0, 0], [0, 0], 1.0)]),
     "contact normals must be non-zero vectors."),
    (dict(contacts=[Contact(5, [0, 0], [0, 1], -1.0)]),
     "contact depths must be finite and >= 0, got [-1.0]."),
    (dict(executed=np.zeros((201, 2))),
     "executed must have shape (n_exec <= 200, 2), got (201, 2)."),
])
def test_informative_negative_errors(kwargs, message):
    args = dict(contacts=[Contact(5, [0, 0], [0, 1], 1.0)])
    args.update(kwargs)
    contacts = args.pop("contacts")
    with pytest.raises(ValueError, match=re.escape(message)):
        informative_negative(_line(), contacts, **args)


# --------------------------------------------------------------------------- executor

def _dense_clearance(path, center, radius, margin, n_sub=400):
    """Reference: clearance by dense sampling of every segment."""
    u = np.linspace(0.0, 1.0, n_sub)[None, :, None]
    pts = path[:-1, None, :] + u * (path[1:] - path[:-1])[:, None, :]
    return np.linalg.norm(pts - center, axis=-1).min() - radius - margin


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.2, 3.0), st.floats(0.0, 0.5))
def test_executor_clearance_matches_dense_sampling(seed, radius, margin):
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.normal(scale=0.5, size=(30, 2)), axis=0)
    center = path[rng.integers(30)] + rng.normal(scale=1.0, size=2)
    ex = CircleObstacleExecutor(center, radius, margin=margin)
    out = ex.execute(_traj(path))
    ref = _dense_clearance(path, center, radius, margin)
    # dense sampling can only overestimate the true segment minimum
    assert out.min_clearance <= ref + 1e-12
    assert ref - out.min_clearance < 1e-3 * (1 + np.abs(path).max())
    assert out.success == (out.min_clearance >= 0)


def test_executor_contacts_point_into_the_obstacle():
    path = _line()
    center = np.array([5.0, 0.3])
    out = CircleObstacleExecutor(center, 1.0, margin=0.1).execute(_traj(path))
    assert not out.success and out.contacts
    for c in out.contacts:
        np.testing.assert_allclose(np.linalg.norm(c.normal), 1.0)
        # the normal points from the robot point to the centre
        to_c = center - c.point
        np.testing.assert_allclose(c.normal, to_c / np.linalg.norm(to_c), atol=1e-12)
        # depth equals the clearance deficit at that point
        np.testing.assert_allclose(c.depth, 1.1 - np.linalg.norm(to_c), atol=1e-12)
        assert c.depth > 0
    # a straight line at distance 0.3 from the centre: deepest deficit 1.1 - 0.3
    np.testing.assert_allclose(out.min_clearance, 0.3 - 1.1, atol=1e-12)
    # the negative is displaced toward the centre (positive y) at the deepest contact
    deepest = max(out.contacts, key=lambda c: c.depth)
    assert out.negative[deepest.index, 1] > path[deepest.index, 1] + 0.1


def test_executor_stop_at_contact_cuts_the_path():
    path = _line()
    out = CircleObstacleExecutor([5.0, 0.0], 1.0, stop_at_contact=True).execute(_traj(path))
    first = out.contacts[0].index
    assert len(out.executed_path) == first + 1 == len(out.times)
    assert all(c.index <= first for c in out.contacts)
    assert out.negative.shape == path.shape


def test_executor_success_when_clear():
    path = _line()
    out = CircleObstacleExecutor([5.0, 3.0], 1.0).execute(_traj(path))
    assert out.success and out.contacts == [] and out.negative is None
    assert out.first_contact is None
    np.testing.assert_allclose(out.min_clearance, 2.0, atol=1e-12)


def test_executor_errors():
    with pytest.raises(ValueError, match=re.escape("radii must be finite and > 0, got [0.0].")):
        CircleObstacleExecutor([0.0, 0.0], 0.0)
    ex = CircleObstacleExecutor([0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match=re.escape("path must have 2 columns, got 3.")):
        ex.clearance(np.zeros((5, 3)))


# --------------------------------------------------------------------------- shape_rmse

def test_shape_rmse_nearest_positive_and_resampling():
    path = _line(200)
    far = _line(50) + np.array([0.0, 2.0])
    near = _line(80) + np.array([0.0, 0.5])  # different length: resampled, still a line
    t = np.linspace(0, 1, 80)
    np.testing.assert_allclose(shape_rmse(path, [far, (t, near)]), 0.5, atol=1e-12)
    assert np.isnan(shape_rmse(path, []))


def test_outcome_first_contact_is_earliest():
    out = Outcome(True, np.zeros((3, 2)), np.zeros(3),
                  contacts=[Contact(7, [1.0, 1.0], [0, 1], 0.1),
                            Contact(2, [2.0, 0.0], [0, 1], 0.1)])
    np.testing.assert_array_equal(out.first_contact, [2.0, 0.0])


# --------------------------------------------------------------------------- the loop

def _both_sides(n=6, n_points=100):
    """Positives from (0, 0) to (10, 0) bulging up and down alternately (min-jerk timing)."""
    x = np.linspace(0.0, 1.0, n_points)
    u = x ** 3 * (10 - 15 * x + 6 * x ** 2)
    return [(2.0 * x, np.column_stack([10 * u, (2.0 + 0.1 * i) * (-1) ** i * np.sin(np.pi * u)]))
            for i in range(n)]


def _fitted(model_cls=None, **kw):
    from pndmp_core.pndmp import PNDMP
    model_cls = model_cls or PNDMP
    params = dict(negative_weight=0.6, random_state=0, n_path_steps=1, path_tol=1e-6,
                  n_points=100) if model_cls is PNDMP else dict(random_state=0, n_points=100)
    params.update(kw)
    return model_cls(4, **params).fit(_both_sides())


START, GOAL = np.zeros(2), np.array([10.0, 0.0])


def test_dagger_stops_at_once_when_the_first_rollout_is_clear():
    from pndmp_core.dagger import dagger
    model = _fitted()
    result = dagger(model, START, GOAL, CircleObstacleExecutor([5.0, 6.0], 1.0),
                    positives_for_shape=_both_sides())
    assert (result.success, result.status, result.n_iter) == (True, "success", 1)
    assert result.negatives == [] and result.model is model
    rec = result.iterations[0]
    assert rec.iteration == 1 and rec.success and rec.first_contact is None
    end = rec.trajectory.end_index + 1  # the shape is judged up to x = 1 (no settling tail)
    np.testing.assert_allclose(rec.shape_rmse, shape_rmse(rec.trajectory.position[:end],
                                                          _both_sides()))


@pytest.mark.parametrize("negative", ["informative", "executed"])
def test_dagger_adds_one_negative_per_failure_and_records_it(negative):
    from pndmp_core.dagger import dagger
    model = _fitted()
    executor = CircleObstacleExecutor([5.0, 0.2], 1.0, margin=0.1)
    seen = []
    result = dagger(model, START, GOAL, executor, max_iter=3, negative=negative,
                    positives_for_shape=_both_sides(), progress=seen.append)
    assert [r.iteration for r in result.iterations] == list(range(1, result.n_iter + 1))
    assert seen == result.iterations
    n_fail = sum(not r.success for r in result.iterations)
    # a negative is added after every failure but the last iteration's
    expected = n_fail - (0 if result.success else 1)
    assert len(result.negatives) == expected == len(model.negative_samples_)
    assert result.status == ("success" if result.success else "max_iter")
    first = result.iterations[0]
    assert not first.success          # the obstacle sits on the plan
    out = first.outcome
    t, neg = result.negatives[0]["times"], result.negatives[0]["positions"]
    # the negative carries the planned goal, not the point where the plan ended
    np.testing.assert_array_equal(result.negatives[0]["goal"], first.trajectory.goal)
    end = first.trajectory.end_index + 1  # learned up to x = 1, not the settling tail
    np.testing.assert_array_equal(t, first.trajectory.t[:end])
    if negative == "informative":
        np.testing.assert_allclose(neg, out.negative[:end])
    else:
        np.testing.assert_allclose(neg, first.trajectory.position[:end])
    np.testing.assert_allclose(first.min_clearance, out.min_clearance)
    np.testing.assert_array_equal(first.first_contact, out.contacts[0].point)


def test_lambda_step_policy_raises_the_query_lambda_up_to_its_cap():
    """A plan that moves less than the last failure's depth gets lambda + step, capped."""
    from pndmp_core.dagger import dagger
    model = _fitted()
    # every plan fails, 1000 units deep: no plan can move that far, so every step applies
    executor = CircleObstacleExecutor([5.0, 0.0], 1.0, margin=1000.0)
    result = dagger(model, START, GOAL, executor, max_iter=4, negative="executed",
                    lambda_step=0.3, lambda_max=1.2)
    assert not any(r.success for r in result.iterations)
    np.testing.assert_allclose([r.query_lambda for r in result.iterations],
                               [0.6, 0.9, 1.2, 1.2], atol=1e-12)
    unstepped = dagger(_fitted(), START, GOAL, executor, max_iter=3, negative="executed")
    np.testing.assert_allclose([r.query_lambda for r in unstepped.iterations], [0.6] * 3)


def test_dagger_shape_guard_ends_with_failed_shape():
    from pndmp_core.dagger import dagger
    result = dagger(_fitted(), START, GOAL, CircleObstacleExecutor([5.0, 6.0], 1.0),
                    shape_bound=1e-6, positives_for_shape=_both_sides())
    assert (result.success, result.status, result.n_iter) == (False, "failed_shape", 1)


def test_dagger_runs_with_the_tlfsd_baseline():
    from pndmp_core.dagger import dagger
    from pndmp_experiments.tlfsd import TLFSD
    model = _fitted(TLFSD)
    # the default negative of a model without replace_negatives is the informative one
    result = dagger(model, START, GOAL, CircleObstacleExecutor([5.0, 0.2], 1.0, margin=0.1),
                    max_iter=2)
    assert len(model.negatives_) == len(result.negatives)
    assert np.isnan(result.iterations[0].shape_rmse)


def test_dagger_errors():
    from pndmp_core.dagger import dagger
    with pytest.raises(ValueError, match=re.escape(
            "positives_for_shape must be given when shape_bound is set, got None.")):
        dagger(None, START, GOAL, None, shape_bound=1.0)
    with pytest.raises(ValueError, match=re.escape(
            "negative must be one of 'target', 'informative', 'executed', got 'plan'.")):
        dagger(None, START, GOAL, None, negative="plan")
    with pytest.raises(ValueError, match=re.escape("max_iter must be in [1, inf), got 0.")):
        dagger(None, START, GOAL, None, max_iter=0)
