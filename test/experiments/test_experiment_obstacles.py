"""Tests of the obstacles benchmark (``pndmp experiment obstacles``) at its smallest sizes."""
import json
import sys
import warnings

import numpy as np
import pytest

from pndmp_experiments.obstacle_suite import (GRADED_FRACTIONS, build_cases, graded_positives,
                                              outside_span_mask, place_circle,
                                              shape_outside_span)
from pndmp_experiments._common import shape_of
from pndmp_experiments.obstacle2d import GOAL, START
from pndmp_experiments.obstacles import (METHODS, ORACLE, available_methods, merge_partial,
                                         run_obstacles)

pytest.importorskip("movement_primitives", reason="the oracle needs the 'bench' extra")

SCENARIOS = ("obstacle2d", "graded2d-inside")
MAX_ITER = 2


class Plan:
    """A trajectory-like plan of positions (n, 2) over 2 s."""

    def __init__(self, position):
        self.position = position
        self.t = np.linspace(0.0, 2.0, len(position))


class _Lines:
    """A progress factory whose bars collect the written lines."""

    def __init__(self):
        self.lines = []

    def __call__(self, total, desc):
        sink = self

        class Bar:
            def update(self, n=1):
                pass

            def write(self, message, file=None):
                sink.lines.append(message)

            def close(self):
                pass

        return Bar()


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("obstacles")
    lines = _Lines()
    result = run_obstacles(out, seed=0, quick=True, scenarios=SCENARIOS, max_iter=MAX_ITER,
                           n_components_2d=4, plot=True, progress=lines)
    return out, result, lines.lines


def test_table_has_one_row_per_scenario_and_method_that_ran(quick):
    _, result, _ = quick
    ran = result["methods_run"]
    assert set(ran) == set(METHODS) - set(result["methods_unavailable"])
    assert ORACLE in ran and "GMR-DMP (lambda=0)" in ran and "TLFSD" in ran
    assert [(r[0], r[1]) for r in result["table"]["rows"]] == [
        (s, m) for s in SCENARIOS for m in ran]
    n_cases = {"obstacle2d": 1, "graded2d-inside": 2}
    for row in result["table"]["rows"]:
        cleared, total = map(int, row[2].split("/"))
        assert total == n_cases[row[0]] and 0 <= cleared <= total
    assert len(result["detail"]["rows"]) == sum(n_cases.values()) * len(ran)
    assert {r["method"] for r in result["records"]} == set(ran)
    for r in result["records"]:
        assert 1 <= r["n_iter"] <= MAX_ITER
        assert r["cleared"] == (r["final_clearance"] >= 0)
        assert r["cleared"] == (r["status"] == "success")


def test_the_oracle_clears_its_own_circle_case_with_the_smallest_gain_tried(quick):
    _, result, _ = quick
    for r in (r for r in result["records"] if r["method"] == ORACLE):
        assert r["cleared"], r["case"]
        assert r["shape_ratio_to_oracle"] == pytest.approx(1.0)
        # the rule: every smaller gain it tried collided
        assert all(not ok for g, _, ok in r["trials"] if g < r["gamma"])
        assert any(ok for g, _, ok in r["trials"] if g == r["gamma"])
        assert r["imitation_rmse"] < 0.01 * np.linalg.norm(GOAL - START)


def test_lambda0_does_not_move_and_starts_at_the_calibrated_depth(quick):
    _, result, _ = quick
    for r in (r for r in result["records"] if r["method"] == "GMR-DMP (lambda=0)"):
        assert r["n_iter"] == MAX_ITER and not r["cleared"]
        assert r["max_move_from_first_plan"] < 1e-9
        if r["scenario"] == "graded2d-inside":
            # the circle was placed so that the lambda = 0 plan penetrates it by ``depth``
            assert r["iterations"][0]["min_clearance"] == pytest.approx(-r["meta"]["depth"],
                                                                        abs=1e-6)


def test_one_progress_line_per_dagger_iteration(quick):
    _, result, lines = quick
    for method in ("PNDMP informative", "TLFSD", "GMR-DMP (lambda=0)"):
        n = sum(r["n_iter"] for r in result["records"] if r["method"] == method)
        assert sum(f"| {method} | iteration" in ln for ln in lines) == n


def test_json_round_trips_and_figures_exist(quick):
    out, result, _ = quick
    loaded = json.loads((out / "obstacles.json").read_text())
    assert json.dumps(loaded, sort_keys=True) == json.dumps(result, sort_keys=True)
    assert "obstacles_2d.png" in result["figures"]
    for fig in result["figures"]:
        assert (out / fig).stat().st_size > 0


def test_shape_metric_ignores_exactly_the_obstacles_span():
    positives = graded_positives(0)
    span = (4.0, 6.0)
    for _, p in positives:
        assert shape_outside_span(p, positives, START, GOAL, span) == 0.0
    p = positives[3][1].copy()
    inside = ~outside_span_mask(p, START, GOAL, span)
    assert 0 < inside.sum() < len(p)
    bumped = p.copy()
    bumped[inside, 1] += 1.0           # a change inside the span costs nothing
    assert shape_outside_span(bumped, positives, START, GOAL, span) == 0.0
    shifted = p.copy()
    shifted[~inside, 1] += 0.5         # outside it, the RMSE over the outside samples
    expected = min(np.sqrt(np.mean(np.sum((shifted[~inside] - q[~inside]) ** 2, axis=1)))
                   for _, q in positives)
    assert shape_outside_span(shifted, positives, START, GOAL, span) == pytest.approx(expected)
    assert expected > 0


def test_graded_cases_penetrate_by_the_declared_depths():
    cases = list(build_cases("graded2d-outside", 0, quick=True, n_components_2d=4))
    assert [c.meta["depth_fraction"] for c in cases] == [GRADED_FRACTIONS[0],
                                                         GRADED_FRACTIONS[-1]]
    plan = shape_of(cases[0].make_model(0.0).generate(START, GOAL))
    for c in cases:
        assert c.meta["side"] == "outside"
        assert c.meta["center"][1] > np.interp(5.0, plan[:, 0], plan[:, 1])   # above the plan
        assert c.meta["depth"] == pytest.approx(c.meta["depth_fraction"] * c.meta["spread"])
        outcome = c.make_executor().execute(Plan(plan))
        assert outcome.min_clearance == pytest.approx(-c.meta["depth"], abs=1e-6)
    assert cases[-1].meta["depth"] > cases[-1].meta["spread"]       # beyond the spread
    with pytest.raises(RuntimeError, match="must converge"):
        place_circle(np.column_stack([np.linspace(0, 10, 50), np.zeros(50)]), 5.0, 1.0, 0.5,
                     "inside", max_steps=0)
    with pytest.raises(ValueError, match="depth must be below radius"):
        place_circle(np.column_stack([np.linspace(0, 10, 50), np.zeros(50)]), 5.0, 1.0, 1.2,
                     "inside")


def test_the_deepest_graded_case_is_placed_for_a_wide_seed_inside():
    """Seed 1's arcs spread wider than 1.1 / 1.5: its 1.5-spread circle needs radius > 1."""
    deepest = list(build_cases("graded2d-inside", 1, quick=True, n_components_2d=4))[-1]
    meta = deepest.meta
    assert meta["depth"] > 1.1 and meta["radius"] == pytest.approx(meta["depth"] + 0.5)
    plan = shape_of(deepest.make_model(0.0).generate(START, GOAL))
    assert meta["center"][1] < np.interp(5.0, plan[:, 0], plan[:, 1])       # under the plan
    outcome = deepest.make_executor().execute(Plan(plan))
    assert outcome.min_clearance == pytest.approx(-meta["depth"], abs=1e-6)


def test_unknown_names_and_a_missing_extra_are_clear_errors(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="scenarios must be among obstacle2d"):
        run_obstacles(tmp_path, scenarios=("nope",))
    with pytest.raises(ValueError, match="methods must be among"):
        available_methods(("nope",))
    monkeypatch.setitem(sys.modules, "movement_primitives", None)
    monkeypatch.setitem(sys.modules, "movement_primitives.dmp", None)
    assert "'bench' extra" in available_methods((ORACLE,))[ORACLE]


def test_cli_runs_the_benchmark_and_prints_its_table(tmp_path, capsys):
    from pndmp_cli import main

    out = tmp_path / "obs"
    assert main(["experiment", "obstacles", "--quick", "--scenarios", "obstacle2d",
                 "--methods", "oracle", "--no-plot", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("== obstacles")
    assert "obstacle2d  oracle      1/1" in stdout
    data = json.loads((out / "obstacles.json").read_text())
    assert data["quick"] and data["methods_run"] == ["oracle"]
    assert main(["experiment", "continuity", "--quick", "--out", str(tmp_path / "c")]) == 1
    assert "apply to obstacles only" in capsys.readouterr().err


def test_worker_processes_give_the_same_numbers(tmp_path, quick):
    _, serial, _ = quick
    result = run_obstacles(tmp_path, quick=True, scenarios=("graded2d-inside",),
                           methods=(ORACLE,), n_components_2d=4, plot=False, n_jobs=2)
    direct = [r for r in serial["records"]
              if r["method"] == ORACLE and r["scenario"] == "graded2d-inside"]
    assert [r["case"] for r in result["records"]] == [r["case"] for r in direct]
    for a, b in zip(result["records"], direct):
        assert a["gamma"] == b["gamma"] and a["shape"] == b["shape"]
        assert a["final_clearance"] == b["final_clearance"]


def test_target_settings_are_the_obstacle_demos():
    from pndmp_experiments.obstacles import TARGET_MODEL_SETTINGS
    from pndmp_sim_bridge.demos.obstacle import MODEL_SETTINGS

    assert TARGET_MODEL_SETTINGS == MODEL_SETTINGS


def _partial_line(case, method_shapes, cleared=True):
    records = [dict(scenario="obstacle2d", case=case, method=m, unit="", cleared=cleared,
                    status="success", n_iter=2, final_clearance=0.1, shape=shape,
                    wall_time_per_iteration_s=1.0, shape_ratio_to_oracle=None, meta={},
                    iterations=[])
               for m, shape in method_shapes.items()]
    drawing = dict(scenario="obstacle2d", name=case, unit="", meta={}, shape=None,
                   positives=[[[0.0, 0.0], [1.0, 0.0]]],
                   paths={m: [[0.0, 0.0], [1.0, s]] for m, s in method_shapes.items()})
    return json.dumps(dict(records=records, drawing=drawing)) + "\n"


def test_merge_partial_lets_a_later_run_replace_one_method(tmp_path):
    first, second = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    first.write_text(_partial_line("c1", {"PNDMP target": 0.4, ORACLE: 0.5}, cleared=False)
                     + _partial_line("c2", {"PNDMP target": 0.3, ORACLE: 0.6}))
    second.write_text(_partial_line("c1", {"PNDMP target": 0.25}))      # target re-run
    result = merge_partial(tmp_path / "out", [first, second], plot=False)
    recs = {(r["case"], r["method"]): r for r in result["records"]}
    assert len(recs) == 4
    assert recs[("c1", "PNDMP target")]["cleared"] is True                 # the later one
    assert recs[("c1", "PNDMP target")]["shape_ratio_to_oracle"] == pytest.approx(0.5)
    assert recs[("c2", "PNDMP target")]["shape_ratio_to_oracle"] == pytest.approx(0.5)
    target = [row for row in result["table"]["rows"] if row[1] == "PNDMP target"]
    assert target[0][2] == "2/2"


def test_the_deficit_floor_takes_a_graze_past_contact():
    """graded outside, seed 0, 0.05 spread, on the model and loop the floor was measured with
    (a one-step lambda path, the fallback rule of the guard): without the floor the loop
    creeps up to contact (each failure asks for its own shrinking deficit) and ends just short
    of clear. The defaults (PNDMP's 4-step path, clearance before shape) clear it outright."""
    from pndmp_core.dagger import TargetLoopSettings, dagger

    case = list(build_cases("graded2d-outside", 0, quick=True))[0]
    assert case.meta["depth_fraction"] == GRADED_FRACTIONS[0]
    before = TargetLoopSettings(widening="fallback", max_widenings=2, side_across=0.0,
                                ramp=60, need_factor=1.2, shape_window=0)
    runs = {}
    for floor in (0.0, 0.05, None):
        one_step = dict(n_path_steps=1, path_tol=1e-6) if floor is not None else {}
        model = case.make_model(case.negative_weight, **one_step)
        settings = before.replace(deficit_floor=floor) if floor is not None else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            runs[floor] = dagger(model, case.start, case.goal, case.make_executor(),
                                 max_iter=8, positives_for_shape=case.positives,
                                 negative="target", settings=settings)
    creeping = [it.min_clearance for it in runs[0.0].iterations]
    assert not runs[0.0].success and -1e-3 < creeping[-1] < 0
    assert all(b > a for a, b in zip(creeping, creeping[1:]))         # monotone, from inside
    # with the floor it clears; measured: at the 5th rollout (clearance +3.5e-3 after
    # -9.7e-4), the same on every OpenBLAS kernel tried; one rollout of room
    assert runs[0.05].success and runs[0.05].n_iter <= 6
    # the defaults: measured at the 3rd rollout (+7.5e-3), 0.006 from p0 outside the windows
    assert runs[None].success and runs[None].n_iter <= 5
