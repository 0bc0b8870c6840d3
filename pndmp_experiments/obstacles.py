"""Obstacles benchmark: DAgger methods against an oracle that knows the obstacle (issue 9, 4).

Scenarios (:mod:`.obstacle_suite`): obstacle2d's four circle cases; a graded 2-D suite of
one-sided demonstrations with circles inside and outside the arcs that penetrate the lambda = 0
plan by 0.05 to 1.5 times the demonstrations' spread (3 demonstration seeds x 5 depths per
side); the 3-D Panda reach of ``pndmp demo obstacle`` (seeds 0-4); the ROS integration test's
pillar at 3, 8 and 15 mm (seeds 0-2), through the PandaExecutor (no ROS).

Methods (:data:`METHODS`, a table of callables), each given at most ``max_iter`` rollouts:

- ``PNDMP target``: ``dagger(..., negative="target")`` (the converging loop of method 7.4 with its
  line-search guard) with dagger's and PNDMP's defaults, nothing overridden
  (:data:`TARGET_MODEL_SETTINGS` is empty: what a user gets; the loop itself sets the model
  settings of ``TargetLoopSettings.model_params()``, no trust region), on the scenario's model
  (reported as unavailable where ``dagger`` lacks the option);
- ``PNDMP informative``: ``dagger(..., negative="informative")`` (informative negatives) on the
  scenario's model as it stands (library defaults plus the scenario's settings);
- ``GMR-DMP (lambda=0)``: the same loop on a PNDMP with ``negative_weight=0``;
- ``TLFSD``: :class:`pndmp_experiments.tlfsd.TLFSD` in the same loop, its failure GMM re-fitted
  on the failed rollouts' informative negatives every iteration (as the baseline experiment);
- ``oracle``: movement_primitives' DMP with the obstacle-avoidance coupling term at the
  obstacle's point (circle: its centre; box: the centre of its face nearest the lambda = 0
  plan), imitating the mean demonstration, gain by a fixed rule (:mod:`.oracle`);
- ``minimal detour (knows the obstacle)``: the lower bound (:mod:`.minimal_detour`), the
  smallest smooth offset of the lambda = 0 plan that clears the obstacle by the margin with
  start, goal and timing kept (2-D: the analytic distance to the circle or box; 3-D: the
  executor's clearance), confirmed by the case's executor (one plan, counted as one
  iteration; its wall time is the solve).

Reported per method and scenario: cleared (a collision-free rollout within ``max_iter``, no
shape bound in the loop), iterations (of the cleared cases), final clearance (the last
rollout's minimum clearance beyond the required margin: >= 0 is clear), shape (RMSE to the
nearest positive over the samples outside the obstacle's span along the start -> goal axis)
and its ratio to the oracle's on the same case (median over cases), deformation (RMSE to
the lambda = 0 plan over the motion) and its ratio to the minimal detour's on the same case
(median and worst over the method's cleared cases), and wall time per iteration (generate,
execute, refit; the oracle: its whole gain search, counted as one iteration; the minimal
detour: its solve). 3-D lengths in mm.
"""
from __future__ import annotations

import functools
import logging
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from pndmp_core.dagger import dagger
from pndmp_core.model_io import to_jsonable
from pndmp_sim_bridge.demos.obstacle import MODEL_SETTINGS as OBSTACLE_DEMO_SETTINGS

from ._common import (parallel_map, Progress, pyplot, save_figure, shape_of, start_run, summary,
                      write_result)
from .minimal_detour import DETOUR, deformation, detour_method, lambda0_plan
from .obstacle_suite import (GRADED_FRACTIONS, PILLAR_DEPTHS, SCENARIOS, build_case,
                             case_specs, shape_outside_span)

__all__ = ["DETOUR", "METHODS", "ORACLE", "TARGET_MODEL_SETTINGS", "available_methods",
           "depth_notes",
           "merge_partial", "run_case", "run_obstacles"]

logger = logging.getLogger(__name__)

ORACLE = "oracle"


# --------------------------------------------------------------------------- methods

def _iteration_line(case, method, record, scale):
    return (f"[obstacles] {case.scenario} {case.name} | {method} | iteration {record.iteration}:"
            f" {'clear' if record.success else 'collision'}, min clearance "
            f"{scale * record.min_clearance:.4g}, shape rmse {scale * record.shape_rmse:.4g}, "
            f"{record.wall_time:.2f} s")


def _dagger_run(case, model, method, *, max_iter, report, negative, negative_weight=None,
                dagger_kwargs=None):
    scale = 1e3 if case.unit == "m" else 1.0
    executor = case.make_executor()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = dagger(model, case.start, case.goal, executor, max_iter=max_iter,
                     negative_weight=negative_weight, positives_for_shape=case.positives,
                     negative=negative,
                     progress=lambda r: report(_iteration_line(case, method, r, scale)),
                     **(dagger_kwargs or {}))
    plans = [shape_of(it.trajectory) for it in res.iterations]
    first = plans[0]
    moved = max(float(np.max(np.linalg.norm(p - first, axis=1))) if p.shape == first.shape
                else float("inf") for p in plans)
    off = case.required_clearance
    rows = [dict(iteration=it.iteration, success=it.success,
                 min_clearance=it.min_clearance - off,
                 shape_rmse=it.shape_rmse,
                 shape_outside_span=shape_outside_span(p, case.positives, case.start, case.goal,
                                                       case.span),
                 wall_time_s=it.wall_time, negative_weight=it.negative_weight,
                 shape_bound=it.shape_bound, shape_to_p0=it.shape_to_p0,
                 limited_by=it.limited_by)
            for it, p in zip(res.iterations, plans)]
    return dict(cleared=bool(res.success), status=res.status, n_iter=res.n_iter,
                final_clearance=float(res.iterations[-1].min_clearance) - off, path=plans[-1],
                wall_time_per_iteration_s=float(np.mean([r["wall_time_s"] for r in rows])),
                max_move_from_first_plan=moved, iterations=rows)


def pndmp_method(case, *, max_iter, report, negative, name, lambda0=False,
                 model_overrides=None, dagger_kwargs=None):
    """A PNDMP DAgger run: the case's model (lambda 0 when ``lambda0``) and ``negative``."""
    lam = 0.0 if lambda0 else case.negative_weight
    model = case.make_model(lam, **(model_overrides or {}))
    return _dagger_run(case, model, name, max_iter=max_iter, report=report, negative=negative,
                       dagger_kwargs=dagger_kwargs)


def tlfsd_method(case, *, max_iter, report, name, n_points=200):
    """TLFSD in the DAgger loop: its failure GMM re-fitted on the loop's negatives."""
    from .tlfsd import TLFSD

    model = TLFSD(case.n_components, n_points=n_points, random_state=case.tlfsd_seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(case.positives)
    return _dagger_run(case, model, name, max_iter=max_iter, report=report,
                       negative="informative")


def oracle_method(case, *, max_iter, report, name, n_points=200):
    """The coupling-term oracle (:func:`pndmp_experiments.oracle.oracle_avoid`)."""
    from .oracle import oracle_avoid

    scale = 1e3 if case.unit == "m" else 1.0
    out = oracle_avoid(case.positives, case.start, case.goal, case.oracle_point,
                       case.make_executor(), n_points=n_points,
                       progress=lambda g, o: report(
                           f"[obstacles] {case.scenario} {case.name} | {name} | gamma {g:.4g}: "
                           f"{'clear' if o.success else 'collision'}, min clearance "
                           f"{scale * o.min_clearance:.4g}"))
    o = out["outcome"]
    path = out["plan"].position
    report(f"[obstacles] {case.scenario} {case.name} | {name} | chosen gamma "
           f"{out['gamma']:.4g}: {'clear' if out['success'] else 'collision'}, min clearance "
           f"{scale * o.min_clearance:.4g}, {len(out['trials'])} gains in "
           f"{out['wall_time']:.2f} s")
    off = case.required_clearance
    return dict(cleared=out["success"], status="success" if out["success"] else "no_gain",
                n_iter=1, final_clearance=float(o.min_clearance) - off, path=path,
                wall_time_per_iteration_s=out["wall_time"], gamma=out["gamma"],
                n_gains_tried=len(out["trials"]), trials=out["trials"],
                imitation_rmse=out["imitation_rmse"], max_move_from_first_plan=0.0,
                iterations=[dict(iteration=1, success=out["success"],
                                 min_clearance=o.min_clearance - off,
                                 shape_outside_span=shape_outside_span(
                                     path, case.positives, case.start, case.goal, case.span),
                                 wall_time_s=out["wall_time"])])


TARGET_MODEL_SETTINGS = dict(OBSTACLE_DEMO_SETTINGS)
"""PNDMP settings of the target loop on top of each scenario's: the obstacle demo's, empty (the
benchmark measures PNDMP's and dagger's defaults; docs/decisions/dagger.md, issue 17)."""

METHODS = {
    "PNDMP target": functools.partial(pndmp_method, negative="target", name="PNDMP target",
                                      model_overrides=TARGET_MODEL_SETTINGS),
    "PNDMP informative": functools.partial(pndmp_method, negative="informative",
                                           name="PNDMP informative"),
    "GMR-DMP (lambda=0)": functools.partial(pndmp_method, negative="informative",
                                            lambda0=True, name="GMR-DMP (lambda=0)"),
    "TLFSD": functools.partial(tlfsd_method, name="TLFSD"),
    ORACLE: functools.partial(oracle_method, name=ORACLE),
    DETOUR: functools.partial(detour_method, name=DETOUR),
}
"""Method name -> ``callable(case, *, max_iter, report) -> dict`` (table order)."""


def _dagger_accepts(negative):
    """Whether :func:`pndmp_core.dagger.dagger` accepts ``negative=<negative>``."""
    try:
        dagger(None, np.zeros(1), np.zeros(1), None, max_iter=1, negative=negative)
    except ValueError as exc:
        return "negative" not in str(exc)
    except Exception:  # noqa: BLE001 - validated, then failed on the dummy model
        return True
    return True


def available_methods(names=tuple(METHODS)):
    """``{name: reason}`` of the methods in ``names`` that cannot run here (empty: all can)."""
    missing = {}
    for name in names:
        if name not in METHODS:
            raise ValueError(f"methods must be among {', '.join(METHODS)}, got {name!r}.")
        if name == "PNDMP target" and not _dagger_accepts("target"):
            missing[name] = "dagger does not accept negative='target' in this version"
    if ORACLE in names:
        try:
            from .oracle import _movement_primitives
            _movement_primitives()
        except ImportError as exc:
            missing[ORACLE] = str(exc)
    return missing


# --------------------------------------------------------------------------- the run

def _stderr_line(message):
    print(message, file=sys.stderr, flush=True)


def run_case(spec, methods, max_iter=8, n_components_2d=8, report=None):
    """Build one case (``obstacle_suite.case_spec``), run ``methods`` on it, close it.

    Returns
    -------
    records : list of dict
        One per method (JSON-able, with ``shape`` and ``shape_ratio_to_oracle``).
    drawing : dict
        The case's geometry, positives and each method's final path (for the figures).
    """
    report = report or (lambda message: None)
    case = build_case(spec, n_components_2d=n_components_2d)
    per_method = {}
    try:
        _, p0 = lambda0_plan(case)         # every method's deformation is measured from it
        for name in methods:
            t0 = time.perf_counter()
            try:
                out = METHODS[name](case, max_iter=max_iter, report=report)
            except Exception as exc:  # noqa: BLE001 - reported in the table, not hidden
                logger.exception("%s on %s %s failed", name, case.scenario, case.name)
                out = dict(cleared=False, status=f"error: {type(exc).__name__}: {exc}",
                           n_iter=0, final_clearance=float("nan"), path=None,
                           wall_time_per_iteration_s=float("nan"),
                           max_move_from_first_plan=float("nan"), iterations=[])
            out["elapsed_s"] = time.perf_counter() - t0
            out["shape"] = float("nan") if out["path"] is None else shape_outside_span(
                out["path"], case.positives, case.start, case.goal, case.span)
            out["deformation"] = (float("nan") if out["path"] is None
                                  else deformation(out["path"], p0))
            per_method[name] = out
    finally:
        case.close()
    oracle_shape = per_method[ORACLE]["shape"] if ORACLE in per_method else None
    records = []
    for name, out in per_method.items():
        ratio = (out["shape"] / oracle_shape
                 if oracle_shape is not None and oracle_shape > 0 else None)
        rec = {k: v for k, v in out.items() if k != "path"}
        rec.update(scenario=case.scenario, case=case.name, method=name, unit=case.unit,
                   shape_ratio_to_oracle=ratio, meta=case.meta,
                   deformation_ratio_to_detour=_to_detour(out, per_method.get(DETOUR)))
        records.append(rec)
    drawing = dict(scenario=case.scenario, name=case.name, unit=case.unit, meta=case.meta,
                   shape=case.shape, positives=[np.asarray(p) for _, p in case.positives],
                   paths={n: o["path"] for n, o in per_method.items()
                          if o["path"] is not None}, p0=p0)
    return records, drawing


def _append(path, records, drawing):
    import json

    with open(path, "a") as fh:
        fh.write(json.dumps(to_jsonable(dict(records=records, drawing=drawing))) + "\n")


def _run_case_job(spec, methods, max_iter, n_components_2d, lines, partial):
    out = run_case(spec, methods, max_iter, n_components_2d,
                   report=_stderr_line if lines else None)
    _append(partial, *out)
    return out


def _read_partial(path):
    """Records and drawings of a ``obstacles_partial.jsonl`` (one case, or one record, a line)."""
    import json

    records, drawings = [], []
    for line in Path(path).read_text().splitlines():
        if not line.strip():
            continue
        item = json.loads(line)
        if "records" in item:
            records += item["records"]
            d = item["drawing"]
            d["positives"] = [np.asarray(p) for p in d["positives"]]
            d["paths"] = {k: np.asarray(v) for k, v in d["paths"].items()}
            drawings.append(d)
        else:
            records.append(item)
    return records, drawings


def merge_partial(out_dir, partial_files, *, seed=0, max_iter=8, plot=True, note=""):
    """Build ``obstacles.json`` (table, detail, figures) from the partial files of runs.

    For runs split over ``--scenarios`` or ``--methods``, or stopped before the end: every
    completed (case, method) of every file is kept, a later file's record replacing an
    earlier one's for the same case and method (e.g. one method re-run after a change that
    concerns it only); shape / oracle is recomputed from the oracle's record of the same case.
    ``cases_done`` counts the cases per scenario against the full benchmark's.
    """
    started, out_dir = start_run(out_dir)
    by_key, by_case = {}, {}
    for f in partial_files:
        r, d = _read_partial(f)
        for rec in r:
            by_key[(rec["scenario"], rec["case"], rec["method"])] = rec
        for drawing in d:
            key = (drawing["scenario"], drawing["name"])
            if key in by_case:
                by_case[key]["paths"].update(drawing["paths"])
            else:
                by_case[key] = drawing
    records = list(by_key.values())
    drawings = list(by_case.values())
    for rec in records:
        oracle = by_key.get((rec["scenario"], rec["case"], ORACLE))
        oracle_shape = None if oracle is None else oracle.get("shape")
        rec["shape_ratio_to_oracle"] = (rec["shape"] / oracle_shape
                                        if oracle_shape and rec.get("shape") is not None
                                        else None)
        rec["deformation_ratio_to_detour"] = _to_detour(
            rec, by_key.get((rec["scenario"], rec["case"], DETOUR)))
    scenarios = [s for s in SCENARIOS if any(r["scenario"] == s for r in records)]
    methods = [m for m in METHODS if any(r["method"] == m for r in records)]
    done = {s: len({r["case"] for r in records if r["scenario"] == s}) for s in scenarios}
    full = {s: len(case_specs(s, seed)) for s in SCENARIOS}
    figures = _plot(out_dir, drawings, records, methods) if plot and drawings else []
    notes = [note] if note else []
    notes += depth_notes(records)
    notes += [f"{s}: {done.get(s, 0)} of {full[s]} cases completed" for s in SCENARIOS
              if done.get(s, 0) < full[s]]
    notes += _detour_notes(records, scenarios)
    result = dict(seed=seed, max_iter=max_iter, merged_from=[str(f) for f in partial_files],
                  scenarios=scenarios, methods_run=methods, cases_done=done,
                  cases_full=full, records=records, table=_table(records, scenarios, methods),
                  detail=_detail(records), notes=notes, figures=figures)
    return write_result(out_dir, "obstacles", result, started)


def run_obstacles(out_dir, seed=0, repeats=None, *, quick=False, scenarios=SCENARIOS,
                  methods=tuple(METHODS), max_iter=8, n_components_2d=8, plot=True,
                  progress=None, n_jobs=1):
    """Run the obstacles benchmark; write ``obstacles.json`` and figures; return the numbers.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
        Base seed: obstacle2d uses it, the graded suite ``seed + 0..2``, the Panda reach
        ``seed + 0..4``, the pillar ``seed + 0..2``.
    repeats : ignored
    quick : bool, default=False
        Smallest sizes (:func:`pndmp_experiments.obstacle_suite.case_specs`).
    scenarios : sequence of str, default=SCENARIOS
    methods : sequence of str, default=all of METHODS
        Methods that cannot run here (``available_methods``) are reported, not run.
    max_iter : int, default=8
        Rollouts per DAgger run.
    n_components_2d : int, default=8
        Mixture components of the 2-D scenarios.
    plot : bool, default=True
    progress : callable, optional
        Progress factory (see ``run_letters``); one line per DAgger iteration (and per gain
        the oracle tries) goes to stderr, with the bar's ``write`` in this process.
    n_jobs : int, default=1
        Worker processes, one case per job (the numbers do not depend on it).

    Returns
    -------
    dict
    """
    started, out_dir = start_run(out_dir)
    for s in scenarios:
        if s not in SCENARIOS:
            raise ValueError(f"scenarios must be among {', '.join(SCENARIOS)}, got {s!r}.")
    unavailable = available_methods(methods)
    run_methods = [m for m in methods if m not in unavailable]
    specs = [spec for s in scenarios for spec in case_specs(s, seed, quick=quick)]
    partial = out_dir / "obstacles_partial.jsonl"      # each case's records as it completes
    partial.write_text("")
    with Progress(progress, len(specs), "obstacles") as bar:
        if n_jobs is None or n_jobs <= 1:
            results = []
            for spec in specs:
                results.append(run_case(spec, run_methods, max_iter, n_components_2d,
                                        report=bar.write))
                _append(partial, *results[-1])
                bar.update()
        else:
            jobs = [(spec, run_methods, max_iter, n_components_2d, progress is not None,
                     str(partial)) for spec in specs]
            results = parallel_map(_run_case_job, jobs, n_jobs=n_jobs, bar=bar)
    records = [r for recs, _ in results for r in recs]
    drawings = [d for _, d in results]
    table = _table(records, scenarios, run_methods)
    detail = _detail(records)
    figures = _plot(out_dir, drawings, records, run_methods) if plot else []
    notes = [f"{name}: not run ({why})" for name, why in unavailable.items()]
    notes += depth_notes(records)
    notes += _detour_notes(records, scenarios)
    oracle_recs = [r for r in records if r["method"] == ORACLE]
    if oracle_recs:
        notes.append("oracle gains (gamma) chosen: " + ", ".join(
            f"{r['scenario']} {r['case']}: {r['gamma']:.3g}" for r in oracle_recs))
    result = dict(seed=seed, quick=quick, max_iter=max_iter, scenarios=list(scenarios),
                  methods=list(methods), methods_run=run_methods,
                  methods_unavailable=unavailable, n_components_2d=n_components_2d,
                  graded_fractions=list(GRADED_FRACTIONS), pillar_depths_m=list(PILLAR_DEPTHS),
                  records=records, table=table, detail=detail, notes=notes, figures=figures)
    return write_result(out_dir, "obstacles", result, started)


def depth_notes(records, method="PNDMP target"):
    """Issue 17's targets for ``method``: the graded circles and the boxes by depth.

    One line per scenario with depths (cleared within ``max_iter``, and within 4, of the
    cases at each depth), and two summary lines: every case up to 1.5 spreads deep (cleared,
    and the share within 4) and the deeper ones, each with the cleared cases' median shape
    (outside the obstacle's span) and deformation over the minimal detour's.
    """
    recs = [r for r in records if r["method"] == method
            and r.get("meta", {}).get("depth_fraction") is not None]
    if not recs:
        return []
    notes = []
    for scenario in dict.fromkeys(r["scenario"] for r in recs):
        sel = [r for r in recs if r["scenario"] == scenario]
        parts = []
        for f in sorted({r["meta"]["depth_fraction"] for r in sel}):
            at = [r for r in sel if r["meta"]["depth_fraction"] == f]
            ok = [r for r in at if r["cleared"]]
            parts.append(f"{f:g}: {len(ok)}/{len(at)} ({sum(r['n_iter'] <= 4 for r in ok)} "
                         f"in <= 4)")
        notes.append(f"{method}, {scenario} by depth (cleared; within 4 iterations): "
                     + ", ".join(parts))
    shallow = [r for r in recs if r["meta"]["depth_fraction"] <= 1.5]
    deep = [r for r in recs if r["meta"]["depth_fraction"] > 1.5]
    for name, sel in (("up to 1.5 spreads", shallow), ("2 and 3 spreads", deep)):
        if not sel:
            continue
        ok = [r for r in sel if r["cleared"]]
        within = sum(r["n_iter"] <= 4 for r in ok)
        ratios = [r["deformation_ratio_to_detour"] for r in ok
                  if r.get("deformation_ratio_to_detour") is not None]
        notes.append(f"{method}, circles and boxes {name}: {len(ok)}/{len(sel)} cleared, "
                     f"{within}/{len(sel)} ({100 * within / len(sel):.0f} %) within 4 "
                     f"iterations; of the cleared, median shape RMSE "
                     f"{np.median([r['shape'] for r in ok]) if ok else float('nan'):.3g}"
                     + (f", median deformation / minimal detour {np.median(ratios):.3g}"
                        if ratios else ""))
    return notes


def _label(scenario):
    return f"{scenario} [mm]" if scenario in ("panda-reach", "panda-wall", "pillar") \
        else scenario


def _scaled(rec, key):
    v = rec[key]
    if v is None:
        return None
    return 1e3 * v if rec["unit"] == "m" else v


def _to_detour(rec, detour):
    """Deformation / the minimal detour's on the same case (None unless it cleared, > 0)."""
    if detour is None or not detour.get("cleared") or rec.get("deformation") is None:
        return None
    base = detour.get("deformation")
    return rec["deformation"] / base if base and np.isfinite(base) and base > 0 else None


def _table(records, scenarios, methods):
    rows = []
    for scenario in scenarios:
        for name in methods:
            recs = [r for r in records if r["scenario"] == scenario and r["method"] == name]
            if not recs:
                continue
            cleared = [r for r in recs if r["cleared"]]
            ratios = [r["shape_ratio_to_oracle"] for r in recs
                      if r["shape_ratio_to_oracle"] is not None]
            to_detour = [r.get("deformation_ratio_to_detour") for r in cleared
                         if r.get("deformation_ratio_to_detour") is not None]
            rows.append([_label(scenario), name, f"{len(cleared)}/{len(recs)}",
                         summary([r["n_iter"] for r in cleared])["mean"],
                         summary([_scaled(r, "final_clearance") for r in recs])["mean"],
                         summary([_scaled(r, "shape") for r in recs])["mean"],
                         float(np.median(ratios)) if ratios else None,
                         summary([_scaled(r, "deformation") for r in recs
                                  if r.get("deformation") is not None])["mean"],
                         float(np.median(to_detour)) if to_detour else None,
                         float(np.max(to_detour)) if to_detour else None,
                         summary([r["wall_time_per_iteration_s"] for r in recs])["mean"]])
    return dict(columns=["scenario", "method", "cleared", "iterations (cleared)",
                         "final clearance", "shape RMSE", "shape / oracle (median)",
                         "deformation RMSE", "deformation / minimal detour (median, cleared)",
                         "deformation / minimal detour (worst, cleared)", "s / iteration"],
                rows=rows)


def _detail(records):
    return dict(columns=["scenario", "case", "method", "cleared", "iterations",
                         "final clearance", "shape RMSE", "shape / oracle", "deformation RMSE",
                         "deformation / minimal detour", "s / iteration"],
                rows=[[_label(r["scenario"]), r["case"], r["method"], r["cleared"], r["n_iter"],
                       _scaled(r, "final_clearance"), _scaled(r, "shape"),
                       r["shape_ratio_to_oracle"],
                       _scaled(r, "deformation") if r.get("deformation") is not None else None,
                       r.get("deformation_ratio_to_detour"), r["wall_time_per_iteration_s"]]
                      for r in records])


def _detour_notes(records, scenarios):
    """One line per scenario: the minimal detour's solve time and QPs (median, max)."""
    notes = []
    for scenario in scenarios:
        recs = [r for r in records if r["scenario"] == scenario and r["method"] == DETOUR
                and r.get("solve_time_s") is not None]
        if recs:
            t = [r["solve_time_s"] for r in recs]
            it = [r["sqp_iterations"] for r in recs]
            ev = [r["n_evaluations"] for r in recs]
            notes.append(f"{DETOUR}, {_label(scenario)}: {sum(r['cleared'] for r in recs)}/"
                         f"{len(recs)} confirmed clear; solve {np.median(t):.3g} s median, "
                         f"{max(t):.3g} s max; {np.median(it):g} QPs median ({max(it)} max); "
                         f"{np.median(ev):g} clearance evaluations median")
    return notes


# --------------------------------------------------------------------------- figures

_COLORS = {"PNDMP target": "tab:green", "PNDMP informative": "tab:blue",
           "GMR-DMP (lambda=0)": "tab:orange", "TLFSD": "tab:purple", ORACLE: "k",
           DETOUR: "tab:cyan"}


def _draw_case(ax, plt, d, methods):
    shape = d["shape"]
    i, j = shape.get("view", [0, 1])
    scale = 1e3 if d["unit"] == "m" else 1.0
    for p in d["positives"]:
        ax.plot(scale * p[:, i], scale * p[:, j], color="0.8", lw=0.7)
    if shape["kind"] == "circle":
        ax.add_patch(plt.Circle(shape["center"], shape["radius"], color="tab:red", alpha=0.35))
    else:
        lo, hi = np.asarray(shape["lo"]), np.asarray(shape["hi"])
        ax.add_patch(plt.Rectangle((scale * lo[i], scale * lo[j]), scale * (hi[i] - lo[i]),
                                   scale * (hi[j] - lo[j]), color="tab:red", alpha=0.35))
    for name in methods:
        if name in d["paths"]:
            p = d["paths"][name]
            ax.plot(scale * p[:, i], scale * p[:, j], color=_COLORS.get(name, "tab:gray"),
                    lw=1.1, label=name)
    ax.set_title(f"{d['scenario']}\n{d['name']}", fontsize=7)
    ax.tick_params(labelsize=6)
    if shape["kind"] == "circle":
        ax.set_aspect("equal")


def _grid_figure(plt, panels, methods, out_dir, filename, n_cols=5):
    n_rows = int(np.ceil(len(panels) / n_cols))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(3.0 * n_cols, 2.3 * n_rows),
                             squeeze=False)
    for k, d in enumerate(panels):
        _draw_case(axes[k // n_cols][k % n_cols], plt, d, methods)
    for k in range(len(panels), n_rows * n_cols):
        axes[k // n_cols][k % n_cols].axis("off")
    axes[0][0].legend(fontsize=6, loc="lower left")
    return save_figure(fig, out_dir, filename)


def _plot(out_dir, drawings, records, methods):
    plt = pyplot()
    if plt is None or not drawings:
        return []
    figures = []
    two_d = [d for d in drawings if d["unit"] != "m"]
    first_seed = {}
    for d in two_d:       # obstacle2d, and the graded suite's first seed
        first_seed.setdefault(d["scenario"], d["meta"].get("seed"))
    panels = [d for d in two_d if d["meta"].get("seed") == first_seed[d["scenario"]]
              and not d["scenario"].startswith("box2d-")]
    if panels:
        figures.append(_grid_figure(plt, panels, methods, out_dir, "obstacles_2d.png"))
    boxes = [d for d in two_d if d["scenario"].startswith("box2d-")
             and d["meta"].get("seed") == first_seed[d["scenario"]]]
    widths = sorted({d["meta"].get("width_fraction") for d in boxes})
    boxes = [d for d in boxes if d["meta"].get("width_fraction") == widths[len(widths) // 2]]
    if boxes:             # the boxes of the first seed at the middle width
        figures.append(_grid_figure(plt, boxes, methods, out_dir, "obstacles_box2d.png",
                                    n_cols=7))
    three_d = [d for d in drawings if d["unit"] == "m"]
    if three_d:
        figures.append(_grid_figure(plt, three_d, methods, out_dir, "obstacles_3d.png"))
    for prefix, filename, what in (("graded2d-", "obstacles_graded.png", "graded 2-D suite"),
                                   ("box2d-", "obstacles_boxes.png", "2-D boxes")):
        _cleared_figure(plt, [r for r in records if r["scenario"].startswith(prefix)], methods,
                        out_dir, filename, what, figures)
    return figures


def _cleared_figure(plt, graded, methods, out_dir, filename, what, figures):
    """Fraction cleared against the depth, per side of the arcs (a graded or box suite)."""
    if graded:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.2))
        for side, ax in zip(("inside", "outside"), axes):
            for name in methods:
                recs = [r for r in graded if r["method"] == name
                        and r["meta"].get("side") == side]
                fr = sorted({r["meta"]["depth_fraction"] for r in recs})
                if not fr:
                    continue
                rate = [np.mean([r["cleared"] for r in recs
                                 if r["meta"]["depth_fraction"] == f]) for f in fr]
                ax.plot(fr, rate, "o-", color=_COLORS.get(name, "tab:gray"), label=name)
            ax.set_xlabel("penetration of the lambda = 0 plan / demonstrations' spread")
            ax.set_ylabel("fraction cleared")
            ax.set_title(f"{what}, obstacle {side} the arcs", fontsize=9)
            ax.set_ylim(-0.05, 1.05)
        axes[0].legend(fontsize=7)
        figures.append(save_figure(fig, out_dir, filename))
