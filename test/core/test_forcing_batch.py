"""The forcing of several lambdas in one go (issue 17, section 3: the first guarded plan after
a new model).

``LambdaPath.at_many``, ``gmr_condition_stack`` / ``GMRConditionerStack.predict`` and
``PNDMP._forcing_many`` compute for L lambdas (mixtures) at once what ``LambdaPath.at``,
``gmr_condition`` / ``GMRConditioner.predict`` and ``PNDMP._forcing`` compute for one; each
lambda's result must be the one-lambda result to the bit (``np.array_equal``; the issue allows
1e-12 relative), inside the trained path, on its grid points and beyond its top
(extrapolation), in 1-D to 3-D, with both force targets, amplitude scaling, the covariance or
the mean only, and more queries than one block. The batch fills the model's forcing cache, so
``generate`` after ``generate_positions`` is ``generate`` of a fresh model, bit for bit.
"""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_core.dagger import TargetLoopSettings, search_grid
from pndmp_core.extrapolation import LambdaPath
from pndmp_core.gmr import gmr_condition, gmr_condition_stack
from pndmp_core.pndmp import PNDMP

_MODELS = {}


def _demos(seed, n_dims, n=100, count=4):
    """Reaches with a bump in the last dimension; the negative: the bump pushed down."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, n)
    u = t / t[-1]
    smooth = 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5
    goal = np.r_[1.0, 0.5, 0.2][:n_dims]
    out = []
    for _ in range(count):
        p = np.outer(smooth, goal)
        p[:, -1] += rng.uniform(0.08, 0.12) * np.sin(np.pi * u)
        p[:, 0] += rng.uniform(-0.02, 0.02) * np.sin(2 * np.pi * u)
        out.append((t, p))
    t, p = out[0]
    bump = np.zeros(n_dims)
    bump[-1] = 0.04
    return out, [(t, p - np.outer(np.sin(np.pi * u), bump))]


def _model(seed, n_dims, n_components, **kw):
    """A fitted model (cached); a fresh copy of it with empty caches: ``_fresh``."""
    key = (seed, n_dims, n_components, tuple(sorted(kw.items())))
    if key not in _MODELS:
        positives, negatives = _demos(seed, n_dims)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _MODELS[key] = PNDMP(n_components, negative_weight=0.5, n_points=100,
                                 random_state=seed, **kw).fit(positives, negatives)
    return _MODELS[key]


def _fresh(model):
    return PNDMP.from_dict(model.to_dict())


def _equal(a, b):
    return a.shape == b.shape and np.array_equal(a, b)


def _random_stack(rng, n_mix, n_components, n_in, n_out, zero_weight=False):
    F = n_in + n_out
    A = rng.normal(size=(n_mix, n_components, F, F))
    covariances = A @ A.transpose(0, 1, 3, 2) + 0.05 * np.eye(F)
    means = rng.normal(size=(n_mix, n_components, F))
    weights = rng.random((n_mix, n_components)) + 0.01
    if zero_weight and n_components > 1:
        weights[:, 0] = 0.0
    return weights, means, covariances


# ---------------------------------------------------------------------------- GMR
@settings(max_examples=40)
@given(seed=st.integers(0, 2 ** 16), n_mix=st.integers(1, 12), n_components=st.integers(1, 12),
       n_in=st.integers(1, 3), n_out=st.integers(1, 4),
       n=st.sampled_from([2, 3, 17, 200, 483]), zero_weight=st.booleans(),
       far=st.booleans())
def test_property_stacked_gmr_is_each_mixtures_gmr(seed, n_mix, n_components, n_in, n_out, n,
                                                   zero_weight, far):
    rng = np.random.default_rng(seed)
    weights, means, covariances = _random_stack(rng, n_mix, n_components, n_in, n_out,
                                                zero_weight)
    # far queries: responsibilities that underflow (the log-sum-exp's empty columns)
    X = rng.normal(size=(n, n_in)) * (40.0 if far else 1.0)
    ins, outs = list(range(n_in)), list(range(n_in, n_in + n_out))
    stack = gmr_condition_stack(weights, means, covariances, ins, outs)
    mean, cov = stack.predict(X)
    mean_only = stack.predict(X, return_covariance=False)
    assert mean.shape == (n_mix, n, n_out) and cov.shape == (n_mix, n, n_out, n_out)
    for m in range(n_mix):
        one = gmr_condition(weights[m], means[m], covariances[m], ins, outs)
        for name in ("log_weights", "means_in", "means_out", "prec_chol_in", "coef",
                     "cond_cov", "log_norm_in"):
            assert _equal(getattr(stack, name)[m], getattr(one, name)), name
        m1, c1 = one.predict(X)
        assert _equal(mean[m], m1) and _equal(cov[m], c1) and _equal(mean_only[m], m1)
        row_mean, row_cov = stack.rows(m, m + 1).predict(X)
        assert _equal(row_mean[0], m1) and _equal(row_cov[0], c1)


def test_stacked_gmr_past_one_block_of_queries_and_mixtures():
    """More queries than one block (2048) and more mixtures than one block of mixtures."""
    rng = np.random.default_rng(3)
    weights, means, covariances = _random_stack(rng, 5, 6, 1, 3)
    X = rng.uniform(0.0, 1.0, size=(4100, 1))
    mean, cov = gmr_condition_stack(weights, means, covariances, [0]).predict(X)
    for m in range(5):
        m1, c1 = gmr_condition(weights[m], means[m], covariances[m], [0]).predict(X)
        assert _equal(mean[m], m1) and _equal(cov[m], c1)
    X = X[:300]
    weights, means, covariances = _random_stack(rng, 23, 4, 1, 3)     # 3 blocks of 6
    mean, cov = gmr_condition_stack(weights, means, covariances, [0]).predict(X)
    for m in range(23):
        m1, c1 = gmr_condition(weights[m], means[m], covariances[m], [0]).predict(X)
        assert _equal(mean[m], m1) and _equal(cov[m], c1)


def test_stacked_gmr_checks_its_input():
    rng = np.random.default_rng(0)
    weights, means, covariances = _random_stack(rng, 2, 3, 1, 2)
    with pytest.raises(ValueError, match="weights must have shape"):
        gmr_condition_stack(weights[:, :2], means, covariances, [0])
    with pytest.raises(ValueError, match="covariances must have shape"):
        gmr_condition_stack(weights, means, covariances[:, :, :2], [0])
    bad = weights.copy()
    bad[1] = 0.0
    with pytest.raises(ValueError, match="positive sum"):
        gmr_condition_stack(bad, means, covariances, [0])
    with pytest.raises(ValueError, match="disjoint"):
        gmr_condition_stack(weights, means, covariances, [0], [0, 1])
    nan = means.copy()
    nan[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        gmr_condition_stack(weights, nan, covariances, [0])
    singular = covariances.copy()
    singular[1, 2, 0, :] = singular[1, 2, :, 0] = 0.0
    with pytest.raises(ValueError, match="positive definite"):
        gmr_condition_stack(weights, means, singular, [0])


# ---------------------------------------------------------------------------- lambda path
def _lambdas(model, draw_inside, draw_beyond):
    path = model.path_
    top, limit = path.trained_max, path.max_negative_weight
    return np.r_[path.negative_weights, draw_inside * top,
                 top + draw_beyond * (limit - top), limit]


@settings(max_examples=20)
@given(seed=st.integers(0, 2), n_dims=st.integers(1, 3), n_components=st.integers(1, 6),
       steps=st.integers(1, 3),
       inside=st.lists(st.floats(0.0, 1.0), min_size=0, max_size=6),
       beyond=st.lists(st.floats(0.0, 1.0), min_size=0, max_size=4))
def test_property_lambda_path_at_many_is_at(seed, n_dims, n_components, steps, inside, beyond):
    model = _model(seed, n_dims, n_components, n_path_steps=steps)
    path = model.path_
    lams = _lambdas(model, np.asarray(inside), np.asarray(beyond))
    weights, means, covariances = path.at_many(lams)
    for lam, w, m, c in zip(lams, weights, means, covariances):
        p = path.at(float(lam))
        assert _equal(w, p.weights) and _equal(m, p.means) and _equal(c, p.covariances)
    weights, means, covariances = path.standardised_at_many(lams)
    for lam, w, m, c in zip(lams, weights, means, covariances):
        p = path.standardised_at(float(lam))
        assert _equal(w, p.weights) and _equal(m, p.means) and _equal(c, p.covariances)


def test_lambda_path_at_many_on_a_one_point_path_and_bad_lambdas():
    model = _model(0, 2, 3)
    path = model.path_
    one = LambdaPath(path.negative_weights[:1], path.params[:1], path.center, path.scale)
    weights, means, covariances = one.at_many([0.0, 0.3, 5.0])
    for w, m, c in zip(weights, means, covariances):
        p = one.at(0.0)
        assert _equal(w, p.weights) and _equal(m, p.means) and _equal(c, p.covariances)
    assert path.at_many([])[0].shape == (0, 3)
    with pytest.raises(ValueError, match="extrapolation limit"):
        path.at_many([0.1, path.max_negative_weight + 0.1])
    with pytest.raises(ValueError, match=r"must be in \[0"):
        path.at_many([0.1, -0.1])
    with pytest.raises(ValueError, match="finite"):
        path.at_many([np.nan])
    with pytest.raises(ValueError, match="1-D"):
        path.at_many([[0.1]])


# ---------------------------------------------------------------------------- the model
@settings(max_examples=20)
@given(seed=st.integers(0, 2), n_dims=st.integers(1, 3), n_components=st.integers(2, 6),
       kw=st.sampled_from([{}, {"force_target": "raw"}, {"amplitude_scaling": True},
                           {"n_path_steps": 2}]),
       inside=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8),
       beyond=st.lists(st.floats(0.0, 1.0), min_size=0, max_size=4),
       timing=st.sampled_from([(None, None), (1.3, 57), (3.0, 2100)]),
       covariance=st.booleans())
def test_property_forcing_of_many_lambdas_is_each_lambdas(seed, n_dims, n_components, kw,
                                                          inside, beyond, timing, covariance):
    model = _model(seed, n_dims, n_components, **kw)
    lams = [float(v) for v in _lambdas(model, np.asarray(inside), np.asarray(beyond))]
    T = model.duration_ if timing[0] is None else timing[0]
    n = model.n_points if timing[1] is None else timing[1]
    batch, single = _fresh(model), _fresh(model)
    got = batch._forcing_many(lams, T, n, covariance=covariance)
    for lam, entry in zip(lams, got):
        t, applied, force_cov = single._forcing(lam, T, n)
        assert _equal(entry[0], t) and _equal(entry[1], applied)
        assert not entry[1].flags.writeable
        if covariance:
            assert _equal(entry[2], force_cov)
        else:
            assert entry[2] is None
        # what generate uses afterwards: the cached entry, completed if need be
        completed = batch._forcing(lam, T, n)
        assert completed[1] is entry[1]
        assert all(_equal(a, b) for a, b in zip(completed, (t, applied, force_cov)))
        assert not completed[2].flags.writeable


@pytest.mark.parametrize("n_dims", [2, 3])
def test_generate_after_generate_positions_is_a_fresh_models_generate(n_dims):
    """The batch fills the cache that generate reads: its plans do not change by a bit."""
    model = _model(1, n_dims, 4)
    start, goal = np.zeros(n_dims), np.r_[1.0, 0.5, 0.2][:n_dims] + 0.1
    grid = [float(v) for v in search_grid(model, TargetLoopSettings())]
    warm, cold = _fresh(model), _fresh(model)
    positions = warm.generate_positions(start, goal, grid)
    assert len(warm._forcings) == len(grid)
    for lam, p in zip(grid[::7], positions[::7]):
        a = warm.generate(start, goal, negative_weight=lam)
        b = cold.generate(start, goal, negative_weight=lam)
        for name in ("t", "position", "velocity", "acceleration", "force_covariance"):
            assert _equal(getattr(a, name), getattr(b, name)), name
        assert _equal(p, b.position[:len(p)])
    again = warm.generate_positions(start, goal, grid)        # from the cache, all of it
    assert _equal(again, positions)


def test_a_model_with_orientation_plans_the_same_after_a_batch():
    """Orientation has its own forcing (positives only, no lambda): not batched, unchanged."""
    from test_pndmp_orientation import PARAMS, reach

    positives, negative = reach()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = PNDMP(**PARAMS).fit(positives, [negative])
    start, goal = positives[0][1][0], positives[0][1][-1]
    warm, cold = _fresh(model), _fresh(model)
    warm.generate_positions(start, goal, [0.0, 0.1, 0.3, 0.9])
    for lam in (0.1, 0.9):
        a = warm.generate(start, goal, negative_weight=lam)
        b = cold.generate(start, goal, negative_weight=lam)
        for name in ("position", "force_covariance", "orientation", "angular_velocity"):
            assert _equal(getattr(a, name), getattr(b, name)), name
    o = model.orientation_
    stack = gmr_condition_stack(o.weights_[None], o.means_[None], o.covariances_[None], [0],
                                [1, 2, 3])
    s = np.linspace(1.0, 0.01, 150)[:, None]
    assert _equal(stack.predict(s, return_covariance=False)[0],
                  o._conditioner.predict(s, return_covariance=False))
