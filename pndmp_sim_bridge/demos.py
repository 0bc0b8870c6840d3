"""End-to-end simulated demos: DAgger grasp-and-transfer in the grid box, and an obstacle.

``grasp_demo``: the overhead camera finds the bottle (red cap and sticker); PNDMP plans the
approach and the transfer from expert demonstrations (in each task's transfer frame, see
:mod:`pndmp_sim_bridge._frame`); every plan is executed kinematically on the Panda with a
safety margin, and every failed rollout becomes an informative negative built from its contacts
(spec 7); the model is refitted and the loop repeats until a plan clears the walls; the final
plans are then executed with physics (grasp, carry, release) and the bottle's final cell is
checked. The same loop with lambda = 0 (negatives ignored, plain GMR-DMP) is run as the
baseline.

``obstacle_demo``: a free-space reach over the box, an unmodelled box obstacle on the learned
path, DAgger to a collision-free path.

Both return a JSON-able results dict and, given ``out_dir``, write PNG figures and a JSON file.
Design choices (measured while building this; see the report in the docstrings below):

- The DMP is learned in the transfer frame with amplitude scaling (only the along-track axis
  passes the scaling threshold): in the world frame, or without scaling, the forcing terms of
  demonstrations between different pairs of cells disagree by ``K * (L_1 - L_2)`` and plain
  GMR-DMP hit the walls on 44-56 of 72 cell pairs, by 3 to 33 mm, far beyond what negatives
  could repair.
- ``covariance_cap=None`` (the prototype's PNEM): with the default cap 0.25 the loop improved
  the clearance by ~1 mm in its first refit and then stalled 0.1-0.5 mm short of the margin
  on the corner-to-corner transfers (6 iterations, 4 of 4 pairs failed); without the cap it
  cleared them in 2 iterations.
- Plans are generated with ``settle=False`` (exactly the model's duration, so negatives share
  the positives' time base) and the executor appends a short straight "finish" segment to the
  planned goal (the DMP stops 2-19 mm short of it at x = 1); contacts on it are attributed to
  the plan's last sample.
"""
from __future__ import annotations

import json
import logging
import math
import os
import time

import numpy as np

from pndmp_core._validation import check_random_state

from ._bridge import PandaExecutor, SimBridgeCore
from ._frame import TaskFrame
from ._scene import FINGER_OPEN, REST_POSE, GraspScene
from .experts import (HOME_POSITION, approach_demonstrations, grasp_point, place_point,
                      transfer_demonstrations, _min_jerk)

__all__ = ["grasp_demo", "obstacle_demo", "default_grasp_task"]

logger = logging.getLogger(__name__)

SAFETY_MARGIN = 0.003     # m: required clearance of kinematic checks (physics tracks to ~1 mm)
N_FINISH = 25             # samples of the straight finishing segment


class _Plan:
    """A trajectory-like object (``t``, ``position``)."""

    def __init__(self, t, position):
        self.t = np.asarray(t, float)
        self.position = np.asarray(position, float)


def _with_finish(t, positions, goal, n=N_FINISH, duration=0.5):
    """Append a minimum-jerk straight segment from the last sample to ``goal``."""
    u = _min_jerk(np.linspace(0.0, 1.0, n + 1)[1:])
    seg = positions[-1] + (np.asarray(goal, float) - positions[-1]) * u[:, None]
    dt = duration / n
    return (np.concatenate([t, t[-1] + dt * np.arange(1, n + 1)]),
            np.vstack([positions, seg]))


class _FinishingExecutor(PandaExecutor):
    """``PandaExecutor`` that plays the plan plus a finishing segment to the planned goal."""

    def __init__(self, bridge, goal_world, **kw):
        super().__init__(bridge, **kw)
        self.goal_world = np.asarray(goal_world, float)

    def execute(self, trajectory):
        plan = np.asarray(trajectory.position, float)
        n = plan.shape[0]
        world = plan if self.frame is None else self.frame.to_world(plan)
        t_all, w_all = _with_finish(np.asarray(trajectory.t, float), world, self.goal_world)
        full = _Plan(t_all, w_all if self.frame is None else self.frame.to_task(w_all))
        out = super().execute(full)
        # Back to the plan's samples: contacts on the finish are the plan's last sample's.
        for c in out.contacts:
            c.index = min(c.index, n - 1)
        out.info["finish_executed"] = out.executed_path.shape[0] > n
        out.executed_path = out.executed_path[:n]
        out.times = out.times[:n]
        if out.negative is not None:
            out.negative = out.negative[:n]
        return out


def default_grasp_task(seed=0, config=None):
    """The demo's task for ``seed``: bottle cell, target cell, bottle (x, y) and yaw.

    The bottle stands in a corner cell drawn from the seed, at the front of its cell (the side
    facing the target, 14 mm from the cell's centre, plus a seeded jitter of up to 3 mm) with
    a seeded yaw; the target is the opposite corner. This is the hard case: the least room to
    leave the cell and the longest carry (plain imitation grazes the walls there).
    """
    from ._scene import SceneConfig
    cfg = config or SceneConfig()
    rng = check_random_state(seed)
    cell = int(rng.choice([0, 2, 6, 8]))
    target = 8 - cell
    a, b = cfg.cell_center(cell), cfg.cell_center(target)
    u = (b - a) / np.linalg.norm(b - a)
    reach = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius - cfg.bottle_margin
    xy = a + np.clip(u * reach * 1.5, -reach, reach) + rng.uniform(-0.003, 0.003, 2)
    xy = np.clip(xy, a - reach, a + reach)
    yaw = float(rng.uniform(-math.pi, math.pi))
    return {"bottle_cell": cell, "target_cell": target, "bottle_xy": xy, "bottle_yaw": yaw}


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


def _record(r, frame):
    o = r.outcome
    world = frame.to_world(np.asarray(r.trajectory.position))
    first = None if r.first_contact is None else frame.to_world(r.first_contact).tolist()
    return {"iteration": r.iteration, "success": r.success, "min_clearance": r.min_clearance,
            "n_contacts": len(o.contacts), "max_deficit": o.info.get("max_depth", 0.0),
            "first_contact": first,
            "contact_links": sorted(set(o.info.get("contact_links", []))),
            "contact_obstacles": sorted(set(o.info.get("contact_obstacles", []))),
            "shape_rmse": r.shape_rmse, "wall_time": r.wall_time,
            "negative_weight": r.negative_weight, "path": world}


def _progress_printer(name, stream):
    def cb(r):
        if stream is None:
            return
        msg = (f"[{name}] iteration {r.iteration}: "
               f"{'success' if r.success else 'collision'}  "
               f"min clearance {1e3 * r.min_clearance:6.2f} mm  "
               f"contacts {len(r.outcome.contacts):3d}  shape rmse {1e3 * r.shape_rmse:5.1f} mm"
               f"  {r.wall_time:5.2f} s")
        print(msg, file=stream, flush=True)
    return cb


def _run_phase(model, frame, start, goal, executor, max_iter, negative_weight, positives,
               progress):
    from pndmp_core.dagger import dagger
    return dagger(model, frame.to_task(start), frame.to_task(goal), executor,
                  max_iter=max_iter, negative_weight=negative_weight,
                  positives_for_shape=positives, progress=progress)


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
        Seeds the task (see :func:`default_grasp_task`), the demonstrations and the models.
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
        Also run the loop with lambda = 0 (plain GMR-DMP; negatives have no effect).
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
    from pndmp_core.perception import BottleDetector, draw_detection
    task = default_grasp_task(seed)
    scene = GraspScene(seed, gui=gui and not physics, bottle_xy=task["bottle_xy"],
                       bottle_yaw=task["bottle_yaw"])
    cfg = scene.config
    timings = {}
    try:
        bridge = SimBridgeCore(scene)
        t0 = time.perf_counter()
        rgb, depth, camera = bridge.render_camera()
        timings["render"] = time.perf_counter() - t0
        det = BottleDetector().detect(rgb, depth, camera)
        timings["detect"] = det.time
        truth = scene.cap_top_center()
        result = {"seed": seed, "task": {k: (v.tolist() if isinstance(v, np.ndarray) else v)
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
        # The grasp yaw: the detected attitude, folded into (-pi/2, pi/2] since the two-finger
        # hand is symmetric under a half turn (a half turn more puts joint 7 at its limit
        # during the carry: measured, the IK then misses by centimetres); 0 when unknown.
        yaw = det.yaw if det.yaw_known else 0.0
        task["grasp_yaw"] = float(yaw - math.pi * math.floor(yaw / math.pi + 0.5))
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
            base = _fit_models(0.0, n_demos, seed, cfg)
            res0 = _run_phase(base["transfer"], ft, grasp, place, ex_t, max_iter, 0.0,
                              base["transfer_frame_demos"],
                              _progress_printer("transfer, lambda=0", progress_stream))
            timings["baseline_lambda0"] = time.perf_counter() - t0
            result["baseline_lambda0"] = {
                "status": res0.status, "success": res0.success, "n_iter": res0.n_iter,
                "iterations": [_record(r, ft) for r in res0.iterations]}
        dagger_ok = phases["approach"]["success"] and phases["transfer"]["success"]
        result["success"] = dagger_ok
        if physics and dagger_ok:
            def world(phase, frame, goal):
                r = phases[phase]["final"]
                return _with_finish(np.asarray(r.trajectory.t),
                                    frame.to_world(np.asarray(r.trajectory.position)), goal)
            scene.close()
            phys = _physics_run(seed, task, world("approach", fa, grasp),
                                world("transfer", ft, place), cfg, gui=gui)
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
            json.dump(_jsonable(result), fh, indent=1)
    return _jsonable(result)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _reach_demonstrations(n_demos, seed, cfg):
    """Free-space reaches from above the box's left column to its right one, with arcs."""
    rng = check_random_state(seed)
    demos = []
    s = np.linspace(0.0, 1.0, 200)
    for _ in range(n_demos):
        row_a, row_b = rng.integers(3, size=2)
        a = np.r_[cfg.cell_center(3 * row_a) + rng.uniform(-0.02, 0.02, 2), 0.0]
        b = np.r_[cfg.cell_center(3 * row_b + 2) + rng.uniform(-0.02, 0.02, 2), 0.0]
        a[2] = OBSTACLE_REACH_HEIGHT + rng.uniform(-0.01, 0.01)
        b[2] = OBSTACLE_REACH_HEIGHT + rng.uniform(-0.01, 0.01)
        u = _min_jerk(s)
        bump = np.sin(np.pi * s) ** 2
        path = a + (b - a) * u[:, None]
        path[:, 2] += rng.uniform(0.01, 0.04) * bump
        d = (b - a)[:2]
        path[:, :2] += np.array([-d[1], d[0]]) / np.linalg.norm(d) * rng.uniform(
            -0.02, 0.02) * bump[:, None]
        demos.append((s * 3.0, path))
    return demos


OBSTACLE_REACH_HEIGHT = 0.24   # m, grasp target height of the reaches (fingertips at ~0.23)
OBSTACLE_PENETRATION = 0.01  # m, how far the obstacle's top reaches into the plain plan


def obstacle_demo(out_dir=None, seed=0, max_iter=6, *, gui=False, negative_weight=0.6,
                  n_demos=6, obstacle_at=0.5, progress_stream=None):
    """DAgger around an unmodelled box obstacle on the Panda's learned reach (spec 8, item 4).

    The expert reaches run over the grid box from its left column to its right one, with
    varied arcs. A box obstacle standing in the centre cell is placed under the middle of the
    plain (lambda = 0) plan, its top ``OBSTACLE_PENETRATION`` above the closed fingertips'
    path there; every colliding rollout becomes an informative negative and the model is
    refitted until the reach is collision-free with the safety margin.

    Measured (seed 0): not cleared. Over 8 iterations the clearance reads -9.9, -7.7, -8.1,
    -10.4, -9.0, -9.5, -7.4, -12.2 mm (the safety margin asks for +3 mm); the lambda = 0
    baseline repeats -9.9 mm. Variants, all failing within 8 iterations. With the normals as
    given: no trust region (erratic), mass floor 0.2, push 1 and 2, spec 7's lambda-step
    policy 0.6 up to 2.0 (collision-free at iteration 7, but with a 162 mm shape RMSE, i.e. by
    destroying the motion), and shallower obstacles, 2 and 4 mm into the plan, seeds 0, 1, 2
    (best clearances +0.26, +0.03, -2.28 mm and -2.82, -0.04, -2.90 mm). With the contact
    normals projected across the path (``informative_negative(..., perpendicular=True)``:
    -8.4 to -12.7 mm): K = 10 (best -6.3 mm), K = 10 with lambda 0.9 (-5.2 mm), ``reg`` 1e-2
    (-4.9 mm), the lambda-step policy 0.3 up to 1.5 (-5.5 mm), and 2, 4, 6 mm obstacles,
    seeds 0 and 1 (best -0.8/+1.3, -3.1/-1.9, -3.1/-4.4 mm).

    Why (measured with ``docs/diagnostics/obstacle_response.py``, no simulator): one refit with
    a negative displaced 8 mm *down* around mid-path should lift the plan, one displaced *up*
    should lower it, and the plan itself should leave it alone. Mean mid-path height change
    over 5 demonstration seeds, K = 6: -0.71 / -1.61 / -0.46 mm (down / up / none), per-seed
    values from -9.4 to +5.2 mm; K = 10: +1.02 / -0.42 / -0.61; ``reg`` 1e-2: +1.37 / -1.59 /
    -0.93. The response to the negative's direction is at the level of the refit's own noise, a
    few mm, while this obstacle asks for 13 mm. Nor does it grow with the displacement
    (``--sweep``, seed 0, one refit per negative displaced 2, 4, 8, 12, 16, 24, 32 mm down): K
    = 6 lifts -0.5, -3.7, -0.8, +0.6, +0.8, +1.0, +1.2 mm; K = 10 +0.6, +0.4, +1.2, +1.9, +0.8,
    +0.4, +0.4 mm. The same holds on the height alone (a 1-D DMP of z, ``--height-only``, K =
    6): +1.2, +7.6, +13.0, -3.9, -4.7, -1.8, -3.8 mm: not the coupling with the along-track
    forcing; nor with more demonstrations (``--demos 12``: -1.7, +7.6, +1.6, +4.3, +2.8, +0.7,
    +6.2 mm; ``--demos 24``: -0.5, +0.7, +1.0, +5.0, +1.7, +0.1, +0.3 mm). Wider windows (60,
    80, 100 samples) and negatives made from the first plan (with or without accumulating the
    push over iterations) did not clear it either, in a simulator-free loop asking for 13 mm at
    mid-path. The lambda = 0 mixture of these six smooth reaches has near-singular components
    (smallest eigenvalues, standardised units: 2 of 6 at the 1e-6 floor, 3 more at 2e-5 to
    5e-5), so L can be raised most by thinning components away from the negative rather than by
    moving the mean path: at lambda 0.15 the fit raised L from 2.54 to 6.88 per sample while
    the GMR forcing in the negative's window moved 0.13 the wrong way, and every fit on the
    lambda path stalled. Without the monotone acceptance (the plain safeguarded signed M-step;
    the same synthetic negative, re-made from each new plan) the first refit lifts the plan
    12.4 mm, and the following ones swing -15.5, +2.1, -2.6, +10.2, -18.7 mm.

    Returns
    -------
    dict
        ``success``, ``status``, ``iterations``, ``obstacle``, ``baseline_lambda0``,
        ``timings``.
    """
    from pndmp_core.pndmp import PNDMP
    from ._scene import SceneConfig
    t_start = time.perf_counter()
    cfg = SceneConfig()
    timings = {}
    demos = _reach_demonstrations(n_demos, seed, cfg)
    fdemos = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in demos]
    kw = dict(n_components=6, amplitude_scaling=True, covariance_cap=None, settle=False,
              random_state=seed)
    t0 = time.perf_counter()
    model = PNDMP(negative_weight=negative_weight, **kw).fit(fdemos)
    base = PNDMP(negative_weight=0.0, **kw).fit(fdemos)
    timings["fit"] = time.perf_counter() - t0
    start = np.r_[cfg.cell_center(3), OBSTACLE_REACH_HEIGHT]
    goal = np.r_[cfg.cell_center(5), OBSTACLE_REACH_HEIGHT]
    frame = TaskFrame(start, goal)
    plain = frame.to_world(base.generate(frame.to_task(start), frame.to_task(goal)).position)
    mid = plain[int(round(obstacle_at * (len(plain) - 1)))]
    fingertip = 0.011                    # closed fingertips below the grasp target, m
    top = mid[2] - fingertip + OBSTACLE_PENETRATION
    half = (0.025, 0.025, top / 2)
    center = (mid[0], mid[1], top / 2)
    scene = GraspScene(seed, gui=gui, with_bottle=False, obstacles=[(half, center)])
    try:
        bridge = SimBridgeCore(scene)

        def prep(br, plan):
            scene.reset_robot(REST_POSE, 0.0)
            br.move_to(plan[0])

        ex = _FinishingExecutor(bridge, goal, prepare=prep, frame=frame, fingers=0.0,
                                safety_margin=SAFETY_MARGIN)
        t0 = time.perf_counter()
        res = _run_phase(model, frame, start, goal, ex, max_iter, None, fdemos,
                         _progress_printer("obstacle", progress_stream))

        timings["dagger"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        res0 = _run_phase(base, frame, start, goal, ex, max_iter, 0.0, fdemos,
                          _progress_printer("obstacle, lambda=0", progress_stream))
        timings["baseline_lambda0"] = time.perf_counter() - t0
    finally:
        scene.close()
    result = {"seed": seed, "success": res.success, "status": res.status, "n_iter": res.n_iter,
              "negative_weight": negative_weight, "safety_margin": SAFETY_MARGIN,
              "obstacle": {"half_extents": half, "center": center},
              "start": start, "goal": goal,
              "iterations": [_record(r, frame) for r in res.iterations],
              "baseline_lambda0": {"status": res0.status, "success": res0.success,
                                   "n_iter": res0.n_iter,
                                   "iterations": [_record(r, frame) for r in res0.iterations]},
              "demonstrations": [p for _, p in demos]}
    timings["total"] = time.perf_counter() - t_start
    result["timings"] = timings
    if out_dir is not None:
        os.makedirs(out_dir, exist_ok=True)
        _plot_obstacle(result, cfg, os.path.join(out_dir, "obstacle_trajectories.png"))
        with open(os.path.join(out_dir, "obstacle.json"), "w") as fh:
            json.dump(_jsonable(result), fh, indent=1)
    return _jsonable(result)


def _plot_obstacle(result, cfg, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
    _box_outline(ax, cfg)
    (hx, hy, hz), (cx, cy, _) = result["obstacle"]["half_extents"], result["obstacle"]["center"]
    ax.add_patch(mpatches.Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color="tab:blue",
                                    alpha=0.6, label="obstacle"))
    ax2.add_patch(mpatches.Rectangle((cy - hy, 0), 2 * hy, 2 * hz, color="tab:blue", alpha=0.6,
                                     label="obstacle"))
    cmap = plt.get_cmap("viridis")
    its = result["iterations"]
    for d in result["demonstrations"]:
        d = np.asarray(d)
        ax.plot(d[:, 0], d[:, 1], color="0.8", lw=0.8, zorder=0)
        ax2.plot(d[:, 1], d[:, 2] - 0.011, color="0.8", lw=0.8, zorder=0)
    for k, it in enumerate(its):
        p = np.asarray(it["path"])
        col = cmap(k / max(len(its) - 1, 1))
        lab = f"it {it['iteration']}: {'ok' if it['success'] else 'hit'}"
        ax.plot(p[:, 0], p[:, 1], color=col, label=lab)
        ax2.plot(p[:, 1], p[:, 2] - 0.011, color=col, label=lab)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("reach plans (top view; grey: demonstrations)")
    ax.legend(fontsize=7)
    ax2.set_xlabel("y (m)")
    ax2.set_ylabel("fingertip height (m)")
    ax2.set_title("side view")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _box_outline(ax, cfg):
    from ._scene import _box_parts
    import matplotlib.patches as mpatches
    for (hx, hy, _), (cx, cy, _) in _box_parts(cfg):
        ax.add_patch(mpatches.Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color="0.6"))


def _plot_grasp(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ._scene import SceneConfig
    cfg = SceneConfig()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
    _box_outline(ax, cfg)
    its = result["transfer"]["iterations"]
    cmap = plt.get_cmap("viridis")
    for k, it in enumerate(its):
        p = np.asarray(it["path"])
        col = cmap(k / max(len(its) - 1, 1))
        lab = f"it {it['iteration']}: {'ok' if it['success'] else 'hit'}"
        ax.plot(p[:, 0], p[:, 1], color=col, label=lab)
        s = np.linalg.norm(p[:, :2] - p[0, :2], axis=1)
        ax2.plot(s, p[:, 2] - cfg.grasp_height, color=col, label=lab)
        if it["first_contact"] is not None:
            fc = it["first_contact"]
            ax.plot(fc[0], fc[1], "rx")
    for it in result.get("baseline_lambda0", {}).get("iterations", [])[:1]:
        p = np.asarray(it["path"])
        ax.plot(p[:, 0], p[:, 1], "k--", lw=1, label="lambda=0")
        ax2.plot(np.linalg.norm(p[:, :2] - p[0, :2], axis=1), p[:, 2] - cfg.grasp_height,
                 "k--", lw=1, label="lambda=0")
    for _, p in [(None, np.asarray(d)) for d in result["demonstrations"]["transfer"]]:
        ax2.plot(np.linalg.norm(p[:, :2] - p[0, :2], axis=1), p[:, 2] - cfg.grasp_height,
                 color="0.8", lw=0.8, zorder=0)
    ax2.axhline(cfg.wall_height, color="0.5", ls=":", label="wall top")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("transfer plans over the grid box (top view)")
    ax.legend(fontsize=7)
    ax2.set_xlabel("horizontal distance from the grasp point (m)")
    ax2.set_ylabel("carried bottle's bottom height (m)")
    ax2.set_title("side view (grey: expert demonstrations)")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
