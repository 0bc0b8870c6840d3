"""The target loop's settings object, the old dagger() keywords, the strategies and the guard
as one callable (issue 17, section 4)."""
import dataclasses
import re
import warnings

import numpy as np
import pytest

from pndmp_core.dagger import (LEGACY_KEYWORDS, Constraints, GuardStep, TargetLoopSettings,
                               TargetNegatives, dagger, default_lambda_grid, demos_spread,
                               guard_line_search, settings_fields, target_failure)
from pndmp_experiments.executors import CircleObstacleExecutor

N = 100
START, GOAL = np.zeros(2), np.array([10.0, 0.0])


def _one_sided(n_demos=5, n=N):
    x = np.linspace(0.0, 1.0, n)
    u = x ** 3 * (10 - 15 * x + 6 * x ** 2)
    return [(2.0 * x, np.column_stack([10 * u, (1.5 + 0.1 * i) * np.sin(np.pi * u)]))
            for i in range(n_demos)]


def _model(**kw):
    from pndmp_core.pndmp import PNDMP
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return PNDMP(4, negative_weight=0.6, n_points=N, n_path_steps=1, path_tol=1e-6,
                     **kw).fit(_one_sided())


def test_defaults_are_the_measured_loop_and_every_field_has_a_unit_and_a_range():
    s = TargetLoopSettings()
    # ramp, need_factor and shape_window as measured in issue 17 (docs/decisions/dagger.md,
    # "Narrower, lower detours")
    assert (s.push, s.gain, s.window, s.ramp, s.domain, s.direction) == (
        1.2, 0.6, 30, 15, "force", "fixed")
    assert (s.shape_bound_fraction, s.need_factor, s.search_range, s.deficit_floor) == (
        0.5, 1.0, "grid", 0.05)
    assert s.trust_region is None and s.model_params() == {"trust_region": None}
    np.testing.assert_array_equal(s.grid(), default_lambda_grid())
    assert s.shape_window == s.effective_shape_window == 60
    assert s.replace(shape_window=0).effective_shape_window == 15     # the ramp, force domain
    assert s.replace(shape_window=0, domain="position").effective_shape_window == 30
    assert s.replace(shape_window=45).effective_shape_window == 45
    for name, default, ros, meta in settings_fields():
        assert meta["doc"], name
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            assert meta["unit"] and meta["low"] is not None, name
        assert ros is not None, name          # a ROS parameter needs a typed value
    fields = {name: ros for name, _, ros, _ in settings_fields()}
    assert fields["trust_region"] == 0.0 and fields["margin"] == 0.003
    assert len(fields["lambda_grid"]) == 57
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.push = 2.0


@pytest.mark.parametrize("changes, error, message", [
    (dict(push=0.0), ValueError, "push must be in (0, 100], got 0.0."),
    (dict(window=0), ValueError, "window must be in [1, 100000], got 0."),
    (dict(window=2.5), TypeError, "window must be an integer, got float."),
    (dict(domain="joint"), ValueError, "domain must be one of 'force', 'position', got "
                                       "'joint'."),
    (dict(guard=1), TypeError, "guard must be a bool, got int."),
    (dict(lambda_grid=[]), ValueError, "lambda_grid must hold at least one finite number"),
    (dict(lambda_grid=[0.0, -1.0]), ValueError, "lambda_grid must lie in [0, 100], got "
                                                "values from -1 to 0."),
    (dict(bound_growth=1.0), ValueError, "bound_growth must be in (1, 100], got 1.0."),
    (dict(trust_region=-3.0), ValueError, "trust_region must be in (0, 1000], got -3.0."),
    (dict(need_factor=None), TypeError, "need_factor must not be None."),
])
def test_a_bad_value_fails_where_the_settings_are_made(changes, error, message):
    with pytest.raises(error, match=re.escape(message)):
        TargetLoopSettings(**changes)


def test_trust_region_zero_means_none_and_the_grid_is_sorted():
    assert TargetLoopSettings(trust_region=0.0).trust_region is None
    assert TargetLoopSettings(trust_region=3).trust_region == 3.0
    assert TargetLoopSettings(lambda_grid=[0.5, 0.0, 0.2]).lambda_grid == (0.0, 0.2, 0.5)


def _run(model, max_iter=4, **kw):
    ex = CircleObstacleExecutor((5.0, 1.3), 0.5, margin=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return dagger(model, START, GOAL, ex, max_iter=max_iter,
                      positives_for_shape=_one_sided(), **kw)


def test_old_keywords_map_to_the_settings_with_a_deprecation_warning():
    assert set(LEGACY_KEYWORDS.values()) <= {f.name for f in
                                             dataclasses.fields(TargetLoopSettings)}
    old = dict(push=1.0, integral_gain=0.5, shape_bound_fraction=0.8, shape_relax=0,
               need_factor=1.1)
    with pytest.warns(DeprecationWarning, match=re.escape(
            "pass settings=TargetLoopSettings(push=..., gain=..., shape_bound_fraction=..., "
            "max_widenings=..., need_factor=...)")):
        dagger(_model(), START, GOAL, CircleObstacleExecutor((5.0, 1.3), 0.5, margin=0.1),
               max_iter=1, **old)
    a = _run(_model(), **old)
    b = _run(_model(), settings=TargetLoopSettings(push=1.0, gain=0.5, shape_bound_fraction=0.8,
                                                   max_widenings=0, need_factor=1.1))
    assert [r.query_lambda for r in a.iterations] == [r.query_lambda for r in b.iterations]
    for ra, rb in zip(a.iterations, b.iterations):
        np.testing.assert_array_equal(ra.trajectory.position, rb.trajectory.position)
    with pytest.raises(TypeError, match="unexpected keyword argument 'gain'"):
        dagger(None, START, GOAL, None, gain=0.5)        # a field is not an old keyword


def test_the_target_loop_sets_its_model_settings_and_says_so(caplog):
    model = _model(trust_region=3.0)
    with caplog.at_level("INFO", logger="pndmp_core.dagger"):
        res = _run(model)
    assert res.model_changes == {"trust_region": (3.0, None)}
    assert model.trust_region is None
    assert "the target loop refits with trust_region=None (was 3.0)" in caplog.text
    kept = _model(trust_region=3.0)
    res = _run(kept, settings=TargetLoopSettings(trust_region=3.0))
    assert res.model_changes == {} and kept.trust_region == 3.0
    informative = _model(trust_region=3.0)
    assert _run(informative, negative="informative").model_changes == {}
    assert informative.trust_region == 3.0           # only the target loop sets it


def test_guard_line_search_is_one_call_from_model_and_stored_contacts():
    """(model, start, goal, stored contacts, settings) -> (lambda, plan, record): what the
    loop does after a refit, callable without the loop (the ROS plan service's future use)."""
    res = _run(_model(), max_iter=2)
    assert not res.iterations[0].success
    loop_choice = res.iterations[0].line_search
    # the contacts the loop stored, rebuilt from the first failure
    state = res.targets
    constraints = Constraints(2)
    first = res.iterations[0]
    end = first.trajectory.end_index + 1
    s = TargetLoopSettings()                          # what the loop ran with
    fresh = TargetNegatives(state.p0, state.times, res.model.settings_, c=state.c,
                            **s.negatives_kwargs())
    target_failure(fresh, constraints, first.trajectory.position[:end], first.outcome,
                   s.need_factor, s.deficit_floor * demos_spread(_one_sided(), end))
    step = guard_line_search(res.model, START, GOAL, constraints)
    assert isinstance(step, GuardStep)
    lam, traj, record = step                          # unpacks as a triple
    assert lam == record.negative_weight == loop_choice.negative_weight
    assert record.bound == pytest.approx(loop_choice.bound)
    np.testing.assert_array_equal(
        traj.position, res.model.generate(START, GOAL, negative_weight=lam).position)
    # contacts far from every index: the shape is judged everywhere else
    mask = constraints.outside(end, 60)
    assert not mask[constraints.index].any()
    assert mask.sum() == end - len(np.unique(np.concatenate(
        [np.arange(max(0, i - 60), min(end, i + 61)) for i in constraints.index])))
