"""The guard's batched plans (issue 17, section 3): ``PNDMP.generate_positions`` and the line
search in blocks give what ``generate`` gives, lambda by lambda.

``generate_positions`` stacks the forcings of several lambdas as the columns of one rollout;
its positions must equal ``generate(...).position`` up to x = 1 within 1e-9 relative (they are
the same recurrence, so in practice to the bit), in 2-D and 3-D, with amplitude scaling and
with the Euler integrator. ``guard_line_search`` on a PNDMP judges the grid in blocks: its
choice, its record and its plan must be those of the one-by-one search.
"""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_core.dagger import Constraints, TargetLoopSettings, guard_line_search
from pndmp_core.dagger._guard import _model_spread, lambda_line_search
from pndmp_core.pndmp import PNDMP

RTOL = 1e-9
_MODELS = {}


def _demos(seed, n_dims, n=120, count=4):
    """Reaches with a bump in the second dimension; the negative: the bump pushed down."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, n)
    u = t / t[-1]
    smooth = 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5
    start, goal = np.zeros(n_dims), np.r_[1.0, 0.5, 0.2][:n_dims]
    out = []
    for _ in range(count):
        p = start + np.outer(smooth, goal - start)
        p[:, 1] += rng.uniform(0.08, 0.12) * np.sin(np.pi * u)
        p[:, 0] += rng.uniform(-0.02, 0.02) * np.sin(2 * np.pi * u)
        out.append((t, p))
    t, p = out[0]
    bump = np.zeros(n_dims)
    bump[1] = 0.04
    return out, [(t, p - np.outer(np.sin(np.pi * u), bump))]


def _model(seed, n_dims, **kw):
    key = (seed, n_dims, tuple(sorted(kw.items())))
    if key not in _MODELS:
        positives, negatives = _demos(seed, n_dims)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _MODELS[key] = PNDMP(4, negative_weight=0.5, n_points=120, n_path_steps=1,
                                 trust_region=None, random_state=seed, **kw).fit(positives,
                                                                                 negatives)
    return _MODELS[key]


def _relative(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


class _OneByOne:
    """A model without ``generate_positions``: the guard asks ``generate`` per lambda."""

    def __init__(self, model):
        self._model = model

    def generate(self, *args, **kwargs):
        return self._model.generate(*args, **kwargs)

    def __getattr__(self, name):
        if name == "generate_positions":
            raise AttributeError(name)
        return getattr(self._model, name)


def _constraints(model, start, goal, depth=0.01, k=3):
    """Contacts under the bump of the lambda = 0 plan, asking it to move up by ``depth``."""
    p0 = model.generate(start, goal, negative_weight=0.0, settle=False).position
    c = Constraints(p0.shape[1])
    index = np.linspace(0.35 * len(p0), 0.55 * len(p0), k).astype(int)
    away = np.zeros((k, p0.shape[1]))
    away[:, 1] = 1.0
    c.add(p0, index, away, np.full(k, depth))
    return c


@pytest.mark.parametrize("n_dims", [2, 3])
@pytest.mark.parametrize("kw", [{}, {"amplitude_scaling": True}, {"integrator": "euler"},
                                {"settle": False}])
def test_batched_positions_are_generates_up_to_x_1(n_dims, kw):
    model = _model(1, n_dims, **kw)
    start, goal = np.r_[0.1, -0.05, 0.02][:n_dims], np.r_[0.9, 0.6, 0.3][:n_dims]
    lams = [0.0, 0.05, 0.35, 0.5, 1.3, 2.0]
    for duration, n_points in ((None, None), (3.0, 77)):
        batch = model.generate_positions(start, goal, lams, duration=duration,
                                         n_points=n_points)
        n = model.n_points if n_points is None else n_points
        assert batch.shape == (len(lams), n, n_dims)
        for lam, positions in zip(lams, batch):
            traj = model.generate(start, goal, duration=duration, n_points=n_points,
                                  negative_weight=lam)
            assert traj.end_index == n - 1
            assert _relative(positions, traj.position[:n]) <= RTOL
        np.testing.assert_array_equal(batch[:, 0], np.tile(start, (len(lams), 1)))


def test_batched_positions_check_their_input():
    model = _model(0, 2)
    assert model.generate_positions([0, 0], [1, 0], []).shape == (0, 120, 2)
    assert model.generate_positions([0, 0], [1, 0], 0.2).shape == (1, 120, 2)
    with pytest.raises(ValueError, match="negative_weight"):
        model.generate_positions([0, 0], [1, 0], [0.1, -0.1])
    with pytest.raises(ValueError, match="start must have shape"):
        model.generate_positions([0, 0, 0], [1, 0], [0.1])
    with pytest.raises(ValueError, match="1-D"):
        model.generate_positions([0, 0], [1, 0], [[0.1]])


def _same_record(a, b):
    assert a.negative_weight == b.negative_weight
    assert (a.feasible, a.n_shape_ok, a.limited_by) == (b.feasible, b.n_shape_ok, b.limited_by)
    for name in ("min_slack", "shape_to_p0", "bound"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=RTOL, abs=1e-15), name
    for name in ("slacks", "shapes"):
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y))
        ok = ~np.isnan(x)
        np.testing.assert_allclose(x[ok], y[ok], rtol=RTOL, atol=1e-15)


@pytest.mark.parametrize("n_dims", [2, 3])
@pytest.mark.parametrize("depth", [0.002, 0.01, 0.04, 1.0])
def test_the_batched_guard_is_the_one_by_one_guard(n_dims, depth):
    """Same choice, record and plan; depth 1.0 is met by no lambda (the whole grid judged)."""
    model = _model(2, n_dims)
    start, goal = np.zeros(n_dims), np.r_[1.0, 0.5, 0.2][:n_dims]
    constraints = _constraints(model, start, goal, depth)
    settings = TargetLoopSettings()
    batched = guard_line_search(model, start, goal, constraints, settings)
    single = guard_line_search(_OneByOne(model), start, goal, constraints, settings)
    _same_record(batched.record, single.record)
    plan = model.generate(start, goal, negative_weight=batched.negative_weight)
    np.testing.assert_array_equal(batched.trajectory.position, plan.position)
    assert _relative(single.trajectory.position, plan.position) <= RTOL


def test_block_size_does_not_change_the_record():
    model = _model(3, 2)
    start, goal = np.zeros(2), np.r_[1.0, 0.5]
    constraints = _constraints(model, start, goal, 0.01)
    p0 = model.generate_positions(start, goal, [0.0])[0]
    outside = constraints.outside(len(p0), 60)
    grid = TargetLoopSettings().grid()

    def many(lams):
        return model.generate_positions(start, goal, lams)

    records = [lambda_line_search(None, p0, constraints, outside, 0.02, grid, generate_many=many,
                                  block=b) for b in (1, 3, 8, 100)]
    records.append(lambda_line_search(lambda lam: many([lam])[0], p0, constraints, outside,
                                      0.02, grid))
    for r in records[1:]:
        _same_record(r, records[0])


def test_the_spread_is_cached_per_model_and_follows_a_refit():
    model = _model(0, 2)
    first = _model_spread(model, 120)
    assert _model_spread(model, 120) is first
    refit = PNDMP(**model.get_params()).fit(*_demos(0, 2))
    positives, _ = _demos(5, 2, count=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        refit.partial_fit(positives=[(t, p * 1.5) for t, p in positives])
    from pndmp_core.dagger import demos_spread

    assert _model_spread(refit, 120) == demos_spread(refit.positive_paths_, 120)
    assert _model_spread(refit, 120) != first


@settings(max_examples=20)
@given(seed=st.integers(0, 2), n_dims=st.sampled_from([2, 3]),
       lams=st.lists(st.floats(0.0, 2.0, allow_nan=False), min_size=1, max_size=9),
       shift=st.floats(-0.2, 0.2), n_points=st.sampled_from([None, 40, 151]),
       depth=st.floats(0.0, 0.05))
def test_property_batched_plans_and_guard_equal_generate(seed, n_dims, lams, shift, n_points,
                                                         depth):
    model = _model(seed, n_dims)
    start = np.full(n_dims, shift)
    goal = np.r_[1.0, 0.5 - shift, 0.2][:n_dims]
    batch = model.generate_positions(start, goal, lams, n_points=n_points)
    n = batch.shape[1]
    for lam, positions in zip(lams, batch):
        traj = model.generate(start, goal, n_points=n_points, negative_weight=lam)
        assert _relative(positions, traj.position[:n]) <= RTOL
    constraints = _constraints(model, start, goal, depth) if n_points is None else None
    if constraints is not None:
        settings = TargetLoopSettings()
        batched = guard_line_search(model, start, goal, constraints, settings)
        single = guard_line_search(_OneByOne(model), start, goal, constraints, settings)
        _same_record(batched.record, single.record)
        plan = model.generate(start, goal, negative_weight=batched.negative_weight)
        assert _relative(batched.trajectory.position, plan.position) <= RTOL
