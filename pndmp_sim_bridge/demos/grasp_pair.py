"""One (bottle cell, target cell) pair of the grid-box grasp, end to end, without the camera.

The pieces of the grasp demo (:mod:`.grasp`) for a given pair: the task of
:func:`~.grasp.grasp_task` (true bottle pose, no detection), the lambda = 0 transfer plan
executed once, PNDMP-DAgger on the transfer, and, when it clears, DAgger on the approach and
the physics replay of both plans. ``pndmp experiment grasp-grid`` runs it for every pair.
"""
from __future__ import annotations

import copy
import time

import numpy as np

from .._scene import SceneConfig
from ..experts import HOME_POSITION
from ._common import SAFETY_MARGIN, _progress_printer, _run_phase
from .grasp import _physics_run, _plan_world, grasp_task, lambda0_transfer, transfer_setup

__all__ = ["OUTCOMES", "run_grasp_pair"]

OUTCOMES = ("clear", "cleared", "physics_failed", "dagger_failed")
"""Outcome of a pair: lambda = 0 clears and the replay places the bottle; lambda = 0 collides,
DAgger clears and the replay places it; DAgger clears but the approach or the replay fails;
DAgger does not clear within ``max_iter``. Without physics the replay counts as placed."""


def _iterations(res):
    out = []
    for r in res.iterations:
        o = r.outcome
        out.append({"iteration": r.iteration, "success": r.success,
                    "min_clearance": r.min_clearance, "n_contacts": len(o.contacts),
                    "max_deficit": o.info.get("max_depth", 0.0),
                    "contact_obstacles": sorted(set(o.info.get("contact_obstacles", []))),
                    "shape_rmse": r.shape_rmse, "wall_time": r.wall_time,
                    "query_lambda": getattr(r, "query_lambda", r.negative_weight)})
    return out


def run_grasp_pair(bottle_cell, target_cell, models, models_lambda0, *, seed=0, config=None,
                   max_iter=6, physics=True, progress_stream=None):
    """Run the grid-box grasp for one ordered pair of cells.

    Parameters
    ----------
    bottle_cell, target_cell : int
        Cells 0..8, distinct.
    models, models_lambda0 : dict
        :func:`~.grasp.fit_grasp_models` at the DAgger lambda and at 0; copied, not changed.
    seed : int, default=0
        The task's jitter and yaw (:func:`~.grasp.grasp_task`) and the scenes' seed.
    config : SceneConfig, optional
    max_iter : int, default=6
        Maximum DAgger iterations per phase.
    physics : bool, default=True
        When the transfer clears: DAgger on the approach, then the physics replay.
    progress_stream : file-like or None
        One line per DAgger iteration (None: nowhere).

    Returns
    -------
    dict
        ``pair``, ``task``, ``lambda0`` (``collides``, min clearance, contacts, shape RMSE,
        world ``path``), ``dagger`` (``success``, ``status``, ``n_iter``, final
        ``min_clearance`` and ``shape_rmse``, ``iterations``, ``first_plan_offset``: largest
        distance of its first plan from the lambda = 0 plan, m; final world ``path``),
        ``approach`` and ``physics`` (None when not run), ``outcome`` (one of
        :data:`OUTCOMES`), ``wall_time`` (s). Lengths in m.
    """
    t0 = time.perf_counter()
    cfg = config or SceneConfig()
    a, b = int(bottle_cell), int(target_cell)
    task = grasp_task(a, b, seed, cfg)
    label = f"{a}->{b}"
    setup = transfer_setup(task, cfg, seed)
    fa, ft = setup["approach_frame"], setup["transfer_frame"]
    grasp, place = setup["grasp"], setup["place"]
    res_a = None
    try:
        base = lambda0_transfer(task, models_lambda0, cfg, seed, setup=setup,
                                name=f"{label} transfer, lambda=0",
                                progress_stream=progress_stream)
        res = _run_phase(copy.deepcopy(models["transfer"]), ft, grasp, place,
                         setup["transfer_executor"], max_iter, None,
                         models["transfer_frame_demos"],
                         _progress_printer(f"{label} transfer", progress_stream))
        if physics and res.success:
            res_a = _run_phase(copy.deepcopy(models["approach"]), fa, HOME_POSITION, grasp,
                               setup["approach_executor"], max_iter, None,
                               models["approach_frame_demos"],
                               _progress_printer(f"{label} approach", progress_stream))
    finally:
        setup["scene"].close()
    rec0 = base["iterations"][0]
    first = ft.to_world(np.asarray(res.iterations[0].trajectory.position))
    last = res.iterations[-1]
    out = {"pair": [a, b], "task": task, "grasp": grasp, "place": place,
           "safety_margin": SAFETY_MARGIN,
           "lambda0": {"collides": base["collides"], "min_clearance": rec0["min_clearance"],
                       "n_contacts": rec0["n_contacts"], "max_deficit": rec0["max_deficit"],
                       "contact_links": rec0["contact_links"],
                       "contact_obstacles": rec0["contact_obstacles"],
                       "shape_rmse": rec0["shape_rmse"], "path": rec0["path"]},
           "dagger": {"success": res.success, "status": res.status, "n_iter": res.n_iter,
                      "min_clearance": last.min_clearance, "shape_rmse": last.shape_rmse,
                      "iterations": _iterations(res),
                      "first_plan_offset": float(np.max(np.linalg.norm(
                          first - np.asarray(rec0["path"]), axis=1))),
                      "path": ft.to_world(np.asarray(last.trajectory.position))},
           "approach": None, "physics": None}
    placed = True
    if res_a is not None:
        out["approach"] = {"success": res_a.success, "status": res_a.status,
                           "n_iter": res_a.n_iter,
                           "min_clearance": res_a.iterations[-1].min_clearance}
        placed = False
        if res_a.success:
            phys = _physics_run(seed, task, _plan_world(res_a.iterations[-1], fa, grasp),
                                _plan_world(last, ft, place), cfg)
            phys["in_target_cell"] = phys["final_cell"] == b
            out["physics"] = phys
            placed = phys["success"]
    if not res.success:
        outcome = "dagger_failed"
    elif not placed:
        outcome = "physics_failed"
    else:
        outcome = "cleared" if base["collides"] else "clear"
    out["outcome"] = outcome
    out["wall_time"] = time.perf_counter() - t0
    return out
