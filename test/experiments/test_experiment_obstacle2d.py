"""Tests of the obstacle (DAgger) experiment at a tiny size."""
import numpy as np

from pndmp_core.experiments.obstacle2d import CASES, obstacle_task, run_obstacle2d


def test_obstacle_task_passes_on_both_sides():
    demos = obstacle_task(seed=0, n_positives=6)
    sides = [np.sign(p[len(p) // 2, 1]) for _, p in demos]
    assert sides.count(1.0) == sides.count(-1.0) == 3
    for t, p in demos:
        np.testing.assert_allclose(p[0], [0, 0], atol=1e-12)
        np.testing.assert_allclose(p[-1], [10, 0], atol=1e-12)


def test_obstacle_centred_case_ends_collision_free(tmp_path):
    result = run_obstacle2d(tmp_path, seed=0, cases=CASES[:1],
                            variants=("informative", "executed"), sensitivity=None,
                            plot=False)
    assert (tmp_path / "obstacle2d.json").exists()
    inf = result["variants"]["informative"]["cases"][0]
    # the informative negatives lead to a collision-free rollout within the shape bound
    assert inf["success"] and inf["status"] == "success"
    assert inf["min_clearance"] >= 0 and inf["shape_rmse"] <= result["shape_bound"]
    first = inf["iterations"][0]
    assert not first["success"] and first["min_clearance"] < 0  # lambda = 0 path hits it
    assert first["first_contact"] is not None
    assert [it["iteration"] for it in inf["iterations"]] == list(range(1, inf["n_iter"] + 1))
    # spec 7: negatives equal to the executed path do not clear it
    exe = result["variants"]["executed"]["cases"][0]
    assert not exe["success"]
    assert result["headline"] == "informative"
    assert result["table"]["rows"][0][0] == "informative"
