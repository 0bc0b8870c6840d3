"""PNDMP's parameter table (validation at fit), get/set_params, and the E-step's log-sum-exp."""
import inspect
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal
from scipy.special import logsumexp

from pndmp_core import PNDMP
from pndmp_core.validation import Interval, Options, validate_parameters
from pndmp_core.mixture._base import _normalise


def _demos(n_demos=3, n_points=40):
    x = np.linspace(0.0, 1.0, n_points)
    return [np.column_stack([np.sin(np.pi * x) * a + x, x ** 2]) for a in (0.9, 1.0, 1.1)]


def test_the_table_covers_every_constructor_parameter():
    names = [p for p in inspect.signature(PNDMP.__init__).parameters if p != "self"]
    assert list(PNDMP._parameter_constraints) == names
    assert set(PNDMP().get_params()) == set(names)


# one bad value per parameter: (name, value, exception)
BAD = [
    ("n_components", 0, ValueError), ("n_components", 2.0, TypeError),
    ("negative_weight", 1.0, ValueError), ("negative_weight", "0.5", TypeError),
    ("n_points", 2, ValueError), ("n_points", 50.5, TypeError),
    ("stiffness", 0.0, ValueError), ("stiffness", None, TypeError),
    ("damping", -1.0, ValueError), ("damping", "critical", TypeError),
    ("s_end", 1.0, ValueError), ("s_end", float("nan"), ValueError),
    ("amplitude_scaling", 1, TypeError),
    ("scaling_threshold", -0.1, ValueError), ("scaling_threshold", "x", TypeError),
    ("differentiator", "spline", ValueError), ("differentiator", 3, TypeError),
    ("force_target", "f", ValueError),
    ("mass_floor", 0.0, ValueError), ("mass_floor", 1.5, ValueError),
    ("covariance_cap", 1.0, ValueError), ("covariance_cap", "off", TypeError),
    ("negative_covariance", "positive", ValueError),
    ("trust_region", 0.0, ValueError), ("trust_region", float("inf"), ValueError),
    ("negative_weighting", "prior", ValueError),
    ("gradient_fallback", "yes", TypeError),
    ("reg", -1e-6, ValueError), ("reg", [1e-6], TypeError),
    ("tol", -1.0, ValueError),
    ("max_iter", 0, ValueError), ("max_iter", 10.0, TypeError),
    ("init", "given", ValueError), ("init", "random", ValueError),
    ("n_path_steps", 0, ValueError),
    ("path_tol", 0.0, ValueError),
    ("path_top", 1.0, ValueError), ("path_top", -0.1, ValueError),
    ("max_negative_weight", -1.0, ValueError),
    ("integrator", "rk4", ValueError),
    ("settle", 0.0, ValueError), ("settle", "yes", TypeError),
    ("random_state", -1, ValueError), ("random_state", "seed", TypeError),
    ("random_state", 1.5, TypeError),
]


def test_every_parameter_has_a_bad_value_case():
    assert {name for name, _, _ in BAD} == set(PNDMP._parameter_constraints)


@pytest.mark.parametrize("name, value, exc", BAD)
def test_a_bad_parameter_raises_at_fit_naming_it(name, value, exc):
    model = PNDMP(**dict(dict(n_components=2), **{name: value}))  # __init__ does not check
    with pytest.raises(exc, match=rf"^{name} must be .*, got {re.escape(repr(value))}"):
        model.fit(_demos())
    assert not hasattr(model, "path_")


@pytest.mark.parametrize("kwargs", [
    dict(damping=None, scaling_threshold=None, path_top=None, covariance_cap=None,
         trust_region=None, random_state=None),
    dict(settle=0.01, random_state=np.random.default_rng(0), mass_floor=1.0,
         negative_weight=0.0, init="kmeans", negative_covariance="positive_scatter"),
    dict(settle=False, random_state=np.int64(3), n_components=np.int64(2), reg=0.0,
         negative_weighting="density", integrator="euler", force_target="raw"),
])
def test_edge_values_are_accepted(kwargs):
    kwargs = dict(dict(n_components=2), **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = PNDMP(**kwargs).fit(_demos())
    assert model.generate([0.0, 0.0], [1.0, 1.0]).position.shape[1] == 2


def test_validate_parameters_messages():
    table = {"a": [Interval(float, 0, 1, closed="left"), None], "b": [Options(("x", "y"))]}
    with pytest.raises(ValueError, match=re.escape("a must be in [0, 1) or None, got 1.5.")):
        validate_parameters({"a": 1.5}, table)
    with pytest.raises(TypeError, match=re.escape("b must be one of 'x', 'y', got 1 (int).")):
        validate_parameters({"b": 1}, table)
    with pytest.raises(ValueError, match="c has no constraint"):
        validate_parameters({"c": 1}, table)
    validate_parameters({"a": None, "b": "y"}, table)


# ---------------------------------------------------------------- get_params / set_params

def test_get_set_params_round_trip_gives_the_same_model():
    source = PNDMP(n_components=3, negative_weight=0.3, stiffness=80.0, init="pnkmeans",
                   negative_covariance="positive_scatter", trust_region=None, settle=False,
                   random_state=5)
    params = source.get_params()
    target = PNDMP().set_params(**params)
    assert target.get_params() == params
    negative = _demos()[0] + 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = source.fit(_demos(), [negative]).generate([0.0, 0.0], [1.0, 1.0])
        b = target.fit(_demos(), [negative]).generate([0.0, 0.0], [1.0, 1.0])
    assert_array_equal(a.position, b.position)


def test_set_params_rejects_unknown_names_and_sets_nothing():
    model = PNDMP(n_components=3)
    with pytest.raises(ValueError, match="'n_component' is not a parameter of PNDMP"):
        model.set_params(negative_weight=0.4, n_component=4)
    assert model.n_components == 3 and model.negative_weight == 0.0
    assert model.set_params(n_components=4) is model and model.n_components == 4


def test_get_params_drops_a_generator_random_state():
    assert PNDMP(random_state=np.random.default_rng(0)).get_params()["random_state"] is None


# ---------------------------------------------------------------- log-sum-exp of the E-step

def test_all_minus_infinity_rows_give_minus_infinity_and_uniform_responsibilities():
    weighted = np.array([[-np.inf] * 3, [0.0, 1.0, -np.inf], [-1000.0, -1001.0, -1002.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")                    # no RuntimeWarning either
        log_p, log_resp = _normalise(weighted)
    assert log_p[0] == -np.inf
    assert_allclose(np.exp(log_resp[0]), [1 / 3] * 3)
    assert_allclose(log_p[1:], logsumexp(weighted[1:], axis=1), rtol=1e-14)
    assert not np.any(np.isnan(log_resp))


@settings(derandomize=True, max_examples=50, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 6), st.integers(1, 5)),
              elements=st.one_of(st.floats(-1e5, 1e3), st.just(-np.inf))))
def test_log_sum_exp_matches_scipy(weighted):
    log_p, log_resp = _normalise(weighted)
    with np.errstate(divide="ignore"):
        ref = logsumexp(weighted, axis=1)
    assert_allclose(log_p, ref, rtol=1e-12, atol=1e-12)
    finite = np.isfinite(ref)
    # (the subtraction rounds at the scale of the largest entry: up to 1e5 eps)
    assert_allclose(np.exp(log_resp[finite]).sum(axis=1), 1.0, rtol=1e-10)
    assert not np.any(np.isnan(log_resp))


def test_partial_fit_validates_parameters_set_after_fit():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = PNDMP(n_components=2, settle=False).fit(_demos())
    model.set_params(trust_region=-1.0)
    with pytest.raises(ValueError, match=re.escape("trust_region must be in (0, inf) or None, "
                                                   "got -1.0.")):
        model.partial_fit(negatives=[_demos()[0] + 0.1])
