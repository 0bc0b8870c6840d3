"""``pndmp experiment grasp-grid`` and the grasp demo's pair selection (PyBullet)."""
import json

import numpy as np
import pytest

from pndmp_experiments.grasp_grid import ALL_PAIRS, parse_pairs, run_grasp_grid
from pndmp_sim_bridge import GraspScene, SceneConfig, SimBridgeCore
from pndmp_sim_bridge._playback import carried_offset, solve_path_ik
from pndmp_sim_bridge._scene import FINGER_OPEN, REST_POSE
from pndmp_sim_bridge.demos._common import SAFETY_MARGIN, _with_finish
from pndmp_sim_bridge.demos.grasp import grasp_task, select_grasp_task, selection_candidates

#: a pair and its reverse. Seed 1, because its 2 -> 6 lambda = 0 plan collides (a scan of
#: every pair at seeds 0-4, before this test was written; seed 0 has no colliding pair), so
#: that the flag check sees both verdicts.
SEED = 1
PAIRS = [(2, 6), (6, 2)]


def independent_min_clearance(task, plan_world, seed=0):
    """Smallest distance, over the transfer as executed (plan + finishing segment), between the
    robot or the carried bottle and the box or the table, from PyBullet's closest points alone.

    The scene is set up as a rollout starts (rest pose, bottle in place, hand at the plan's
    first point, fingers closed on the bottle); the bottle then moves rigidly with the hand.
    Robot links 0 and the base rest on the table and the carried bottle starts on it: those
    pairs are left out, as the executor does.
    """
    cfg = SceneConfig()
    scene = GraspScene(seed, bottle_xy=task["bottle_xy"], bottle_yaw=task["bottle_yaw"])
    try:
        c = scene.client
        bridge = SimBridgeCore(scene, yaw=task["grasp_yaw"])
        place = np.array([*cfg.cell_center(task["target_cell"]), plan_world[-1][2]])
        plan = np.asarray(plan_world, float)
        _, full = _with_finish(np.arange(len(plan)) * 0.02, plan,
                               [place[0], place[1], cfg.grasp_height + 0.005])
        scene.reset_robot(REST_POSE, FINGER_OPEN)
        scene.set_bottle([*task["bottle_xy"], 0.0], task["bottle_yaw"])
        bridge.move_to(full[0])
        bridge.set_fingers(cfg.bottle_radius + 0.001)
        offset = carried_offset(scene)
        orn = np.tile(bridge.orientation(), (len(full), 1))
        joints, _ = solve_path_ik(scene, full, orn)
        best = np.inf
        for q in joints:
            for j, qj in enumerate(q):
                c.resetJointState(scene.robot, j, qj)
            g_pos, g_orn = scene.grasp_pose()
            c.resetBasePositionAndOrientation(
                scene.bottle, *c.multiplyTransforms(tuple(g_pos), tuple(g_orn), *offset))
            c.performCollisionDetection()
            points = list(c.getClosestPoints(scene.robot, scene.box, 0.05))
            points += list(c.getClosestPoints(scene.bottle, scene.box, 0.05))
            points += [p for p in c.getClosestPoints(scene.robot, scene.table, 0.05)
                       if p[3] >= 1]
            for p in points:
                best = min(best, p[8])
        return best
    finally:
        scene.close()


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid")
    return run_grasp_grid(out, seed=SEED, pairs=PAIRS, max_iter=2, physics=False,
                          n_jobs=2), out


def test_result_structure_and_outcomes(grid):
    res, _ = grid
    assert [tuple(r["pair"]) for r in res["pairs"]] == PAIRS
    n_col = 0
    for r in res["pairs"]:
        a, b = r["pair"]
        assert res["matrix"][a][b] == r["outcome"]
        l0, d = r["lambda0"], r["dagger"]
        n_col += l0["collides"]
        assert l0["collides"] == (l0["min_clearance"] < SAFETY_MARGIN)
        assert l0["collides"] == (l0["n_contacts"] > 0)
        assert 1 <= d["n_iter"] <= 2 and len(d["iterations"]) == d["n_iter"]
        assert d["success"] == d["iterations"][-1]["success"]
        assert all(not it["success"] for it in d["iterations"][:-1])
        if d["first_plan_offset"] == 0.0:       # the same plan: the same verdict
            assert d["iterations"][0]["success"] == (not l0["collides"])
        expected = ("dagger_failed" if not d["success"]
                    else "cleared" if l0["collides"] else "clear")
        assert r["outcome"] == expected
        assert r["approach"] is None and r["physics"] is None
    ran = {tuple(r["pair"]) for r in res["pairs"]}
    for a in range(9):
        for b in range(9):
            if (a, b) not in ran:
                assert res["matrix"][a][b] is None
    assert n_col >= 1                       # 2 -> 6 (see SEED)
    assert res["rates"]["lambda0_collision"] == n_col / len(PAIRS)
    assert res["rates"]["dagger_success"] == np.mean([r["dagger"]["success"]
                                                      for r in res["pairs"]])
    assert res["rates"]["physics_success"] is None


def test_symmetric_pairs_are_distinct_tasks(grid):
    """(a, b) and (b, a) each start in their own bottle cell and end in their own target."""
    res, _ = grid
    cfg = SceneConfig()
    scene = GraspScene(SEED, with_bottle=False)
    try:
        for r in res["pairs"]:
            a, b = r["pair"]
            assert (r["task"]["bottle_cell"], r["task"]["target_cell"]) == (a, b)
            for key in ("lambda0", "dagger"):
                path = np.asarray(r[key]["path"])
                assert scene.cell_of(path[0]) == a
                assert np.linalg.norm(path[-1][:2] - cfg.cell_center(b)) < 0.02
    finally:
        scene.close()
    fwd, back = res["pairs"]
    assert not np.allclose(fwd["task"]["bottle_xy"], back["task"]["bottle_xy"])


def test_lambda0_flags_agree_with_an_independent_kinematic_check(grid):
    res, _ = grid
    for r in res["pairs"]:
        d = independent_min_clearance(r["task"], r["lambda0"]["path"], seed=SEED)
        assert (d < SAFETY_MARGIN) == r["lambda0"]["collides"], r["pair"]
        assert d == pytest.approx(r["lambda0"]["min_clearance"], abs=1e-6)


def test_json_round_trips_and_figure(grid):
    res, out = grid
    assert json.loads((out / "grasp-grid.json").read_text()) == res
    assert res["figures"] == ["grasp_grid.png"]
    assert (out / "grasp_grid.png").stat().st_size > 0


def test_parse_pairs():
    assert parse_pairs("0-8, 8-0") == [(0, 8), (8, 0)]
    assert parse_pairs("all") == list(ALL_PAIRS) and len(ALL_PAIRS) == 72
    for bad in ("0-0", "9-1", "0-8,0-8", "x", "1-2-3"):
        with pytest.raises(ValueError, match="pairs must"):
            parse_pairs(bad)


def test_selection_candidates_are_the_stated_ones():
    cand = selection_candidates(3)
    assert [c[0] for c in cand] == list(range(3, 13))
    for s, a, b in cand:
        assert a in (0, 2, 6, 8) and b == 8 - a
    assert selection_candidates(0)[0] == (0, 8, 0)      # the demo's task before the rule
    assert len({(a, b) for _, a, b in selection_candidates(0, 40)}) == 4   # every corner drawn


def test_grasp_demo_selects_a_pair_whose_lambda0_plan_collides():
    task, models = select_grasp_task(seed=0)
    sel = task["selection"]
    checked = [(c["seed"], *c["pair"]) for c in sel["checked"]]
    # the rule: the checked candidates are a prefix of the order, and only the last collides
    assert checked == selection_candidates(0)[:len(checked)]
    assert [c["collides"] for c in sel["checked"]] == [False] * (len(checked) - 1) + [True]
    assert (task["seed"], task["bottle_cell"], task["target_cell"]) == checked[-1]
    # independently: the chosen pair's lambda = 0 plan comes within the margin of the box
    from pndmp_sim_bridge.demos.grasp import lambda0_transfer
    again = grasp_task(task["bottle_cell"], task["target_cell"], task["seed"])
    rec = lambda0_transfer(again, models, seed=task["seed"])
    d = independent_min_clearance(again, rec["iterations"][0]["path"], seed=task["seed"])
    assert d < SAFETY_MARGIN
    assert d == pytest.approx(sel["min_clearance"], abs=1e-6)
