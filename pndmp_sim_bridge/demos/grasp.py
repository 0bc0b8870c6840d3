"""The DAgger grasp-and-transfer demo in the simulated grid box (paper section 8.5).

The DMP is learned in each task's transfer frame (:mod:`pndmp_sim_bridge._frame`) with
amplitude scaling; plans are generated with ``settle=False`` and the executor appends a short
straight finishing segment to the planned goal. The reasons, measured, are in
``docs/decisions.md``.
"""
from __future__ import annotations

import json
import logging
import math
import os
import time

import numpy as np

from pndmp_core.model_io import to_jsonable
from pndmp_core.validation import check_random_state

from .._bridge import SimBridgeCore
from .._frame import TaskFrame
from .._scene import FINGER_OPEN, REST_POSE, GraspScene
from ..experts import (HOME_POSITION, approach_demonstrations, grasp_point, place_point,
                       transfer_demonstrations)
from ._common import (SAFETY_MARGIN, _FinishingExecutor, _progress_printer, _record,
                      _run_baseline, _run_phase, _with_finish)
from ._plot import _plot_grasp


logger = logging.getLogger(__name__)


CORNERS = (0, 2, 6, 8)
"""The box's corner cells; the seed draws its preferred corner from these."""

N_SELECTION_SEEDS = 10
"""How many seeds (from the requested one) the demo's task selection tries."""

SELECTION_RULE = ("the first of the seeds seed, seed + 1, ..., seed + 9 whose transfer from "
                  "its corner cell to the opposite corner (the longest carry) has a lambda = 0 "
                  "plan that collides (kinematic check with the safety margin, true bottle "
                  "pose); the demo then uses that seed's demonstrations, models and bottle "
                  "pose")
"""The demo's pair-selection rule, as printed."""


def _task_draws(seed):
    """The seed's preferred corner, bottle jitter (2,) (m) and bottle yaw (rad), in draw order."""
    rng = check_random_state(seed)
    corner = int(rng.choice(CORNERS))
    jitter = rng.uniform(-0.003, 0.003, 2)
    yaw = float(rng.uniform(-math.pi, math.pi))
    return corner, jitter, yaw


def fold_yaw(yaw):
    """A grasp yaw folded into (-pi/2, pi/2] (the two-finger hand is symmetric under a half turn).

    A half turn more puts joint 7 at its limit during the carry (the IK then misses by
    centimetres).
    """
    return float(yaw - math.pi * math.floor(yaw / math.pi + 0.5))


def grasp_task(bottle_cell, target_cell, seed=0, config=None):
    """The task of moving the bottle from ``bottle_cell`` to ``target_cell`` (0..8, distinct).

    The bottle stands at the front of its cell (the side facing the target, 14 mm from the
    cell's centre along each axis the target lies on, plus the seed's jitter of up to 3 mm),
    with the seed's yaw: the least room to leave the cell. The grasp yaw is the bottle's yaw
    folded by :func:`fold_yaw` (the demo replaces it by the detected one).

    Returns
    -------
    dict
        ``bottle_cell``, ``target_cell``, ``bottle_xy`` (2,) m, ``bottle_yaw`` and
        ``grasp_yaw`` (rad).
    """
    from .._scene import SceneConfig
    cfg = config or SceneConfig()
    for name, cell in (("bottle_cell", bottle_cell), ("target_cell", target_cell)):
        if int(cell) != cell or not 0 <= cell <= 8:
            raise ValueError(f"{name} must be an integer in 0..8, got {cell!r}.")
    if bottle_cell == target_cell:
        raise ValueError(f"target_cell must differ from bottle_cell, got {target_cell}.")
    _, jitter, yaw = _task_draws(seed)
    a, b = cfg.cell_center(bottle_cell), cfg.cell_center(target_cell)
    u = (b - a) / np.linalg.norm(b - a)
    reach = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius - cfg.bottle_margin
    xy = a + np.clip(u * reach * 1.5, -reach, reach) + jitter
    xy = np.clip(xy, a - reach, a + reach)
    return {"bottle_cell": int(bottle_cell), "target_cell": int(target_cell), "bottle_xy": xy,
            "bottle_yaw": yaw, "grasp_yaw": fold_yaw(yaw)}


def selection_candidates(seed=0, n_seeds=N_SELECTION_SEEDS):
    """The demo's candidates in order: ``(seed', corner, opposite corner)`` for
    ``seed' = seed, ..., seed + n_seeds - 1``, each with its seed's corner (the longest carry)."""
    out = []
    for s in range(seed, seed + n_seeds):
        corner = _task_draws(s)[0]
        out.append((s, corner, 8 - corner))
    return out


def transfer_setup(task, config=None, seed=0):
    """A fresh scene for ``task`` with its bridge, grasp and place points, frames, executors.

    Returns
    -------
    dict
        ``scene`` (close it), ``bridge``, ``grasp``, ``place`` (3,), ``approach_frame``,
        ``transfer_frame`` (:class:`TaskFrame`), ``approach_executor``,
        ``transfer_executor`` (kinematic, with :data:`SAFETY_MARGIN`).
    """
    scene = GraspScene(seed, config=config, bottle_xy=task["bottle_xy"],
                       bottle_yaw=task["bottle_yaw"])
    cfg = scene.config
    bridge = SimBridgeCore(scene, yaw=task["grasp_yaw"])
    grasp = grasp_point(task["bottle_xy"], cfg)
    place = place_point(cfg.cell_center(task["target_cell"]), cfg)
    fa, ft = TaskFrame(HOME_POSITION, grasp), TaskFrame(grasp, place)
    ex_a, ex_t = _phase_executors(scene, bridge, task, grasp, place, fa, ft)
    return {"scene": scene, "bridge": bridge, "grasp": grasp, "place": place,
            "approach_frame": fa, "transfer_frame": ft, "approach_executor": ex_a,
            "transfer_executor": ex_t}


def lambda0_transfer(task, models, config=None, seed=0, *, setup=None, name="lambda=0",
                     progress_stream=None):
    """Execute the lambda = 0 transfer plan of ``task`` once (kinematic, safety margin).

    Parameters
    ----------
    task : dict
        From :func:`grasp_task`.
    models : dict
        From :func:`fit_grasp_models` with ``negative_weight=0``.
    setup : dict, optional
        From :func:`transfer_setup` (a fresh one, closed afterwards, when None).
    name, progress_stream : str, file-like or None
        The progress line's label and where it goes (None: nowhere).

    Returns
    -------
    dict
        ``collides``, ``status``, ``repeats``, ``n_iter`` and the iteration record (world
        path, min clearance, contacts, shape RMSE) under ``iterations``.
    """
    own = setup is None
    setup = setup or transfer_setup(task, config, seed)
    try:
        base = _run_baseline(models["transfer"], setup["transfer_frame"], setup["grasp"],
                             setup["place"], setup["transfer_executor"],
                             models["transfer_frame_demos"], name, progress_stream)
    finally:
        if own:
            setup["scene"].close()
    return {**base, "collides": not base["success"]}


def select_grasp_task(seed=0, config=None, n_demos=8, progress_stream=None):
    """The demo's task: the first of :func:`selection_candidates` whose lambda = 0 plan collides.

    Each candidate is checked by :func:`lambda0_transfer` in a fresh scene with the true bottle
    pose and the lambda = 0 models of its seed (the demo itself then plans from the detected
    pose). When none collides, the first candidate is taken and ``selection["collides"]`` is
    False.

    Parameters
    ----------
    seed : int, default=0
        The first seed tried.
    progress_stream : file-like, optional
        One line per checked candidate.

    Returns
    -------
    task : dict
        :func:`grasp_task`'s dict plus ``seed`` (the seed of its demonstrations, models and
        bottle pose) and ``selection``: ``rule``, ``checked`` (per candidate: seed, pair,
        collides, min clearance), ``collides`` and ``min_clearance`` of the chosen one.
    models : dict
        :func:`fit_grasp_models` at lambda = 0 for the chosen seed.
    """
    from .._scene import SceneConfig
    cfg = config or SceneConfig()
    fitted, checked, chosen = {}, [], None
    candidates = selection_candidates(seed)
    for s, a, b in candidates:
        if s not in fitted:
            fitted = {s: fit_grasp_models(0.0, n_demos, s, cfg)}
        task = grasp_task(a, b, s, cfg)
        rec = lambda0_transfer(task, fitted[s], cfg, s)
        clear = rec["iterations"][0]["min_clearance"]
        checked.append({"seed": s, "pair": [a, b], "collides": rec["collides"],
                        "min_clearance": clear})
        if progress_stream is not None:
            print(f"[select] seed {s}, pair {a} -> {b}: lambda = 0 plan "
                  f"{'collides' if rec['collides'] else 'clears'} (min clearance "
                  f"{1e3 * clear:.2f} mm, safety margin {1e3 * SAFETY_MARGIN:.0f} mm)",
                  file=progress_stream, flush=True)
        if rec["collides"]:
            chosen = dict(task, seed=s)
            break
    picked = checked[-1] if chosen is not None else checked[0]
    if chosen is None:
        s, a, b = candidates[0]
        chosen = dict(grasp_task(a, b, s, cfg), seed=s)
        fitted = {s: fit_grasp_models(0.0, n_demos, s, cfg)}
    chosen["selection"] = {"rule": SELECTION_RULE, "checked": checked,
                           "collides": picked["collides"],
                           "min_clearance": picked["min_clearance"]}
    return chosen, fitted[chosen["seed"]]


def default_grasp_task(seed=0, config=None):
    """The seed's preferred corner to the opposite corner (:func:`grasp_task`)."""
    corner = _task_draws(seed)[0]
    return grasp_task(corner, 8 - corner, seed, config)


def fit_grasp_models(negative_weight=0.6, n_demos=8, seed=0, config=None):
    """The demo's transfer and approach PNDMP models and their expert demonstrations.

    Returns
    -------
    dict
        ``transfer``, ``approach`` (fitted PNDMP, task frame), ``transfer_demos``,
        ``approach_demos`` (world), ``transfer_frame_demos``, ``approach_frame_demos``,
        ``pairs``, ``cells``.
    """
    return _fit_models(negative_weight, n_demos, seed, config)


def _fit_models(negative_weight, n_demos, seed, config):
    from pndmp_core.pndmp import PNDMP
    kw = dict(n_components=6, amplitude_scaling=True, covariance_cap=None, settle=False,
              random_state=seed)
    tdemos, pairs = transfer_demonstrations(n_demos, seed, config=config)
    adem, cells = approach_demonstrations(6, seed + 1, config=config)
    frame_demos_t = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in tdemos]
    frame_demos_a = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in adem]
    transfer = PNDMP(negative_weight=negative_weight, **kw).fit(frame_demos_t)
    approach = PNDMP(negative_weight=negative_weight, **kw).fit(frame_demos_a)
    return {"transfer": transfer, "approach": approach, "transfer_demos": tdemos,
            "approach_demos": adem, "transfer_frame_demos": frame_demos_t,
            "approach_frame_demos": frame_demos_a, "pairs": pairs, "cells": cells}


def _phase_executors(scene, bridge, task, grasp, place, approach_frame, transfer_frame):
    cfg = scene.config
    bottle_pos = np.array([task["bottle_xy"][0], task["bottle_xy"][1], 0.0])

    def prep_approach(br, plan):
        scene.reset_robot(REST_POSE, FINGER_OPEN)
        scene.set_bottle(bottle_pos, task["bottle_yaw"])

    def prep_transfer(br, plan):
        # From the same arm state every time (IK seeds from it): repeatable rollouts.
        scene.reset_robot(REST_POSE, FINGER_OPEN)
        scene.set_bottle(bottle_pos, task["bottle_yaw"])
        br.move_to(plan[0])
        br.set_fingers(cfg.bottle_radius + 0.001)

    ex_a = _FinishingExecutor(bridge, grasp, prepare=prep_approach, frame=approach_frame,
                              safety_margin=SAFETY_MARGIN, fingers=FINGER_OPEN)
    ex_t = _FinishingExecutor(bridge, place, prepare=prep_transfer, frame=transfer_frame,
                              carry=True, safety_margin=SAFETY_MARGIN)
    return ex_a, ex_t


def _plan_world(record, frame, goal):
    """(times, world positions) of an iteration's plan with its finishing segment to ``goal``."""
    return _with_finish(np.asarray(record.trajectory.t),
                        frame.to_world(np.asarray(record.trajectory.position)), goal)


def _physics_run(seed, task, approach_world, transfer_world, config, gui=False):
    """Replay the final plans with physics in a fresh scene; report the bottle's outcome."""
    scene = GraspScene(seed, gui=gui, config=config, bottle_xy=task["bottle_xy"],
                       bottle_yaw=task["bottle_yaw"])
    try:
        cfg = scene.config
        bridge = SimBridgeCore(scene, yaw=task["grasp_yaw"])
        t0 = time.perf_counter()
        bridge.hold_arm()
        ta, pa = approach_world
        tt, pt = transfer_world
        out_a = bridge.execute(ta, pa, mode="physics", fingers=FINGER_OPEN)
        steps = [("approach", out_a)]
        out_t = None
        if out_a.success:
            bridge.set_fingers(0.0, physics=True, steps=120)
            out_t = bridge.execute(tt, pt, mode="physics", carry=True)
            steps.append(("transfer", out_t))
            bridge.set_fingers(FINGER_OPEN, physics=True, steps=120)
            up = np.linspace(pt[-1], pt[-1] + [0, 0, 0.12], 40)
            steps.append(("retreat", bridge.execute(np.arange(40) * 0.02, up, mode="physics",
                                                    carry=False, ignore_fingers_bottle=True)))
            for _ in range(240):
                scene.client.stepSimulation()
        pos, _ = scene.bottle_state()
        _, orn = scene.bottle_frame()
        up_axis = np.array(scene.client.getMatrixFromQuaternion(tuple(orn))).reshape(3, 3)[:, 2]
        tilt = math.degrees(math.acos(np.clip(up_axis[2], -1.0, 1.0)))
        final_cell = scene.cell_of(pos[:2])
        placed = place_point(pt[-1][:2], cfg)
        collided = {name: (not o.success) for name, o in steps}
        success = (out_a.success and out_t is not None and out_t.success
                   and final_cell == task["target_cell"] and tilt < 10.0)
        return {"success": bool(success), "final_cell": final_cell,
                "bottle_final_position": pos.tolist(), "tilt_deg": tilt,
                "placement_error": float(np.linalg.norm(pos[:2] - placed[:2])),
                "collided": collided,
                "contacts": {name: [o.info["contact_links"], o.info["contact_obstacles"]]
                             for name, o in steps if not o.success},
                "wall_time": time.perf_counter() - t0}
    finally:
        scene.close()


def grasp_demo(out_dir=None, seed=0, max_iter=6, *, gui=False, negative_weight=0.6,
               n_demos=8, physics=True, baseline=True, progress_stream=None):
    """DAgger grasp-and-transfer demo in the simulated grid box (paper section 8.5).

    Parameters
    ----------
    out_dir : str or None
        Write ``grasp_detection.png``, ``grasp_trajectories.png`` and ``grasp.json`` here.
    seed : int, default=0
        The first seed of the task selection (:func:`select_grasp_task`); the chosen seed
        (``task_seed`` in the result) seeds the task, the demonstrations and the models.
    max_iter : int, default=6
        Maximum DAgger iterations per phase.
    gui : bool, default=False
        Show the PyBullet GUI (the DAgger checks run headless; the physics replay uses it).
    negative_weight : float, default=0.6
        lambda of PNDMP.
    n_demos : int, default=8
        Expert transfer demonstrations.
    physics : bool, default=True
        Replay the final plans with physics and check the bottle's final cell.
    baseline : bool, default=True
        Also execute the lambda = 0 plan (plain GMR-DMP), once: it ignores negatives, so
        it would repeat at every iteration.
    progress_stream : file-like or None
        Where the per-iteration progress lines go (None: nowhere).

    Returns
    -------
    dict
        ``success``, ``task``, ``detection``, ``approach`` / ``transfer`` (status, iterations
        with success, first contact, min clearance, shape RMSE, wall time, path),
        ``baseline_lambda0``, ``physics``, ``timings``.
    """
    t_start = time.perf_counter()
    from pndmp_perception import BottleDetector, draw_detection
    from .._scene import SceneConfig
    timings = {}
    t0 = time.perf_counter()
    task, base = select_grasp_task(seed, SceneConfig(), n_demos,
                                   progress_stream=progress_stream)
    timings["select"] = time.perf_counter() - t0
    requested, seed = seed, task["seed"]
    scene = GraspScene(seed, gui=gui and not physics, bottle_xy=task["bottle_xy"],
                       bottle_yaw=task["bottle_yaw"])
    cfg = scene.config
    try:
        bridge = SimBridgeCore(scene)
        t0 = time.perf_counter()
        rgb, depth, camera = bridge.render_camera()
        timings["render"] = time.perf_counter() - t0
        det = BottleDetector().detect(rgb, depth, camera)
        timings["detect"] = det.time
        truth = scene.cap_top_center()
        result = {"seed": requested, "task_seed": seed,
                  "task": {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                           for k, v in task.items()},
                  "detection": det.to_dict(), "negative_weight": negative_weight,
                  "safety_margin": SAFETY_MARGIN}
        if det.found:
            result["detection"]["position_error"] = float(np.linalg.norm(det.position - truth))
        if out_dir is not None:
            os.makedirs(out_dir, exist_ok=True)
            import cv2
            cv2.imwrite(os.path.join(out_dir, "grasp_detection.png"),
                        draw_detection(rgb, det, camera, truth=truth)[:, :, ::-1])
        if not det.found:
            result.update(success=False, status="bottle not found")
            return _finish(result, out_dir, t_start, timings)
        # The grasp yaw: the detected attitude, folded (fold_yaw); 0 when unknown.
        task["grasp_yaw"] = fold_yaw(det.yaw if det.yaw_known else 0.0)
        result["task"]["grasp_yaw"] = task["grasp_yaw"]
        bridge.yaw = task["grasp_yaw"]
        grasp = grasp_point(det.position[:2], cfg)
        place = place_point(cfg.cell_center(task["target_cell"]), cfg)
        fa, ft = TaskFrame(HOME_POSITION, grasp), TaskFrame(grasp, place)
        t0 = time.perf_counter()
        models = _fit_models(negative_weight, n_demos, seed, cfg)
        timings["fit"] = time.perf_counter() - t0
        ex_a, ex_t = _phase_executors(scene, bridge, task, grasp, place, fa, ft)
        phases = {}
        for name, model, frame, start, goal, ex, pos in (
                ("approach", models["approach"], fa, HOME_POSITION, grasp, ex_a,
                 models["approach_frame_demos"]),
                ("transfer", models["transfer"], ft, grasp, place, ex_t,
                 models["transfer_frame_demos"])):
            t0 = time.perf_counter()
            res = _run_phase(model, frame, start, goal, ex, max_iter, None, pos,
                             _progress_printer(name, progress_stream))
            timings[f"dagger_{name}"] = time.perf_counter() - t0
            phases[name] = {"status": res.status, "success": res.success, "n_iter": res.n_iter,
                            "iterations": [_record(r, frame) for r in res.iterations],
                            "final": res.iterations[-1]}
        result["approach"] = {k: v for k, v in phases["approach"].items() if k != "final"}
        result["transfer"] = {k: v for k, v in phases["transfer"].items() if k != "final"}
        result["demonstrations"] = {"transfer_pairs": models["pairs"],
                                    "approach_cells": models["cells"],
                                    "transfer": [p.tolist() for _, p in models["transfer_demos"]]}
        if baseline:
            t0 = time.perf_counter()
            result["baseline_lambda0"] = _run_baseline(
                base["transfer"], ft, grasp, place, ex_t, base["transfer_frame_demos"],
                "transfer, lambda=0", progress_stream)
            timings["baseline_lambda0"] = time.perf_counter() - t0
        dagger_ok = phases["approach"]["success"] and phases["transfer"]["success"]
        result["success"] = dagger_ok
        if physics and dagger_ok:
            scene.close()
            phys = _physics_run(seed, task,
                                _plan_world(phases["approach"]["final"], fa, grasp),
                                _plan_world(phases["transfer"]["final"], ft, place), cfg, gui=gui)
            timings["physics"] = phys["wall_time"]
            result["physics"] = phys
            result["success"] = dagger_ok and phys["success"]
        result["status"] = "success" if result["success"] else "failed"
        return _finish(result, out_dir, t_start, timings)
    finally:
        scene.close()


def _finish(result, out_dir, t_start, timings):
    timings["total"] = time.perf_counter() - t_start
    result["timings"] = timings
    if out_dir is not None:
        os.makedirs(out_dir, exist_ok=True)
        if "transfer" in result:
            _plot_grasp(result, os.path.join(out_dir, "grasp_trajectories.png"))
        with open(os.path.join(out_dir, "grasp.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=1)
    return to_jsonable(result)
