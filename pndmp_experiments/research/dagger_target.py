"""Measurements of the DAgger target loop (docs/decisions/dagger.md): one table per scenario.

Scenarios: ``obstacle2d`` (the four circle cases of :mod:`pndmp_experiments.obstacle2d`, seed
0, 8 positives, K = 8), ``one-sided`` (the one-sided arcs of ``test/core/test_dagger_targets``
with an obstacle inside the arcs), ``obstacle3d`` (``pndmp demo obstacle`` seeds). Per case:
cleared, iterations, final clearance, shape RMSE to the nearest positive and its ratio to the
demos' spread (RMSE about their mean), RMSE to the lambda = 0 plan outside the failure windows,
wall and CPU time per iteration and per refit (refit = partial_fit + line search). Usage::

    python -m pndmp_experiments.research.dagger_target obstacle2d [--dagger "{...}"]
    python -m pndmp_experiments.research.dagger_target obstacle3d --seeds 0,1,2,3,4
    python -m pndmp_experiments.research.dagger_target graded --seeds 0,1,2 --sides inside \
        --fractions 1.0,1.5 [--dagger "{'shape_bound_fraction': 1.0}"]
    python -m pndmp_experiments.research.dagger_target suite --scenarios box2d-inside \
        --seeds 0,1,2 [--settings "{'max_widenings': 4}"] [--jobs 2]

``suite`` runs the target loop (``dagger`` with ``TargetLoopSettings(**settings)``, on the
case's own model, ``--model`` overrides) on the cases of ``pndmp experiment obstacles``'
scenarios (:mod:`pndmp_experiments.obstacle_suite`), one line per case and a summary per
scenario and depth: cleared, cleared within 4, iterations, the final plan's RMSE to the
lambda = 0 plan outside the failure windows over the demos' spread, the guard's bounds and
what limited each step.
"""
import argparse
import ast
import time
import warnings

import numpy as np

from pndmp_core.dagger import dagger, demos_spread


def _row(name, res, spread, cpu_total, _unused):
    last = res.iterations[-1]
    n = res.n_iter
    refits = max(1, n - 1)
    return (f"{name:22s} {'yes' if res.success else 'no ':3s} {n:2d} "
            f"{last.min_clearance:9.4g} {last.shape_rmse:9.4g} {last.shape_rmse / spread:5.2f} "
            f"{last.shape_to_p0 / spread:5.2f} "
            f"{np.mean([r.wall_time for r in res.iterations]):6.2f} "
            f"{cpu_total / n:6.2f} "
            f"{np.sum([r.refit_time for r in res.iterations]) / refits:6.2f} "
            f"{np.sum([r.refit_cpu_time for r in res.iterations]) / refits:6.2f} "
            f"lambda {[round(r.query_lambda, 2) for r in res.iterations]} "
            f"clearance {[round(float(r.min_clearance), 4) for r in res.iterations]}")


HEADER = ("case                   ok? it clearance shape_rmse ratio toP0r wall/it cpu/it "
          "refit/it(wall)")


def obstacle2d(dagger_kwargs, model_kwargs):
    from pndmp_experiments.executors import CircleObstacleExecutor
    from pndmp_experiments.obstacle2d import CASES, GOAL, START, fit_pndmp, obstacle_task
    pos = obstacle_task(0, 8, 200)
    spread = demos_spread(pos, 200)
    print(f"obstacle2d: spread {spread:.4g}\n{HEADER}")
    for center, radius in CASES:
        kw = dict(covariance_cap=None, trust_region=None, negative_covariance="positive_scatter")
        kw.update(model_kwargs)
        model = fit_pndmp(pos, negative_weight=0.6, n_components=8, seed=0, n_points=200,
                          model_kwargs=kw)
        t0 = time.process_time()
        res = dagger(model, START, GOAL, CircleObstacleExecutor(center, radius, margin=0.1),
                     max_iter=8, shape_bound=1.5, positives_for_shape=pos, **dagger_kwargs)
        print(_row(f"{center} r={radius}", res, spread, time.process_time() - t0, None))


def one_sided(dagger_kwargs, model_kwargs):
    from pndmp_core.pndmp import PNDMP
    from pndmp_experiments.executors import CircleObstacleExecutor
    x = np.linspace(0.0, 1.0, 200)
    u = x ** 3 * (10 - 15 * x + 6 * x ** 2)
    pos = [(2.0 * x, np.column_stack([10 * u, (1.5 + 0.1 * i) * np.sin(np.pi * u)]))
           for i in range(5)]
    spread = demos_spread(pos, 200)
    print(f"one-sided: spread {spread:.4g}\n{HEADER}")
    for center, radius in (((5.0, 1.3), 0.5),):
        kw = dict(negative_weight=0.6, n_points=200, n_path_steps=1, path_tol=1e-6,
                  trust_region=None, negative_covariance="positive_scatter")
        kw.update(model_kwargs)
        model = PNDMP(6, **kw).fit(pos)
        t0 = time.process_time()
        res = dagger(model, np.zeros(2), np.array([10.0, 0.0]),
                     CircleObstacleExecutor(center, radius, margin=0.1), max_iter=6,
                     positives_for_shape=pos, **dagger_kwargs)
        print(_row(f"{center} r={radius}", res, spread, time.process_time() - t0, None))


def obstacle3d(seeds, dagger_kwargs, model_kwargs):
    from pndmp_sim_bridge import SceneConfig, TaskFrame
    from pndmp_sim_bridge.demos import obstacle_demo, reach_demonstrations
    print("obstacle3d (m)\n" + HEADER)
    for seed in seeds:
        demos = reach_demonstrations(6, seed, SceneConfig())
        spread = demos_spread([TaskFrame(p[0], p[-1]).to_task(p) for _, p in demos], 200)
        t0 = time.process_time()
        r = obstacle_demo(None, seed=seed, max_iter=8, model_kwargs=model_kwargs or None,
                          dagger_kwargs=dagger_kwargs or None)
        cpu = time.process_time() - t0
        its = r["iterations"]
        for i in its:            # to_jsonable writes nan as None
            for k in ("shape_to_p0", "refit_cpu_time", "refit_time", "query_lambda"):
                i[k] = float("nan") if i[k] is None else i[k]
        last = its[-1]
        n = len(its)
        print(f"seed {seed:<17d} {'yes' if r['success'] else 'no ':3s} {n:2d} "
              f"{last['min_clearance']:9.4g} {last['shape_rmse']:9.4g} "
              f"{last['shape_rmse'] / spread:5.2f} {last['shape_to_p0'] / spread:5.2f} "
              f"{np.mean([i['wall_time'] for i in its]):6.2f} {cpu / (n + 1):6.2f} "
              f"{np.sum([i['refit_time'] for i in its]) / max(1, n - 1):6.2f} "
              f"{np.sum([i['refit_cpu_time'] for i in its]) / max(1, n - 1):6.2f} "
              f"lambda {[round(i['query_lambda'], 2) for i in its]} "
              f"clearance {[round(1e3 * i['min_clearance'], 1) for i in its]} mm; "
              f"lambda=0 clearance "
              f"{1e3 * r['baseline_lambda0']['iterations'][0]['min_clearance']:.1f} mm")


def graded(seeds, dagger_kwargs, model_kwargs, sides, fractions):
    """The benchmark's graded 2-D cases (:mod:`pndmp_experiments.obstacle_suite`), target loop.

    The same cases, model and executor as ``pndmp experiment obstacles``' "PNDMP target"
    method; ``dagger_kwargs`` / ``model_kwargs`` change the loop or the model (variants).
    """
    from pndmp_experiments.obstacle_suite import graded_cases
    from pndmp_experiments.obstacles import TARGET_MODEL_SETTINGS
    print(f"graded2d, sides {','.join(sides)}, fractions {fractions}\n{HEADER}")
    for case in graded_cases(seeds, fractions=fractions, sides=sides):
        spread = demos_spread(case.positives, 200)
        model = case.make_model(case.negative_weight, **dict(TARGET_MODEL_SETTINGS,
                                                             **model_kwargs))
        t0 = time.process_time()
        res = dagger(model, case.start, case.goal, case.make_executor(), max_iter=8,
                     positives_for_shape=case.positives, negative="target", **dagger_kwargs)
        print(_row(f"{case.meta['side'][:3]} {case.name}"[:22], res, spread,
                   time.process_time() - t0, None), flush=True)


def _suite_case(spec, settings, model_kwargs, max_iter):
    """One case of the suite: a dict of what the summary needs (picklable, for workers)."""
    from pndmp_core.dagger import TargetLoopSettings
    from pndmp_experiments.obstacle_suite import build_case
    warnings.simplefilter("ignore")
    case = build_case(spec)
    try:
        model = case.make_model(case.negative_weight, **model_kwargs)
        t0 = time.perf_counter()
        res = dagger(model, case.start, case.goal, case.make_executor(), max_iter=max_iter,
                     positives_for_shape=case.positives, negative="target",
                     settings=TargetLoopSettings(**settings))
        spread = demos_spread(case.positives, len(res.targets.p0))
        its = res.iterations
        p0 = res.targets.p0
        plan = np.asarray(its[-1].trajectory.position, float)[:len(p0)]
        offset = np.linalg.norm(plan - p0, axis=1)
        target = np.linalg.norm(res.targets.offset(), axis=1)
        scale = 1e3 if case.unit == "m" else 1.0
        off = case.required_clearance
        return dict(scenario=case.scenario, name=case.name, meta=case.meta, ok=res.success,
                    n_iter=res.n_iter, wall=time.perf_counter() - t0,
                    clearance=[scale * (r.min_clearance - off) for r in its],
                    lambdas=[r.query_lambda for r in its],
                    shape_p0=[r.shape_to_p0 / spread for r in its],
                    bounds=[r.shape_bound / spread for r in its],
                    limited=[r.limited_by for r in its],
                    deformation=float(np.sqrt(np.mean(offset ** 2))),
                    plan_width=_width(offset), target_width=_width(target))
    finally:
        case.close()


def _width(d):
    """Share of the motion between the first and last sample where ``d`` reaches half its peak.

    As ``bench/minimal_detour.py --shape`` measures it; 0 for an offset that is zero.
    """
    if len(d) == 0 or d.max() <= 0:
        return 0.0
    idx = np.flatnonzero(d >= 0.5 * d.max())
    return (idx[-1] - idx[0] + 1) / len(d)


def _detour_deformations(path):
    """``{(scenario, case name): deformation}`` of the minimal detour in a partial file."""
    import json

    from pndmp_experiments.minimal_detour import DETOUR
    out = {}
    for line in open(path):
        if line.strip():
            for rec in json.loads(line).get("records", []):
                if rec["method"] == DETOUR and rec["cleared"]:
                    out[(rec["scenario"], rec["case"])] = rec["deformation"]
    return out


def suite(scenarios, seeds, settings, model_kwargs, max_iter=8, n_jobs=1, widths=None,
          fractions=None, detour=None, base_seed=0):
    """The target loop on the benchmark's cases (module docstring); prints, returns rows.

    ``detour``: a partial file of ``pndmp experiment obstacles`` with the minimal detour's
    records; each cleared case's deformation is then divided by the detour's. ``base_seed``:
    the benchmark's ``--seed`` (its cases' seeds are ``base_seed + 0, 1, 2, ...``; ``seeds``
    are those offsets); another than 0 gives cases no table of the benchmark used.
    """
    from pndmp_experiments._common import parallel_map
    from pndmp_experiments.obstacle_suite import case_specs
    specs = []
    for scenario in scenarios:
        for spec in case_specs(scenario, base_seed):
            param = spec[2] if isinstance(spec[2], tuple) else (None, spec[2])
            if spec[1] - base_seed not in seeds or (widths and param[0] not in widths) or (
                    fractions and param[1] not in fractions):
                continue
            specs.append(spec)
    jobs = [(spec, settings, model_kwargs, max_iter) for spec in specs]
    if n_jobs > 1:
        rows = parallel_map(_suite_case, jobs, n_jobs=n_jobs)
    else:
        rows = [_suite_case(*job) for job in jobs]
    detours = _detour_deformations(detour) if detour else {}
    for r in rows:
        d = detours.get((r["scenario"], r["name"]))
        r["to_detour"] = r["deformation"] / d if d and r["ok"] else float("nan")
    for r in rows:
        print(f"{r['scenario']:17s} {r['name']:32s} {'yes' if r['ok'] else 'no ':3s} "
              f"{r['n_iter']:2d} clearance {r['clearance'][0]:+.3g} -> {r['clearance'][-1]:+.3g}"
              f"  toP0 {r['shape_p0'][-1]:.2f}  lambda "
              f"{[round(v, 2) for v in r['lambdas']]}  bound "
              f"{[round(v, 2) for v in r['bounds'][1:]]}  limited "
              f"{''.join((v or '?')[0] for v in r['limited'][1:])}  deformation "
              f"{r['deformation']:.3g} (/ detour {r['to_detour']:.2f}), width plan "
              f"{r['plan_width']:.2f} target {r['target_width']:.2f}  {r['wall']:.1f} s",
              flush=True)
    print("summary: scenario, depth: cleared, cleared in <= 4, mean iterations (cleared), "
          "median toP0 / spread, deformation / detour, plan's and target's offset width "
          "(cleared)")
    for scenario in scenarios:
        sel = [r for r in rows if r["scenario"] == scenario]
        for f in sorted({r["meta"].get("depth_fraction") for r in sel},
                        key=lambda v: -1 if v is None else v):
            rs = [r for r in sel if r["meta"].get("depth_fraction") == f]
            ok = [r for r in rs if r["ok"]]
            print(f"  {scenario:17s} {f!s:5s} {len(ok)}/{len(rs)} cleared, "
                  f"{sum(r['n_iter'] <= 4 for r in ok)}/{len(rs)} in <= 4, "
                  f"{np.mean([r['n_iter'] for r in ok]) if ok else float('nan'):.2f} it, "
                  f"toP0 {np.median([r['shape_p0'][-1] for r in ok]) if ok else float('nan'):.2f}"
                  f", / detour {_median(r['to_detour'] for r in ok):.2f}, width "
                  f"{_median(r['plan_width'] for r in ok):.2f} / "
                  f"{_median(r['target_width'] for r in ok):.2f}")
        ok = [r for r in sel if r["ok"]]
        print(f"  {scenario:17s} all   {len(ok)}/{len(sel)} cleared, / detour "
              f"{_median(r['to_detour'] for r in ok):.2f}, width "
              f"{_median(r['plan_width'] for r in ok):.2f} / "
              f"{_median(r['target_width'] for r in ok):.2f}")
    return rows


def _median(values):
    values = [v for v in values if np.isfinite(v)]
    return float(np.median(values)) if values else float("nan")


def timing(specs, settings, lock, max_iter=8):
    """How much of the final plan's change is along the path (timing) and how much across.

    Per case: cleared, iterations, the deformation (RMSE to p0 over the motion) and, outside
    the failure windows, the RMS of the change along p0's tangent and across it. ``lock``
    names the M-step in force (printed): the prototype that locks each component's phase
    patches pndmp_core's private M-step, so it lives outside the package, in
    ``bench/lock_phase.py``, which applies it and then calls this.
    """
    from pndmp_core.dagger import TargetLoopSettings
    from pndmp_experiments.obstacle_suite import build_case
    print(f"timing, lock {lock}: case, cleared, iterations, deformation, outside the "
          f"windows: along, across (position units)")
    rows = []
    for spec in specs:
        case = build_case(spec)
        try:
            model = case.make_model(case.negative_weight)
            res = dagger(model, case.start, case.goal, case.make_executor(), max_iter=max_iter,
                         positives_for_shape=case.positives, negative="target",
                         settings=TargetLoopSettings(**settings))
        finally:
            case.close()
        p0 = res.targets.p0
        last = np.asarray(res.iterations[-1].trajectory.position)[:len(p0)]
        tangent = np.gradient(p0, axis=0)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
        d = last - p0
        along = np.sum(d * tangent, axis=1)
        across = d - along[:, None] * tangent
        out = ~res.targets.windows(TargetLoopSettings(**settings).effective_shape_window)
        row = (case.scenario, case.name, res.success, res.n_iter,
               float(np.sqrt(np.mean(np.sum(d ** 2, axis=1)))),
               float(np.sqrt(np.mean(along[out] ** 2))),
               float(np.sqrt(np.mean(np.sum(across[out] ** 2, axis=1)))))
        rows.append(row)
        print(f"{row[0]:15s} {row[1]:30s} {'yes' if row[2] else 'no ':3s} {row[3]:2d} "
              f"{row[4]:8.4f} {row[5]:8.4f} {row[6]:8.4f}", flush=True)
    ok = [r for r in rows if r[2]]
    print(f"cleared {len(ok)}/{len(rows)}, mean iterations "
          f"{np.mean([r[3] for r in ok]) if ok else float('nan'):.2f}; median deformation "
          f"{np.median([r[4] for r in rows]):.4f}, along {np.median([r[5] for r in rows]):.4f},"
          f" across {np.median([r[6] for r in rows]):.4f}")
    return rows


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", choices=["obstacle2d", "one-sided", "obstacle3d", "graded",
                                         "suite", "timing"])
    ap.add_argument("--lock", default="none", choices=["none", "phase", "phase+weights"],
                    help="timing: the M-step's label (the phase-lock prototype itself: "
                         "python bench/lock_phase.py)")
    ap.add_argument("--scenarios", default="box2d-inside,box2d-outside",
                    help="suite: the benchmark's scenarios, comma-separated")
    ap.add_argument("--widths", default="", help="suite: box widths to keep (all when empty)")
    ap.add_argument("--settings", default="{}",
                    help="suite: TargetLoopSettings fields (a literal dict)")
    ap.add_argument("--max-iter", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=1, help="suite: worker processes")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--sides", default="inside,outside", help="graded: sides")
    ap.add_argument("--fractions", default="0.05,0.25,0.5,1.0,1.5",
                    help="graded: depths as fractions of the spread")
    ap.add_argument("--dagger", default="{}", help="extra dagger keyword arguments (literal)")
    ap.add_argument("--model", default="{}", help="extra PNDMP settings (literal)")
    ap.add_argument("--base-seed", type=int, default=0,
                    help="suite: the benchmark's --seed (its cases' seeds are base + 0, 1, ...)")
    ap.add_argument("--detour", default="",
                    help="suite: an obstacles_partial.jsonl with the minimal detour's records "
                         "(each case's deformation / the detour's)")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    dk, mk = ast.literal_eval(args.dagger), ast.literal_eval(args.model)
    warnings.simplefilter("ignore")
    if args.scenario == "obstacle2d":
        obstacle2d(dk, mk)
    elif args.scenario == "one-sided":
        one_sided(dk, mk)
    elif args.scenario == "suite":
        fractions = None if args.fractions == build_parser().get_default("fractions") else \
            tuple(float(f) for f in args.fractions.split(","))
        suite(args.scenarios.split(","), [int(v) for v in args.seeds.split(",")],
              ast.literal_eval(args.settings), mk, args.max_iter, args.jobs,
              widths=tuple(float(w) for w in args.widths.split(",")) if args.widths else None,
              fractions=fractions, detour=args.detour or None, base_seed=args.base_seed)
    elif args.scenario == "timing":
        from pndmp_experiments.obstacle_suite import case_specs
        seeds = [int(v) for v in args.seeds.split(",")]
        fractions = tuple(float(f) for f in args.fractions.split(","))
        widths = tuple(float(w) for w in args.widths.split(",")) if args.widths else None
        specs = [sp for sc in args.scenarios.split(",") for sp in case_specs(sc, 0)
                 if sp[1] in seeds and (not isinstance(sp[2], tuple) or (
                     sp[2][1] in fractions and (widths is None or sp[2][0] in widths)))
                 and (isinstance(sp[2], tuple) or sp[2] is None or sp[2] in fractions
                      or sc == "obstacle2d")]
        timing(specs, ast.literal_eval(args.settings), args.lock, args.max_iter)
    elif args.scenario == "graded":
        graded([int(s) for s in args.seeds.split(",")], dk, mk, args.sides.split(","),
               tuple(float(f) for f in args.fractions.split(",")))
    else:
        obstacle3d([int(s) for s in args.seeds.split(",")], dk, mk)


if __name__ == "__main__":
    main()
