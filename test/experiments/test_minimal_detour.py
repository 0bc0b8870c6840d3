"""Tests of the minimal detour (``pndmp_experiments.minimal_detour``), the benchmark's lower bound.

Closed-form cases: a straight 2-D plan over 2 s (minimum-jerk timing) from (0, 0) to (10, 0),
and a circle or a box that it penetrates; the margin 0.1 of the benchmark's 2-D executor.
"""
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pndmp_experiments.executors import CircleObstacleExecutor
from pndmp_experiments.minimal_detour import (ObstacleClearance, bspline_basis, box_distance,
                                              box_escape_faces, circle_distance,
                                              clamped_knots, detour_weight, minimal_detour)

MARGIN = 0.1
N = 200
TIMES = np.linspace(0.0, 2.0, N)
_U = TIMES / 2.0
_S = _U ** 3 * (10.0 - 15.0 * _U + 6.0 * _U ** 2)
P0 = np.column_stack([10.0 * _S, np.zeros(N)])
POSITIVES = [(TIMES, np.column_stack([10.0 * _S, h * np.sin(np.pi * _S)]))
             for h in (1.8, 2.0, 2.2)]
CIRCLE = dict(kind="circle", center=[5.0, -0.5], radius=1.0)     # the plan 0.6 deep in it
BOX = dict(kind="box", lo=[4.0, -2.0], hi=[6.0, 0.4])            # crossed, 0.5 under its top
TOL = 1e-9


def _solve(shape, p0=P0, **kw):
    clearance = ObstacleClearance(shape, plan=p0)
    return minimal_detour(p0, TIMES, clearance, MARGIN, POSITIVES, **kw)


def _objective(offset, weight):
    acc = np.gradient(np.gradient(offset, TIMES, axis=0), TIMES, axis=0)
    return float(np.mean(np.sum(offset ** 2, axis=1)) + weight * np.mean(np.sum(acc ** 2,
                                                                                axis=1)))


_FINE = np.linspace(0.0, 1.0, 17)


def _clearance(shape, path):
    """Smallest clearance beyond the margin of a path's segments (17 points each)."""
    fine = path[:-1, None] + _FINE[None, :, None] * (path[1:] - path[:-1])[:, None]
    return float(ObstacleClearance(shape)(fine.reshape(-1, path.shape[1]))[0].min()) - MARGIN


# --------------------------------------------------------------------------- basis

def test_the_basis_is_a_clamped_partition_of_unity():
    s = np.linspace(0.0, 1.0, 301)
    for k in (5, 20, 32):
        b = bspline_basis(s, k)
        assert b.shape == (301, k)
        np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=1e-12)
        assert b.min() >= -1e-15
        np.testing.assert_allclose(b[0], np.eye(k)[0], atol=1e-15)
        np.testing.assert_allclose(b[-1], np.eye(k)[-1], atol=1e-15)
        # the slope at each end involves only the two outer control points
        d1 = bspline_basis(s, k, derivative=1)
        assert np.all(d1[0, 2:] == 0) and np.all(d1[-1, :-2] == 0)
        # derivatives are those of the values (central differences: O(h) at the knots)
        d2 = bspline_basis(s, k, derivative=2)
        h = s[1] - s[0]
        fd = (b[2:] - 2 * b[1:-1] + b[:-2]) / h ** 2
        # exact for a cubic, where the stencil does not straddle a knot
        away = np.min(np.abs(s[1:-1, None] - clamped_knots(k)[None]), axis=1) > 1.01 * h
        np.testing.assert_allclose(fd[away], d2[1:-1][away], atol=1e-6 * np.max(np.abs(d2)))


def test_the_detour_keeps_start_goal_and_timing_exactly():
    res = _solve(CIRCLE)
    assert res.status == "converged" and res.cleared
    assert res.path.shape == P0.shape                       # the same samples, same times
    assert np.all(res.offset[0] == 0) and np.all(res.offset[-1] == 0)
    np.testing.assert_array_equal(res.path[0], P0[0])
    np.testing.assert_array_equal(res.path[-1], P0[-1])
    assert np.all(res.control_points[[0, 1, -2, -1]] == 0)
    velocity = bspline_basis([0.0, 1.0], res.n_control, derivative=1) @ res.control_points
    assert np.all(velocity == 0)
    np.testing.assert_allclose(res.offset, bspline_basis(TIMES / 2.0, res.n_control)
                               @ res.control_points, atol=1e-12)


# --------------------------------------------------------------------------- distances

coords = st.floats(-5.0, 5.0, allow_nan=False)
sizes = st.floats(0.05, 4.0, allow_nan=False)


def _fd_gradient(f, p, h=1e-6):
    g = np.zeros_like(p)
    for k in range(p.size):
        e = np.zeros_like(p)
        e[k] = h
        g[k] = (f(p + e) - f(p - e)) / (2 * h)
    return g


@settings(max_examples=60)
@given(st.lists(coords, min_size=3, max_size=3), sizes,
       st.lists(coords, min_size=3, max_size=3), st.integers(2, 3))
def test_circle_distance_and_gradient(center, radius, point, dim):
    c, p = np.array(center[:dim]), np.array(point[:dim])
    assume(np.linalg.norm(p - c) > 1e-3)
    d, g = circle_distance(p[None], c, radius)
    assert d[0] == pytest.approx(np.linalg.norm(p - c) - radius, abs=1e-12)
    assert np.linalg.norm(g[0]) == pytest.approx(1.0, abs=1e-12)
    fd = _fd_gradient(lambda q: circle_distance(q[None], c, radius)[0][0], p)
    np.testing.assert_allclose(g[0], fd, atol=1e-6)


def _box_brute(p, lo, hi):
    """Distance to a box by its definition: to the clamped point outside, to a face inside."""
    clamped = np.clip(p, lo, hi)
    if np.any(clamped != p):
        return float(np.linalg.norm(p - clamped))
    return -float(min(np.min(p - lo), np.min(hi - p)))


@settings(max_examples=100)
@given(st.lists(coords, min_size=3, max_size=3), st.lists(sizes, min_size=3, max_size=3),
       st.lists(st.floats(-1.6, 1.6, allow_nan=False), min_size=3, max_size=3),
       st.integers(2, 3))
def test_box_distance_and_gradient(corner, size, where, dim):
    """Random boxes and points around them (``where`` in units of the box's half size)."""
    lo = np.array(corner[:dim])
    hi = lo + np.array(size[:dim])
    p = 0.5 * (lo + hi) + np.array(where[:dim]) * 0.5 * (hi - lo)
    d, g = box_distance(p[None], lo, hi)
    assert d[0] == pytest.approx(_box_brute(p, lo, hi), abs=1e-12)
    assert np.linalg.norm(g[0]) == pytest.approx(1.0, abs=1e-12)
    # away from the non-smooth sets (the surface's edges; inside: the diagonals, the middle)
    rel = p - 0.5 * (lo + hi)
    q = np.sort(np.abs(rel) - 0.5 * (hi - lo))
    if d[0] < 0:
        assume(q[-1] - q[-2] > 1e-3 and d[0] < -1e-3 and np.min(np.abs(rel)) > 1e-3)
    else:
        assume(d[0] > 1e-3)
    fd = _fd_gradient(lambda x: box_distance(x[None], lo, hi)[0][0], p, h=1e-7)
    np.testing.assert_allclose(g[0], fd, atol=1e-5)


def test_box_distance_on_edges_corners_and_allowed_faces():
    lo, hi = np.array([0.0, 0.0]), np.array([2.0, 1.0])
    # outside a corner: from the corner, continuous; on an edge and a corner: a face normal
    d, g = box_distance(np.array([[3.0, 2.0], [2.0, 0.5], [2.0, 1.0], [1.0, 1.0]]), lo, hi)
    np.testing.assert_allclose(d, [np.sqrt(2.0), 0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(g, [[1 / np.sqrt(2), 1 / np.sqrt(2)], [1, 0], [1, 0], [0, 1]],
                               atol=1e-15)
    # inside, near the right side: nearest face the side; with only the top allowed, the top
    p = np.array([[1.9, 0.3]])
    d, g = box_distance(p, lo, hi)
    assert d[0] == pytest.approx(-0.1) and np.allclose(g, [[1, 0]])
    d, g = box_distance(p, lo, hi, faces=[(1, 1)])
    assert d[0] == pytest.approx(-0.7) and np.allclose(g, [[0, 1]])
    # outside, the faces do not matter
    assert box_distance([[3.0, 0.5]], lo, hi, faces=[(1, 1)])[0][0] == pytest.approx(1.0)


def test_escape_faces_follow_how_the_plan_meets_the_box():
    x = np.linspace(0.0, 10.0, 101)
    straight = np.column_stack([x, np.zeros_like(x)])
    # crossed from the left face to the right one: round the cheaper top (0.4 against 2)
    assert box_escape_faces([4.0, -2.0], [6.0, 0.4], straight) == [(1, 1)]
    assert box_escape_faces([4.0, -0.4], [6.0, 2.0], straight) == [(1, -1)]
    # a dip in and out through the top
    arc = np.column_stack([x, 1.0 - np.sin(np.pi * x / 10.0)])
    assert box_escape_faces([3.0, -1.0], [7.0, 0.5], arc) == [(1, 1)]
    # a corner: in by the left face, out by the top
    assert box_escape_faces([4.0, -1.0], [6.0, 0.5], np.column_stack([x, x / 10.0])) == \
        [(0, -1), (1, 1)]
    # not inside at all, or starting inside: every face
    assert box_escape_faces([4.0, 1.0], [6.0, 2.0], straight) is None
    assert box_escape_faces([-1.0, -1.0], [1.0, 1.0], straight) is None


# --------------------------------------------------------------------------- the minimum

def _best_bump(shape, weight):
    """The best feasible detour of a family of smooth bumps (in and out of the spline space).

    Each bump ``a * phi(t)`` sideways, ``phi`` a Gaussian of the control points around the
    obstacle (several widths and centres) or a raised cosine of the same width in time;
    ``a`` bisected to the smallest that clears. Returns (objective, deformation).
    """
    k = 32
    basis = bspline_basis(TIMES / 2.0, k)
    t_mid = float(np.interp(5.0, P0[:, 0], TIMES))
    best = (np.inf, np.inf)
    direction = np.array([0.0, 1.0])
    for width in (0.05, 0.08, 0.12, 0.2):
        for shift in (-0.04, 0.0, 0.04):
            centre = t_mid + shift
            knots = np.linspace(0.0, 2.0, k)
            prof_spline = basis @ np.exp(-0.5 * ((knots - centre) / width) ** 2)
            tt = np.clip((TIMES - centre) / (3 * width), -1.0, 1.0)
            prof_cos = 0.5 * (1 + np.cos(np.pi * tt))
            for prof in (prof_spline, prof_cos):
                prof = prof - prof[0] * (1 - TIMES / 2.0) - prof[-1] * TIMES / 2.0
                lo_a, hi_a = 0.0, 5.0
                if _clearance(shape, P0 + hi_a * np.outer(prof, direction)) < 0:
                    continue
                for _ in range(32):
                    a = 0.5 * (lo_a + hi_a)
                    if _clearance(shape, P0 + a * np.outer(prof, direction)) >= 0:
                        hi_a = a
                    else:
                        lo_a = a
                off = hi_a * np.outer(prof, direction)
                obj = _objective(off, weight)
                dev = float(np.sqrt(np.mean(np.sum(off ** 2, axis=1))))
                best = (min(best[0], obj), min(best[1], dev))
    return best


@pytest.mark.parametrize("shape", [CIRCLE, BOX], ids=["circle", "box"])
def test_the_detour_clears_by_the_margin_and_beats_every_bump(shape):
    res = _solve(shape)
    assert res.status == "converged" and res.cleared
    # clear by the margin, and no more than it needs (a minimiser touches the margin)
    seen = _clearance(shape, res.path)
    assert 0.0 <= seen < 2e-3
    assert 0.0 <= res.clearance < 2e-3
    if shape["kind"] == "circle":       # the executor's exact segment check agrees
        ex = CircleObstacleExecutor(shape["center"], shape["radius"], margin=MARGIN)
        assert ex.clearance(res.path)[0].min() >= 0.0
    bump_objective, bump_deformation = _best_bump(shape, res.weight)
    assert np.isfinite(bump_objective)
    # a minimiser of J = mean |d|^2 + w mean |d''|^2: no bump does better (its J by central
    # differences, the solver's by the spline's own second derivative: within 1 %)
    assert res.objective <= bump_objective * (1 + 1e-3)
    assert res.deformation <= np.sqrt(bump_objective)
    # its RMSE may exceed a sharper bump's (the acceleration term is 22 % of J on the circle,
    # 11 % on the box): measured 1.011 and 0.871 times the best bump's RMSE
    assert res.deformation <= 1.05 * bump_deformation
    # the deformation is of the penetration's size (0.6 or 0.5 deep, over a fifth of the path)
    assert 0.05 < res.deformation < 0.6


def test_a_plan_already_clear_is_not_moved():
    clear = dict(kind="circle", center=[5.0, -1.5], radius=1.0)
    res = _solve(clear)
    assert res.status == "already_clear" and res.cleared and res.n_iter == 0
    assert np.all(res.offset == 0) and res.deformation == 0.0
    assert res.clearance == pytest.approx(0.4, abs=1e-9)


def test_a_warm_start_from_the_answer_stays_there():
    res = _solve(CIRCLE)
    again = _solve(CIRCLE, initial=res.control_points)
    assert again.cleared and again.objective <= res.objective * (1 + 1e-9)
    assert np.max(np.abs(again.path - res.path)) < 1e-4
    # waypoints only, from the segments' answer: the corners' segments may cut, J only falls
    box = _solve(BOX)
    samples = _solve(BOX, segments=False, initial=box.control_points)
    assert samples.objective <= box.objective * (1 + 1e-9)
    assert ObstacleClearance(BOX)(samples.path)[0].min() - MARGIN >= 0.0


def test_two_solves_are_equal():
    a, b = _solve(CIRCLE), _solve(CIRCLE)
    assert np.max(np.abs(a.path - b.path)) <= 1e-13
    assert (a.n_iter, a.status, a.objective) == (b.n_iter, b.status, b.objective)


def test_the_black_box_mode_finds_the_analytic_minimum():
    """A per-sample clearance without gradient (finite differences), as the 3-D executor's."""
    shape = dict(CIRCLE)
    calls = []

    def black_box(path):
        calls.append(1)
        return circle_distance(path, shape["center"], shape["radius"])[0]

    analytic = minimal_detour(P0, TIMES, ObstacleClearance(shape), MARGIN, POSITIVES,
                              segments=False)                # the samples, as the black box
    fd = minimal_detour(P0, TIMES, black_box, MARGIN, POSITIVES, gradient="fd",
                        trust_region=0.2, xtol=1e-6)
    assert fd.cleared and fd.status == "converged"
    assert fd.n_evaluations == len(calls)
    assert fd.deformation == pytest.approx(analytic.deformation, rel=1e-3)
    np.testing.assert_allclose(fd.path, analytic.path, atol=2e-3)


def test_confirm_raises_the_target_by_the_checkers_deficit():
    """A checker that wants 0.05 more than the solver sees: one more round clears it."""
    shape = CIRCLE
    checks = []

    def confirm(path):
        checks.append(1)
        return _clearance(shape, path) + MARGIN - 0.05

    res = _solve(shape, confirm=confirm)
    assert res.cleared and res.n_confirm == 1 and len(checks) == 2
    assert res.confirmed_clearance >= 0.0 and res.clearance >= 0.05 - 1e-9


def test_the_weight_scales_with_the_positives_time_and_not_their_size():
    w = detour_weight(POSITIVES)
    assert w > 0
    slow = [(2.0 * t, p) for t, p in POSITIVES]            # twice as slow: accelerations / 4
    big = [(t, 3.0 * p) for t, p in POSITIVES]              # three times as big: no change
    assert detour_weight(slow) == pytest.approx(16.0 * w, rel=1e-9)
    assert detour_weight(big) == pytest.approx(w, rel=1e-9)
    assert detour_weight(POSITIVES, factor=2e-3) == pytest.approx(2.0 * w, rel=1e-12)


def test_an_obstacle_over_the_start_is_infeasible_and_bad_inputs_are_refused():
    res = _solve(dict(kind="circle", center=[0.0, 0.0], radius=0.5), max_iter=20)
    assert not res.cleared and res.status in ("infeasible", "stalled", "max_iter")
    with pytest.raises(ValueError, match="n_control"):
        _solve(CIRCLE, n_control=4)
    with pytest.raises(ValueError, match="gradient"):
        minimal_detour(P0, TIMES, None, MARGIN, POSITIVES, gradient="exact")
    with pytest.raises(ValueError, match="positives"):
        minimal_detour(P0, TIMES, ObstacleClearance(CIRCLE), MARGIN)
    with pytest.raises(ValueError, match="kind"):
        ObstacleClearance(dict(kind="cone"))
    with pytest.raises(ValueError, match="hi must exceed lo"):
        box_distance([[0.0, 0.0]], [1.0, 0.0], [0.0, 1.0])


# --------------------------------------------------------------------------- the benchmark

def test_the_benchmark_measures_every_deformation_against_it(tmp_path):
    from pndmp_experiments.obstacles import DETOUR, _table, run_obstacles

    result = run_obstacles(tmp_path, quick=True, scenarios=("obstacle2d",), methods=(DETOUR,),
                           n_components_2d=4, plot=False)
    (detour,) = result["records"]
    assert detour["cleared"] and detour["status"] == "success" and detour["n_iter"] == 1
    assert 0.0 <= detour["final_clearance"] < 1e-3          # the margin, and no more
    assert detour["deformation_ratio_to_detour"] == 1.0
    assert detour["deformation"] > 0.1 and detour["sqp_iterations"] >= 1
    assert any(n.startswith(f"{DETOUR}, obstacle2d: 1/1 confirmed clear") for n in
               result["notes"])
    # another method's row: its ratio over its cleared cases only
    other = [dict(detour, method="x", deformation=2 * detour["deformation"],
                  deformation_ratio_to_detour=2.0),
             dict(detour, method="x", cleared=False, deformation=0.0,
                  deformation_ratio_to_detour=0.0)]
    table = _table(result["records"] + other, ["obstacle2d"], [DETOUR, "x"])
    rows = [dict(zip(table["columns"], r)) for r in table["rows"]]
    assert [r["deformation / minimal detour (median, cleared)"] for r in rows] == [1.0, 2.0]
    assert [r["deformation / minimal detour (worst, cleared)"] for r in rows] == [1.0, 2.0]
    assert rows[1]["cleared"] == "1/2"
