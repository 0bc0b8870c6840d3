"""2-D boxes: the executor's contacts as a simulator gives them, the scenarios' placement, and
the target loop on a box whose contacts do not say which side to pass on (issue 17, 1)."""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_core.dagger import TargetLoopSettings, dagger
from pndmp_experiments._common import shape_of
from pndmp_experiments.executors import BoxObstacleExecutor
from pndmp_experiments.obstacle2d import GOAL, START
from pndmp_experiments.obstacle_suite import (BOX_FRACTIONS, BOX_WIDTHS, build_case,
                                              case_specs, place_box)


class Plan:
    def __init__(self, position):
        self.position = np.asarray(position, float)
        self.t = np.linspace(0.0, 2.0, len(position))


def _brute_distance(p, lo, hi, n=801):
    """Distance from ``p`` to the boundary of the box (dense samples of its four sides)."""
    u = np.linspace(0.0, 1.0, n)
    sides = [np.column_stack([lo[0] + u * (hi[0] - lo[0]), np.full(n, y)])
             for y in (lo[1], hi[1])]
    sides += [np.column_stack([np.full(n, x), lo[1] + u * (hi[1] - lo[1])])
              for x in (lo[0], hi[0])]
    return np.min(np.linalg.norm(np.vstack(sides) - p, axis=1))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_signed_distance_is_the_distance_to_the_boundary_signed_inside(seed):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-2, 0, 2)
    hi = lo + rng.uniform(0.2, 3.0, 2)
    p = rng.uniform(lo - 1.5, hi + 1.5, (20, 2))
    ex = BoxObstacleExecutor(lo, hi)
    sdf, grad = ex.signed_distance(p)
    inside = np.all((p > lo) & (p < hi), axis=1)
    for k in range(len(p)):
        ref = _brute_distance(p[k], lo, hi)
        assert abs(abs(sdf[k, 0]) - ref) < 1e-2 * (1 + ref)
        assert (sdf[k, 0] < 0) == inside[k]
        np.testing.assert_allclose(np.linalg.norm(grad[k, 0]), 1.0)
        # one step against the gradient lowers the distance by the step (a unit gradient)
        step = 1e-4
        moved = ex.signed_distance(p[k:k + 1] - step * grad[k, 0])[0][0, 0]
        assert moved == pytest.approx(sdf[k, 0] - step, abs=2e-6)


def test_contacts_are_the_nearest_faces_as_a_penetration_solver_gives_them():
    ex = BoxObstacleExecutor([4.5, -6.0], [5.5, 1.0], margin=0.1)
    x = np.linspace(3.0, 7.0, 401)
    under_top = np.column_stack([x, np.full_like(x, 0.95)])      # 5 cm below the top face
    out = ex.execute(Plan(under_top))
    assert not out.success and out.min_clearance == pytest.approx(-0.15)
    inside = [c for c in out.contacts if 4.55 < c.point[0] < 5.45]
    # under the top face, deeper than the margin: the normal points down into the box
    assert inside and all(np.allclose(c.normal, [0.0, -1.0]) for c in inside)
    assert all(c.depth == pytest.approx(0.15) for c in inside)
    # outside the side faces, within the margin: the normal turns round the corner
    corner = [c for c in out.contacts if c.point[0] < 4.5]
    assert corner and all(c.normal[0] > 0 and c.normal[1] <= 0 for c in corner)
    deep = np.column_stack([x, np.full_like(x, -2.0)])           # through the box, 3 deep
    out = ex.execute(Plan(deep))
    inside = [c for c in out.contacts if 4.5 < c.point[0] < 5.5]
    # 3 below the top, at most 0.5 from a side: every normal is a side face's, along the path,
    # and the depth is capped by the half width (plus the margin)
    assert all(abs(c.normal[0]) == 1.0 and c.normal[1] == 0.0 for c in inside)
    assert max(c.depth for c in out.contacts) == pytest.approx(0.6, abs=0.011)
    assert ex.execute(Plan(np.column_stack([x, np.full_like(x, 1.2)]))).success


def test_box_executor_errors():
    with pytest.raises(ValueError, match="highs must exceed lows"):
        BoxObstacleExecutor([0.0, 0.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="points must have 2 columns, got 3"):
        BoxObstacleExecutor([0.0, 0.0], [1.0, 1.0]).signed_distance(np.zeros((4, 3)))


@pytest.mark.parametrize("side", ["inside", "outside"])
def test_a_box_reaches_past_the_plan_by_the_declared_depth(side):
    x = np.linspace(0.0, 10.0, 200)
    plan = np.column_stack([x, 2.0 * np.sin(np.pi * x / 10.0)])
    depth = 0.7
    lo, hi = place_box(plan, 5.0, 2.0, depth, side)
    ex = BoxObstacleExecutor(lo, hi, margin=0.1)
    away = 1.0 if side == "inside" else -1.0
    # the plan must move across by the depth (a little more at the corners) to clear the face
    assert not ex.execute(Plan(plan + [0.0, away * (depth - 0.01)])).success
    assert ex.execute(Plan(plan + [0.0, away * (depth + 0.01)])).success
    assert hi[0] - lo[0] == pytest.approx(2.0)
    assert (lo[1] < -50) if side == "inside" else (hi[1] > 50)     # no way round the far end


def test_box_scenarios_hold_every_width_and_depth_of_three_seeds():
    for side in ("inside", "outside"):
        specs = case_specs(f"box2d-{side}", 0)
        assert len(specs) == 3 * len(BOX_WIDTHS) * len(BOX_FRACTIONS)
        assert {s[1] for s in specs} == {0, 1, 2}
        assert len(case_specs(f"box2d-{side}", 0, quick=True)) == 2
    assert BOX_FRACTIONS == (0.05, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0)
    case = build_case(("box2d-outside", 0, (0.1, 3.0)), n_components_2d=4)
    plan = shape_of(case.make_model(0.0).generate(START, GOAL))
    out = case.make_executor().execute(Plan(plan))
    assert not out.success and case.meta["plan_clearance"] == pytest.approx(out.min_clearance)
    assert case.meta["depth"] == pytest.approx(3.0 * case.meta["spread"])
    # deeper than half the width: the penetration solver's depth is capped there
    assert -out.min_clearance < case.meta["depth"]


def _box_run(spec, **settings):
    case = build_case(spec)
    model = case.make_model(case.negative_weight)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return dagger(model, case.start, case.goal, case.make_executor(), max_iter=8,
                      positives_for_shape=case.positives,
                      settings=TargetLoopSettings(**settings))


def test_a_box_whose_contacts_do_not_say_the_side_is_passed_by_trying_both():
    """A narrow box hanging into the arcs 1.5 spreads deep: every contact of the plan is a side
    face's (along the motion), whose across parts (the path's curvature) point the wrong way.
    The loop's region is blind: it tries one side, then the other twice as far, until the
    contacts say which or the plan clears (measured: cleared at the 3rd rollout, 1 reversal,
    the region still blind)."""
    spec = ("box2d-outside", 0, (0.1, 1.5))
    res = _box_run(spec)
    region = res.targets.regions[0]
    assert res.success and res.n_iter <= 6, [r.min_clearance for r in res.iterations]
    assert region.flips >= 1 and region.sweep > 0
    assert region.direction[1] > 0.9            # into the box: up, so the plan went under it
    # the rule of before (every contact says the side): pushed up into the box, never clear
    before = _box_run(spec, side_across=0.0)
    assert not before.success and before.targets.regions[0].direction[1] < -0.9


def test_the_benchmark_notes_the_targets_by_depth():
    from pndmp_experiments.obstacles import depth_notes

    def rec(scenario, f, cleared, n_iter, shape=0.1):
        return dict(method="PNDMP target", scenario=scenario, cleared=cleared, n_iter=n_iter,
                    shape=shape, meta=dict(depth_fraction=f), deformation_ratio_to_detour=2.0)

    records = [rec("box2d-inside", 0.5, True, 2), rec("box2d-inside", 0.5, True, 6),
               rec("box2d-inside", 3.0, False, 8), rec("graded2d-outside", 1.5, True, 3),
               dict(rec("box2d-inside", 0.5, False, 8), method="oracle")]
    notes = depth_notes(records)
    assert notes[0] == ("PNDMP target, box2d-inside by depth (cleared; within 4 iterations): "
                        "0.5: 2/2 (1 in <= 4), 3: 0/1 (0 in <= 4)")
    assert notes[2].startswith("PNDMP target, circles and boxes up to 1.5 spreads: 3/3 "
                               "cleared, 2/3 (67 %) within 4 iterations")
    assert notes[3].startswith("PNDMP target, circles and boxes 2 and 3 spreads: 0/1 cleared")
    assert depth_notes([r for r in records if r["method"] == "oracle"]) == []
