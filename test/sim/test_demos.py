"""DAgger demos (pndmp_sim_bridge/demos.py) and the ``pndmp demo`` command."""
import json
import os

import numpy as np
import pytest

from pndmp_sim_bridge.demos import grasp_demo


@pytest.fixture(scope="module")
def grasp_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("grasp")
    return grasp_demo(str(out), seed=0, max_iter=6), out


def test_grasp_demo_succeeds_within_six_iterations(grasp_result):
    r, _ = grasp_result
    assert r["success"]
    assert r["transfer"]["success"] and r["transfer"]["n_iter"] <= 6
    assert r["approach"]["success"]
    # Every failed iteration had contacts (it is what built its negative).
    for it in r["transfer"]["iterations"][:-1]:
        assert not it["success"] and it["n_contacts"] > 0
    # The physics replay put the bottle upright in the target cell.
    assert r["physics"]["success"]
    assert r["physics"]["final_cell"] == r["task"]["target_cell"]
    assert r["detection"]["position_error"] <= 2e-3


def test_lambda_zero_baseline_runs_once_and_fails(grasp_result):
    """lambda = 0 ignores negatives: its plan is executed once and reported as repeating."""
    r, _ = grasp_result
    base = r["baseline_lambda0"]
    assert base["n_iter"] == 1 and base["repeats"] and len(base["iterations"]) == 1
    assert not base["success"] and base["status"] == "collision"
    assert r["transfer"]["iterations"][0]["success"] is False   # the plain plan fails too
    # the demo's pair was chosen because its lambda = 0 plan collides
    sel = r["task"]["selection"]
    assert sel["collides"] and sel["checked"][-1]["pair"] == [r["task"]["bottle_cell"],
                                                              r["task"]["target_cell"]]


class _AlwaysHits:
    """An environment in which every rollout touches an obstacle at its middle sample."""

    def __init__(self):
        self.plans = []

    def execute(self, trajectory):
        from pndmp_core.dagger import Contact, Outcome
        p = np.asarray(trajectory.position, float)
        self.plans.append(p.copy())
        k = len(p) // 2
        return Outcome(success=False, executed_path=p, times=np.asarray(trajectory.t),
                       contacts=[Contact(k, p[k], np.array([0.0, 0.0, -1.0]), 0.01)],
                       min_clearance=-0.007)


@pytest.fixture(scope="module")
def reach_model():
    from pndmp_core.pndmp import PNDMP
    from pndmp_sim_bridge import SceneConfig, TaskFrame
    from pndmp_sim_bridge.demos import reach_demonstrations

    def fit(negative_weight):
        demos = reach_demonstrations(6, 0, SceneConfig())
        fdemos = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in demos]
        model = PNDMP(n_components=6, amplitude_scaling=True, covariance_cap=None,
                      settle=False, negative_weight=negative_weight, random_state=0)
        return model.fit(fdemos), fdemos, demos
    return fit


def test_baseline_executes_its_plan_once(reach_model):
    from pndmp_sim_bridge import TaskFrame
    from pndmp_sim_bridge.demos._common import _run_baseline
    model, fdemos, demos = reach_model(0.0)
    start, goal = demos[0][1][0], demos[0][1][-1] + [0.0, 0.05, 0.0]
    frame = TaskFrame(start, goal)
    env = _AlwaysHits()
    res = _run_baseline(model, frame, start, goal, env, fdemos, "lambda=0", None)
    assert len(env.plans) == 1
    assert res["n_iter"] == 1 and res["repeats"] and res["status"] == "collision"
    plan = model.generate(frame.to_task(start), frame.to_task(goal), negative_weight=0.0)
    np.testing.assert_array_equal(env.plans[0], plan.position)
    np.testing.assert_allclose(res["iterations"][0]["path"], frame.to_world(plan.position))


@pytest.mark.parametrize("negative_weight", [0.0, 0.6])
def test_lambda0_plan_does_not_change_when_negatives_are_added(reach_model, negative_weight):
    """Why the baseline may run once: the lambda = 0 plan ignores the negatives."""
    model, _, demos = reach_model(negative_weight)
    start, goal = np.zeros(3), np.array([0.24, 0.0, 0.0])
    before = model.generate(start, goal, negative_weight=0.0)
    neg = before.position.copy()
    neg[60:140, 2] -= 0.02
    model.partial_fit(negatives=[(before.t, neg)])
    after = model.generate(start, goal, negative_weight=0.0)
    np.testing.assert_array_equal(after.position, before.position)
    if negative_weight > 0:      # while the trained lambda's plan does move
        assert np.abs(model.generate(start, goal).position - before.position).max() > 1e-3


def test_grasp_demo_writes_its_outputs(grasp_result):
    r, out = grasp_result
    for name in ("grasp.json", "grasp_detection.png", "grasp_trajectories.png"):
        assert os.path.getsize(os.path.join(out, name)) > 0
    with open(os.path.join(out, "grasp.json")) as fh:
        saved = json.load(fh)
    assert saved["transfer"]["n_iter"] == r["transfer"]["n_iter"]


def test_cli_refuses_to_overwrite(tmp_path, capsys):
    from pndmp_cli import main
    (tmp_path / "grasp.json").write_text("{}")
    assert main(["demo", "grasp", "--out", str(tmp_path)]) == 1
    assert "output exists" in capsys.readouterr().err
