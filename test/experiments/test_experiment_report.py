"""Tests of ``all`` (every experiment, tiny sizes) and of the report."""
import json

from pndmp_experiments import EXPERIMENTS, get_experiment
from pndmp_experiments.obstacle2d import CASES
from pndmp_experiments.report import format_table, run_all

TINY = dict(
    letters=dict(letters=("E",), repeats=1, n_components=4),
    iterations=dict(letters=("E",), repeats=1, n_components=3, max_iter=20),
    extrapolation=dict(letter="E", n_sweep=5, n_components=4, max_negative_weight=1.0),
    reversibility=dict(n_pairs=2, n_components=6),
    continuity=dict(n_targets=5, n_components=6),
    obstacle2d=dict(cases=CASES[:1], variants=("informative",), max_iter=2, n_components=4,
                    sensitivity=None),
    baseline=dict(cases=CASES[:1], letters=("E",), max_iter=2, obstacle_components=4,
                  letter_components=4),
    obstacles=dict(quick=True, scenarios=("obstacle2d",), methods=("GMR-DMP (lambda=0)",),
                   max_iter=2, n_components_2d=4),
    **{"grasp-grid": dict(pairs=[(0, 8)], max_iter=1, physics=False, n_jobs=1)},
)


def test_all_writes_every_experiment_and_the_report(tmp_path, letters_folder):
    out = run_all(tmp_path, seed=0, plot=True, options=TINY, command="pndmp experiment all")
    report = (tmp_path / "report.md").read_text()
    summary = json.loads((tmp_path / "all.json").read_text())
    for name in EXPERIMENTS:
        assert (tmp_path / name / f"{name}.json").exists()
        assert f"## {name}" in report
        assert name in summary["experiments"]
        for fig in out["experiments"][name]["figures"]:
            assert (tmp_path / name / fig).exists()
    assert "pndmp experiment all" in report
    assert "![obstacle2d: obstacle2d.png](obstacle2d/obstacle2d.png)" in report


def test_format_table_and_registry():
    text = format_table(dict(columns=["a", "b", "c"], rows=[[1.234567, None, True]]))
    assert text.splitlines() == ["| a | b | c |", "| --- | --- | --- |",
                                 "| 1.235 | n/a | yes |"]
    assert get_experiment("letters").__name__ == "run_letters"
    try:
        get_experiment("nope")
    except ValueError as exc:
        assert str(exc).startswith("experiment must be one of letters, iterations")
    else:
        raise AssertionError("no error")
