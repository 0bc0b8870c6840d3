"""Tests of the TLFSD-vs-PNDMP baseline experiment at a tiny size."""
from pndmp_experiments.baseline import run_baseline
from pndmp_experiments.obstacle2d import CASES


def test_baseline_tiny_table(tmp_path, letters_folder):
    result = run_baseline(tmp_path, seed=0, cases=CASES[:1], letters=("T",), max_iter=3,
                          plot=False)
    rows = result["table"]["rows"]
    assert [(r[0], r[1]) for r in rows] == [
        ("obstacle2d", "PNDMP"), ("obstacle2d", "TLFSD"), ("letters", "PNDMP"),
        ("letters", "TLFSD")]
    records = result["records"]
    assert len(records) == 4
    for r in records:
        assert r["time_per_request_s"] > 0 and r["jerk"] > 0 and r["shape_error"] >= 0
        if r["method"] == "TLFSD":
            assert r["goal_error"] < 1e-9  # the goal is a hard constraint of its QP
    letters = [r for r in records if r["task"] == "letters"]
    for r in letters:
        assert r["success"] == (r["clearance"] > r["clearance_without_negatives"])
    assert len(result["detail"]["rows"]) == 4
