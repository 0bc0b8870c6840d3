"""``pndmp demo``: the summary table, and the obstacle demo run through the command line."""
import io
import json
import logging
import math

import pytest

from pndmp_cli import demo


def _phase(status, clearances):
    return {"status": status, "n_iter": len(clearances),
            "iterations": [{"min_clearance": c} for c in clearances]}


def _grasp_result():
    return {
        "success": True,
        "detection": {"found": True, "position_error": 0.0012, "yaw": math.radians(30.0),
                      "time": 0.0042},
        "task": {"bottle_cell": 4, "target_cell": 2},
        "approach": _phase("success", [0.0071]),
        "transfer": _phase("success", [-0.0123, -0.004, 0.0031]),
        "baseline_lambda0": _phase("max_iter", [-0.0123] * 6),
        "physics": {"success": True, "final_cell": 2, "placement_error": 0.0065},
        "timings": {"total": 11.66},
    }


def _table(text):
    """``{label: value}`` of the summary's rows, and the column where every value starts."""
    lines = text.splitlines()
    assert lines[0].startswith("== pndmp demo ") and lines[-1].startswith("results: ")
    rows = [line for line in lines[1:-1] if "  " in line]
    starts = {len(line) - len(line.split("  ")[-1].lstrip()) for line in rows}
    return {line[:min(starts)].rstrip(): line[min(starts):] for line in rows}, starts


def test_grasp_summary_values_share_one_column_past_the_longest_label():
    stream = io.StringIO()
    demo._summary("grasp", _grasp_result(), "out/x", stream=stream)
    table, starts = _table(stream.getvalue())
    longest = max(len(label) for label in table)
    assert longest == len("transfer (lambda=0): final min clearance (mm)")
    assert starts == {longest + 2}                 # one value column, two spaces past labels
    assert table["detection error (mm)"] == "1.20"
    assert table["yaw (deg)"] == "30.0"
    assert table["detector time (ms)"] == "4.20"
    assert table["transfer"] == "cell 4 -> cell 2"
    assert table["transfer (PNDMP): status"] == "success after 3 iteration(s)"
    assert table["transfer (PNDMP): final min clearance (mm)"] == "3.10"
    assert table["transfer (lambda=0): status"] == "max_iter after 6 iteration(s)"
    assert table["transfer (lambda=0): final min clearance (mm)"] == "-12.30"
    assert table["physics replay"] == "bottle placed"
    assert table["placement error (mm)"] == "6.50"
    assert table["wall time (s)"] == "11.66"
    assert stream.getvalue().splitlines()[-1] == "results: out/x"


def test_grasp_summary_without_detection_or_phases():
    r = _grasp_result()
    r["detection"] = {"found": False}
    for key in ("approach", "transfer", "baseline_lambda0", "physics", "timings"):
        del r[key]
    stream = io.StringIO()
    demo._summary("grasp", r, "o", stream=stream)
    table, starts = _table(stream.getvalue())
    assert table == {"bottle found": "False", "transfer": "cell 4 -> cell 2"}
    assert starts == {len("bottle found") + 2}


def test_phase_without_a_clearance_prints_not_available():
    rows = dict(demo._phase_rows("reach (PNDMP)", _phase("failed_shape", [None])))
    assert rows["reach (PNDMP): final min clearance (mm)"] == "n/a"
    assert demo._phase_rows("reach", None) == []


def test_letters_summary_prints_scalars_then_one_row_per_lambda():
    result = {"letter": "B", "seed": 3, "fit_seconds": 1.5, "rows": [
        {"negative_weight": 0.0, "distance_to_negatives": 0.1234, "rmse_to_nearest_positive":
         0.5, "goal_error": 0.00012},
        {"negative_weight": 0.5, "distance_to_negatives": 2.0, "rmse_to_nearest_positive":
         0.75, "goal_error": 0.0}]}
    stream = io.StringIO()
    demo._summary("letters", result, "o", stream=stream)
    lines = stream.getvalue().splitlines()
    assert lines[1:4] == ["letter       B", "seed         3", "fit_seconds  1.5"]
    assert lines[4].split() == ["negative", "weight", "dist.", "to", "negatives", "RMSE", "to",
                                "nearest", "positive", "goal", "error"]
    assert lines[5].split() == ["0.00", "0.123", "0.500", "0.0001"]
    assert lines[6].split() == ["0.50", "2.000", "0.750", "0.0000"]
    assert len(lines[5]) == len(lines[6]) == len(lines[4])    # right-aligned columns


def test_demo_obstacle_through_the_command_line(tmp_path, capfd, caplog):
    """One DAgger iteration per phase (a small size): the plain plan collides, so the demo
    ends with max_iter and exit code 1; each iteration is printed once, and nothing else
    (no PyBullet output, no DAgger log line) reaches stdout or stderr."""
    from pndmp_cli import main

    caplog.set_level(logging.INFO)
    code = main(["demo", "obstacle", "--max-iter", "1", "--out", str(tmp_path)])
    out, err = capfd.readouterr()
    assert code == 1
    saved = json.loads((tmp_path / "obstacle.json").read_text())
    assert (tmp_path / "obstacle_trajectories.png").stat().st_size > 0
    assert saved["status"] == "max_iter"
    assert saved["baseline_lambda0"]["status"] == "collision"      # executed once: it repeats
    assert len(saved["iterations"]) == len(saved["baseline_lambda0"]["iterations"]) == 1
    # stderr: one progress line per iteration of each phase, and the baseline says it repeats
    lines = err.splitlines()
    assert len(lines) == 3, err
    assert lines[0].startswith("[obstacle] iteration 1: collision")
    assert lines[1].startswith("[obstacle, lambda=0] iteration 1: collision")
    assert lines[2].startswith("[obstacle, lambda=0] the plan repeats at every iteration")
    assert not [r for r in caplog.records
                if r.name == "pndmp_core.dagger" and r.levelno == logging.INFO]
    # stdout: the summary table only, its clearance the saved one
    table, _ = _table(out)
    clearance = saved["iterations"][-1]["min_clearance"]
    assert table["reach (PNDMP): final min clearance (mm)"] == f"{1e3 * clearance:.2f}"
    assert table["reach (lambda=0): status"] == \
        "collision, executed once (the plan repeats at every iteration)"
    assert "argv[0]" not in out + err and "build time" not in out + err


def test_demo_refuses_max_iter_below_one(tmp_path, run_cli):
    code, _, err = run_cli("demo", "obstacle", "--max-iter", "0", "--out", tmp_path)
    assert code == 1
    assert err.strip() == "pndmp: error: --max-iter must be >= 1: 0"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("verbose, expected", [(False, logging.WARNING), (True, 0)])
def test_dagger_log_is_quiet_only_during_a_demo(verbose, expected):
    logger = logging.getLogger("pndmp_core.dagger")
    before = logger.level
    with demo._one_line_per_iteration(verbose):
        assert logger.level == (expected or before)
    assert logger.level == before


def test_demo_ros_without_rclpy_says_how_to_get_it(run_cli, tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "rclpy" else real(name, *a))
    code, out, err = run_cli("demo", "ros", "--out", tmp_path / "ros")
    assert code != 0
    assert "pndmp demo ros needs rclpy: install the ros extra" in err
