"""DAgger demos (pndmp_sim_bridge/demos.py) and the ``pndmp demo`` command."""
import json
import os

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


def test_lambda_zero_alone_does_not(grasp_result):
    """The same loop with lambda = 0: negatives are ignored, the plan never changes."""
    r, _ = grasp_result
    base = r["baseline_lambda0"]
    assert not base["success"] and base["status"] == "max_iter"
    assert r["transfer"]["iterations"][0]["success"] is False   # the plain plan fails too
    clear = {round(it["min_clearance"], 12) for it in base["iterations"]}
    assert len(clear) == 1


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
