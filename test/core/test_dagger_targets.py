"""Tests of the target loop of pndmp_core.dagger: regions, integral update, projection,
force-domain negatives, the lambda line search, and the loop on 2-D circle cases."""
import functools
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_core.dagger import (Constraints, Contact, TargetNegatives, bump_response, dagger,
                               default_lambda_grid, demos_spread, force_bump,
                               lambda_line_search, project_normals, response_efficiency,
                               TargetLoopSettings)
from pndmp_core.dmp import DMPSettings, rollout
from pndmp_experiments.executors import CircleObstacleExecutor

N = 200
T = np.linspace(0.0, 2.0, N)


def _line(n=N):
    x = np.linspace(0.0, 1.0, n)[:, None]
    return np.hstack([10.0 * x, np.zeros((n, 1))])


def _state(p0=None, **kw):
    p0 = _line() if p0 is None else p0
    return TargetNegatives(p0, np.linspace(0.0, 2.0, len(p0)), DMPSettings(), **kw)


def _contacts(path, idx, normal, depth):
    return [Contact(int(i), path[i], np.asarray(normal, float), float(depth)) for i in idx]


# --------------------------------------------------------------------------- projection

def test_project_normals_removes_the_along_track_part_and_normalises():
    path = _line()
    out = project_normals(path, _contacts(path, [50], [3.0, 4.0], 1.0))
    np.testing.assert_allclose(out, [[0.0, 1.0]], atol=1e-12)
    # head-on: nothing across the path
    np.testing.assert_allclose(project_normals(path, _contacts(path, [50], [1.0, 0.0], 1.0)),
                               [[0.0, 0.0]], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(5, 175), st.floats(-3.0, 3.0), st.floats(0.1, 3.0))
def test_project_normals_on_an_arc_is_the_unit_inward_part(i, along, inward_len):
    a = np.linspace(0.0, np.pi, 181)
    arc = np.column_stack([np.cos(a), np.sin(a)])
    tangent = np.array([-np.sin(a[i]), np.cos(a[i])])
    inward = -arc[i]
    out = project_normals(arc, _contacts(arc, [i], inward_len * inward + along * tangent, 1.0))
    # central differences on a uniform arc: the tangent is exact up to its length
    np.testing.assert_allclose(out[0], inward, atol=1e-9)


# --------------------------------------------------------------------------- regions

def test_overlapping_failures_make_one_region_and_replace_its_negative():
    p0 = _line()
    s = _state(p0, domain="position", push=1.0, gain=0.5)
    s.add_failure(p0, _contacts(p0, range(90, 101), [0.0, -1.0], 0.4))
    first = s.negative()
    # closed form: G = -gain push depth * envelope * (0, -1) => negative = p0 - G / c
    np.testing.assert_allclose(first[95] - p0[95], [0.0, -0.2], atol=1e-12)
    # a second failure whose window overlaps the first: the same region, one negative
    plan = p0.copy()
    plan[:, 1] += 0.1
    s.add_failure(plan, _contacts(plan, range(110, 121), [0.0, -1.0], 0.2))
    assert len(s.regions) == 1 and s.regions[0].n_failures == 2
    assert (s.regions[0].lo, s.regions[0].hi) == (90, 120)
    # integral: the region's G grew by gain push depth at the new contacts
    np.testing.assert_allclose(s.negative()[115] - p0[115],
                               first[115] - p0[115] + [0.0, -0.1], atol=1e-12)
    # a disjoint failure opens a second region; the first one's offset is not diluted
    before = s.offset().copy()
    s.add_failure(p0, _contacts(p0, range(10, 15), [0.0, 1.0], 0.3))
    assert len(s.regions) == 2
    np.testing.assert_allclose(s.offset()[60:], before[60:], atol=1e-12)
    # windows: contacts' spans +- window
    mask = s.windows()
    assert mask[60] and mask[150] and not mask[151] and mask[0] and not mask[46]


def test_dagger_target_keeps_one_negative_in_the_model():
    from pndmp_core.pndmp import PNDMP
    pos = _one_sided()
    model = PNDMP(4, negative_weight=0.6, n_points=N, n_path_steps=1, path_tol=1e-6,
                  trust_region=None, negative_covariance="positive_scatter").fit(pos)
    # an obstacle the first plans run into, several failures expected
    res = dagger(model, START, GOAL, CircleObstacleExecutor([5.0, 1.6], 0.6, margin=0.1),
                 max_iter=3, positives_for_shape=pos, guard=False, integral_gain=0.2)
    n_fail = sum(not r.success for r in res.iterations)
    assert n_fail >= 2
    assert len(model.negative_samples_) == 1            # replaced, never added
    assert len(res.negatives) == n_fail - (0 if res.success else 1)
    np.testing.assert_allclose(model.force_samples([res.negatives[-1]])[0],
                               model.negative_samples_[0])


# --------------------------------------------------------------------------- integral update

@pytest.mark.parametrize("domain", ["position", "force"])
def test_integral_update_closed_form_on_a_1d_dmp(domain):
    """A linear plant (the plan moves by ``-eff c`` times the negative's offset) and one
    contact: the lift after n failures is ``h (1 - (1 - a)^n)``, ``a = eff gain push``."""
    settings_ = DMPSettings()
    y = rollout(np.zeros(1), np.ones(1), T, np.zeros((N, 1)), settings_).position
    h, eff, gain, push, c, i = 0.3, 0.8, 0.6, 1.2, 1.0, 120
    s = TargetNegatives(y, T, settings_, c=c, push=push, gain=gain, domain=domain)
    limit = y[i, 0] - h          # the obstacle: y must stay below this at index i
    plan = y.copy()
    a = eff * gain * push
    for n in range(1, 8):
        depth = plan[i, 0] - limit
        assert depth > 0
        s.add_failure(plan, [Contact(i, plan[i], np.array([1.0]), depth)])
        plan = y - eff * c * s.offset()
        lift = y[i, 0] - plan[i, 0]
        np.testing.assert_allclose(lift, h * (1 - (1 - a) ** n), rtol=1e-9)


# --------------------------------------------------------------------------- force domain

def test_bump_response_is_the_dmp_response_and_peaks_at_the_span_centre():
    settings_ = DMPSettings()
    lag, bump, r = response_efficiency(T, settings_, 90, 110, 60)
    assert 10 <= lag <= 60
    assert abs(int(np.argmax(r)) - 100) <= 1
    np.testing.assert_allclose(bump, force_bump(N, 90, 110, 60, lag))
    ref = rollout(np.zeros(1), np.zeros(1), T, bump[:, None], settings_, method="euler")
    # two integrators of one linear system agree to first order
    np.testing.assert_allclose(bump_response(T, bump, settings_), ref.position[:, 0],
                               atol=2e-2 * np.abs(r).max())
    assert np.all(bump >= 0) and np.all(r >= -1e-12)


def _one_sided(n_demos=5, n=N):
    x = np.linspace(0.0, 1.0, n)
    u = x ** 3 * (10 - 15 * x + 6 * x ** 2)
    return [(2.0 * x, np.column_stack([10 * u, (1.5 + 0.1 * i) * np.sin(np.pi * u)]))
            for i in range(n_demos)]


START, GOAL = np.zeros(2), np.array([10.0, 0.0])


def _model(pos=None, k=4):
    from pndmp_core.pndmp import PNDMP
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return PNDMP(k, negative_weight=0.6, n_points=N, n_path_steps=1, path_tol=1e-6,
                     trust_region=None, negative_covariance="positive_scatter").fit(
            _one_sided() if pos is None else pos)


def _plan_and_targets(model):
    """The lambda = 0 plan, its end (x = 1) + 1, its positions there and fresh targets."""
    tr = model.generate(START, GOAL, negative_weight=0.0)
    end = tr.end_index + 1
    p0 = tr.position[:end]
    return tr, end, p0, TargetNegatives(p0, tr.t[:end], model.settings_)


@pytest.mark.parametrize("ramp", [60, 15])
def test_force_domain_negative_has_a_one_signed_force_signature(ramp):
    model = _model()
    tr, end, p0, _ = _plan_and_targets(model)
    s = TargetNegatives(p0, tr.t[:end], model.settings_, ramp=ramp)
    s.add_failure(p0, _contacts(p0, range(90, 111), [0.0, -1.0], 0.5))
    demo = lambda p: dict(times=tr.t[:end], positions=p, start=START, goal=GOAL)  # noqa: E731
    f0, fn = model.force_samples([demo(p0), demo(s.negative())])
    along = (fn[:, 1:] - f0[:, 1:]) @ s.regions[0].direction
    peak = np.abs(along).max()
    assert peak > 1.0
    # into the obstacle everywhere: the wrong-sign part is the force extraction's
    # second-order discretisation error, which grows as 1 / ramp^2 (measured 0.018 % of the
    # peak at 60 samples, 0.32 % at 15): at most 0.1 % at 60, scaled
    tol = 1e-3 * (60 / ramp) ** 2
    assert -along.min() <= tol * peak if along.max() == peak else along.max() <= tol * peak
    assert along.max() == peak                       # direction points into the obstacle
    # the negative's offset at the deepest contact is -G / c
    r = s.regions[0]
    np.testing.assert_allclose(s.negative()[r.deepest] - p0[r.deepest],
                               -r.target[r.deepest] / s.c, atol=1e-12)


def test_first_refit_moves_the_deepest_contact_away_monotonically_in_lambda():
    model = _model()
    tr, end, p0, s = _plan_and_targets(model)
    # an obstacle on the inside of the arcs, below the plan: away is +y (up, outward)
    s.add_failure(p0, _contacts(p0, range(90, 111), [0.0, -1.0], 0.4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(negatives=[dict(times=tr.t[:end], positions=s.negative(),
                                          start=START, goal=GOAL)], replace_negatives=True)
    lams = np.round(np.arange(0.0, 0.61, 0.05), 2)
    move = np.array([model.generate(START, GOAL, negative_weight=lam).position[100, 1] - p0[100, 1]
                     for lam in lams])
    assert move[0] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(move) >= -1e-6), move
    assert move[-1] > 0.1, move


# --------------------------------------------------------------------------- line search

def test_line_search_picks_the_smallest_feasible_shape_ok_lambda():
    p0 = _line()
    bump = np.zeros_like(p0)
    bump[80:121, 1] = 1.0          # the move inside the failure window
    bump[:, 1] += 0.01             # and a little everywhere (shape cost outside)
    c = Constraints(2)
    c.add(p0, [100], [[0.0, 1.0]], [0.5])
    outside = np.ones(N, bool)
    outside[70:131] = False
    grid = default_lambda_grid()
    res = lambda_line_search(lambda lam: p0 + lam * bump, p0, c, outside, None, grid)
    # move at index 100 is 1.01 lam >= 0.5: the first grid value is 0.5
    assert res.feasible and res.negative_weight == pytest.approx(0.5)
    # a bound on the shape that only lambda <= 0.3 meets, kept fixed: infeasible, the best
    # slack there, limited by the bound
    res = lambda_line_search(lambda lam: p0 + lam * bump, p0, c, outside, 0.0031, grid,
                             relax=0)
    assert not res.feasible and res.negative_weight == pytest.approx(0.3)
    np.testing.assert_allclose(res.min_slack, 1.01 * 0.3 - 0.5)
    assert res.n_shape_ok == int(np.sum(grid <= 0.3 + 1e-12))
    assert res.limited_by == "bound" and res.bound == res.base_bound == 0.0031
    # clearance before shape: the bound widens as far as lambda 0.5 (shape 0.005) needs
    res = lambda_line_search(lambda lam: p0 + lam * bump, p0, c, outside, 0.0031, grid)
    assert res.feasible and res.negative_weight == pytest.approx(0.5)
    assert res.bound == pytest.approx(0.005) and res.limited_by == "bound"


def test_the_fallback_rule_relaxes_the_bound_only_instead_of_falling_back_to_lambda_zero():
    p0 = _line()
    bump = np.zeros_like(p0)
    bump[80:121, 1] = 1.0
    bump[:, 1] += 0.01             # shape cost outside the window: 0.01 lam
    c = Constraints(2)
    c.add(p0, [100], [[0.0, 1.0]], [0.5])
    outside = np.ones(N, bool)
    outside[70:131] = False
    grid = default_lambda_grid()
    search = functools.partial(lambda_line_search, lambda lam: p0 + lam * bump, p0, c,
                               outside, grid=grid, widening="fallback")
    # only lambda = 0 meets a bound of 0.00005: a fixed bound falls back to it
    fixed = search(0.00005, relax=0)
    assert fixed.negative_weight == 0.0 and not fixed.feasible and fixed.bound == 0.00005
    # doubled once (0.0001), lambda 0.01 is shape-ok and the best slack: chosen, no more
    # doubling (it is not lambda = 0), though still infeasible
    relaxed = search(0.00005)
    assert relaxed.bound == pytest.approx(0.0001)
    assert relaxed.negative_weight == pytest.approx(0.01) and not relaxed.feasible
    assert search(0.00005, relax=5).bound == pytest.approx(0.0001)
    # a choice above lambda = 0 is never relaxed (the fixed result of the test above)
    kept = search(0.0031)
    assert kept.negative_weight == pytest.approx(0.3) and kept.bound == 0.0031


def test_clearance_before_shape_widens_only_as_far_as_the_contacts_need():
    p0 = _line()
    bump = np.zeros_like(p0)
    bump[80:121, 1] = 1.0
    c = Constraints(2)
    c.add(p0, [100], [[0.0, 1.0]], [0.5])
    outside = np.ones(N, bool)
    outside[70:131] = False
    grid = default_lambda_grid()

    def plans(cost):
        return lambda lam: p0 + lam * bump + [0.0, cost(lam)]

    # the shape cost falls again past lambda 1 (a non-monotone family): of the feasible
    # lambdas the one with the least shape is taken, and the bound used is its shape
    wobbly = plans(lambda lam: 0.01 * lam if lam < 1.0 else 0.01 * (2.0 - lam) + 0.002)
    res = lambda_line_search(wobbly, p0, c, outside, 0.001, grid, relax=6)
    assert res.feasible and res.negative_weight == pytest.approx(2.0)
    assert res.bound == pytest.approx(res.shape_to_p0) and res.limited_by == "bound"
    # nothing clears on the grid (the response tops out below the need): the most progress
    # within the widest bound, and the record says the response limited the step
    weak = lambda lam: p0 + 0.1 * lam * bump + [0.0, 0.001 * lam]      # noqa: E731
    res = lambda_line_search(weak, p0, c, outside, 0.001, grid, relax=6)
    assert not res.feasible and res.limited_by == "response"
    assert res.negative_weight == pytest.approx(2.0) and res.bound == pytest.approx(0.002)
    # a fixed bound: more lift lay beyond it, so the bound limited the step
    res = lambda_line_search(weak, p0, c, outside, 0.001, grid, relax=0)
    assert res.negative_weight == pytest.approx(1.0) and res.limited_by == "bound"
    # a widest bound too narrow for the feasible lambdas: the most slack within it
    steep = plans(lambda lam: 0.01 * lam)
    res = lambda_line_search(steep, p0, c, outside, 0.001, grid, relax=1)
    assert not res.feasible and res.limited_by == "bound" and res.bound == pytest.approx(0.002)
    assert res.negative_weight == pytest.approx(0.2)


@settings(max_examples=30)
@given(seed=st.integers(0, 2**16), need=st.floats(0.05, 3.0), bound=st.one_of(
    st.none(), st.floats(1e-4, 0.05)), relax=st.integers(0, 2),
    widening=st.sampled_from(["clearance", "fallback"]))
def test_line_search_stopping_at_the_first_feasible_lambda_chooses_as_the_full_grid(
        seed, need, bound, relax, widening):
    # a non-monotone response to lambda: the plan's lift and its shape cost wobble
    rng = np.random.default_rng(seed)
    p0 = _line()
    bump = np.zeros_like(p0)
    bump[80:121, 1] = 1.0
    wobble = rng.uniform(0.5, 3.0, size=3)

    def generate(lam):
        lift = lam * (wobble[0] + np.sin(wobble[1] * 6.0 * lam))
        return p0 + lift * bump + [0.0, 0.01 * lam * wobble[2]]

    c = Constraints(2)
    c.add(p0, [100], [[0.0, 1.0]], [need])
    outside = np.ones(N, bool)
    outside[70:131] = False
    grid = default_lambda_grid()
    full = lambda_line_search(generate, p0, c, outside, bound, grid, relax, exhaustive=True,
                              widening=widening)
    fast = lambda_line_search(generate, p0, c, outside, bound, grid, relax, widening=widening)
    for name in ("negative_weight", "feasible", "min_slack", "shape_to_p0", "bound",
                 "limited_by"):
        assert getattr(fast, name) == getattr(full, name)
    done = ~np.isnan(fast.slacks)
    np.testing.assert_array_equal(fast.slacks[done], full.slacks[done])
    if fast.feasible and fast.limited_by == "none":    # generated up to the choice only
        assert np.flatnonzero(done)[-1] == np.flatnonzero(grid == fast.negative_weight)[0]
    else:             # a widened bound or no feasible lambda: the whole grid was generated
        assert done.all() and fast.n_shape_ok == full.n_shape_ok


def test_default_lambda_grid_is_the_specs():
    g = default_lambda_grid()
    np.testing.assert_allclose(g[:21], np.arange(21) * 0.01, atol=1e-12)
    np.testing.assert_allclose(g[20:], 0.2 + 0.05 * np.arange(37), atol=1e-12)


def test_demos_spread_of_two_offset_lines():
    a, b = _line(), _line(50) + [0.0, 2.0]
    assert demos_spread([a, b], 100) == pytest.approx(1.0)


# --------------------------------------------------------------------------- the loop on 2-D

def _circle_run(center, radius, pos, **kw):
    model = _model(pos, k=6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return dagger(model, START, GOAL, CircleObstacleExecutor(center, radius, margin=0.1),
                      max_iter=6, positives_for_shape=pos, **kw)


def test_target_loop_clears_a_circle_on_the_plan_with_the_shape_bound():
    from pndmp_experiments.obstacle2d import obstacle_task
    pos = obstacle_task(0, 8, N)
    res = _circle_run((4.0, 0.3), 1.0, pos)
    assert res.success, [(r.min_clearance, r.query_lambda) for r in res.iterations]
    bound = 0.5 * demos_spread(pos, N)
    last = res.iterations[-1]
    # the executed plan met the guard's bound on its change outside the failure windows
    assert last.shape_to_p0 <= bound
    assert all(r.line_search is not None for r in res.iterations[:-1])
    assert len(res.model.negative_samples_) == 1
    assert res.targets is not None and len(res.targets.regions) == 1


def test_target_loop_clears_one_sided_demos_inside_the_arcs():
    pos = _one_sided()
    # the plan bulges to y = 1.7 at mid-span; the obstacle sits on the inside of the arcs
    res = _circle_run((5.0, 1.3), 0.5, pos)
    assert res.success, [(r.min_clearance, r.query_lambda) for r in res.iterations]
    assert res.iterations[-1].shape_to_p0 <= 0.5 * demos_spread(pos, N)


def test_dagger_target_errors():
    from pndmp_experiments.tlfsd import TLFSD
    model = TLFSD(2, n_points=50).fit(_one_sided(3, 50))
    with pytest.raises(TypeError, match=re.escape("negative='target' needs a model whose "
                                                  "partial_fit takes replace_negatives")):
        dagger(model, START, GOAL, CircleObstacleExecutor([5.0, 1.6], 0.6), negative="target")
    with pytest.raises(ValueError, match=re.escape(
            "search_range must be one of 'grid', 'trained', got 'all'.")):
        dagger(None, START, GOAL, None, settings=TargetLoopSettings(search_range="all"))


def test_a_failure_touching_only_in_the_settling_tail_adds_its_executed_path(caplog):
    """Contacts past x = 1 (a plan settling onto its goal into something) are outside every
    target's reach: the loop goes on with the executed path as the negative, and says so."""
    from pndmp_core.dagger import Outcome

    pos = _one_sided()
    model = _model(pos, k=4)

    class TailToucher:
        def execute(self, traj):
            plan, times = traj.position, traj.t
            last = len(plan) - 1
            touch = Contact(index=last, point=np.asarray(plan[last], float),
                            normal=np.array([0.0, 1.0]), depth=0.01)
            return Outcome(False, np.asarray(plan, float), np.asarray(times, float),
                           contacts=[touch], min_clearance=-0.01)

    with caplog.at_level("WARNING", logger="pndmp_core.dagger"):
        res = dagger(model, START, GOAL, TailToucher(), max_iter=3, positives_for_shape=pos)
    assert not res.success and res.n_iter == 3
    assert res.iterations[0].trajectory.end_index < len(res.iterations[0].trajectory.position) - 1
    assert "without contacts within the motion" in caplog.text
