"""Tests of the obstacle (DAgger) experiment at a tiny size."""
import statistics
import warnings

import numpy as np
import pytest

from pndmp_core.dagger import dagger
from pndmp_experiments.obstacle2d import CASES, obstacle_task, run_obstacle2d
from pndmp_experiments.obstacle_suite import obstacle2d_cases
from pndmp_experiments.obstacles import TARGET_MODEL_SETTINGS

SEEDS = (0, 1, 2)
"""Demonstration / mixture seeds of the target-loop test (declared before measuring)."""

SHAPE_BOUND = 1.5
"""obstacle2d's shape bound on the RMSE to the nearest positive (``run_obstacle2d``)."""


def test_obstacle_task_passes_on_both_sides():
    demos = obstacle_task(seed=0, n_positives=6)
    sides = [np.sign(p[len(p) // 2, 1]) for _, p in demos]
    assert sides.count(1.0) == sides.count(-1.0) == 3
    for t, p in demos:
        np.testing.assert_allclose(p[0], [0, 0], atol=1e-12)
        np.testing.assert_allclose(p[-1], [10, 0], atol=1e-12)


@pytest.fixture(scope="module")
def target_runs():
    """The target loop (dagger's default mode) on obstacle2d's 4 circles for each seed."""
    runs = []
    for seed in SEEDS:
        for case in obstacle2d_cases(seed):
            model = case.make_model(case.negative_weight, **TARGET_MODEL_SETTINGS)
            executor = case.make_executor()
            plain = executor.execute(model.generate(case.start, case.goal, negative_weight=0.0))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = dagger(model, case.start, case.goal, executor, max_iter=8,
                             shape_bound=SHAPE_BOUND, positives_for_shape=case.positives)
            runs.append((seed, case.name, plain, res))
    return runs


def test_target_loop_clears_obstacle2d_where_the_plain_plan_does_not(target_runs):
    # The promise (docs/decisions/dagger.md, README "obstacles benchmark"): on obstacles the
    # lambda = 0 plan runs into, the target loop ends collision-free within the shape bound,
    # in a few rollouts. Not the last bit of a loop: a count over 3 seeds x 4 cases with room.
    # Measured (Haswell / Sandybridge / Nehalem / Katmai OpenBLAS kernels, 1 and 2 threads,
    # numpy 2.4.6, scipy 1.17.1): the lambda = 0 plan collides in 12 of 12 (clearance -0.61
    # to -1.10); the loop clears 12 of 12, each in 2 rollouts, final clearance 0.156 to 0.234
    # beyond the margin, shape RMSE 0.26 to 0.54 (the chosen lambda itself differs between
    # kernels on 2 cases: 0.75 or 1.15, 0.75 or 1.1, all clear).
    n = len(SEEDS) * len(CASES)
    assert len(target_runs) == n
    for seed, name, plain, res in target_runs:
        assert not plain.success and plain.min_clearance < 0, (seed, name)   # the plan hits
        assert res.targets is not None, (seed, name)       # the default is the target loop
        assert not res.iterations[0].success, (seed, name)   # so does its first rollout
    cleared = [res for _, _, _, res in target_runs if res.success]
    assert len(cleared) >= 9, [(s, c, r.status, r.iterations[-1].min_clearance)
                               for s, c, _, r in target_runs]
    for res in cleared:
        last = res.iterations[-1]
        assert res.status == "success"
        assert last.min_clearance >= 0 and last.shape_rmse <= SHAPE_BOUND
    assert statistics.median(res.n_iter for res in cleared) <= 4


def test_obstacle2d_run_reports_every_variant_case_and_iteration(tmp_path):
    # The experiment's report at its default cases (2 rollouts per case: the structure, not
    # the informative loop's outcome, which hinges on where stalled signed fits stop and
    # differs between BLAS kernels; docs/decisions.md, "Tests on another CPU or BLAS").
    result = run_obstacle2d(tmp_path, seed=0, variants=("informative", "executed"),
                            max_iter=2, sensitivity=None, plot=False)
    assert (tmp_path / "obstacle2d.json").exists()
    informative = result["variants"]["informative"]["cases"]
    executed = result["variants"]["executed"]["cases"]
    assert len(informative) == len(executed) == len(CASES)
    for case in informative + executed:
        first = case["iterations"][0]
        assert not first["success"] and first["min_clearance"] < 0   # the plan hits it
        assert first["first_contact"] is not None
        assert ([it["iteration"] for it in case["iterations"]]
                == list(range(1, case["n_iter"] + 1)))
        assert case["success"] == (case["status"] == "success")
        if case["success"]:
            assert case["min_clearance"] >= 0 and case["shape_rmse"] <= result["shape_bound"]
    assert result["headline"] == "informative"
    assert [row[0] for row in result["table"]["rows"]] == ["informative", "executed"]
    assert set(result["own_output_negative"]) == {"1", "3", "6"}
