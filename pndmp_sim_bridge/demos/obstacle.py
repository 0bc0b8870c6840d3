"""DAgger around an unmodelled box obstacle on the Panda's learned reach (docs/method.md, 8.4)."""
from __future__ import annotations

import json
import os
import time

import numpy as np

from pndmp_core.model_io import to_jsonable
from pndmp_core.validation import check_random_state

from .._bridge import SimBridgeCore
from .._frame import TaskFrame
from .._scene import REST_POSE, GraspScene
from ..experts import _min_jerk
from ._common import (SAFETY_MARGIN, _FinishingExecutor, _progress_printer, _record,
                      _run_baseline, _run_phase)
from ._plot import _plot_obstacle


def reach_demonstrations(n_demos, seed, cfg):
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
FINGERTIP = 0.011             # m, closed fingertips below the grasp target


def reach_model_kwargs(seed):
    """PNDMP settings of the reach (all but ``negative_weight``)."""
    return dict(n_components=6, amplitude_scaling=True, covariance_cap=None, settle=False,
                random_state=seed)


def reach_task(cfg):
    """World start and goal (3,) of the reach: centre of cell 3 to centre of cell 5, m."""
    return (np.r_[cfg.cell_center(3), OBSTACLE_REACH_HEIGHT],
            np.r_[cfg.cell_center(5), OBSTACLE_REACH_HEIGHT])


def reach_obstacle_box(base, start, goal, obstacle_at=0.5, penetration=OBSTACLE_PENETRATION):
    """Half extents and centre (world, m) of the box standing under the plain plan.

    ``base`` is the lambda = 0 model (task frame); the box stands on the table under the plan's
    sample at ``obstacle_at`` (fraction of the samples), its top ``penetration`` above the
    closed fingertips there.
    """
    frame = TaskFrame(start, goal)
    plain = frame.to_world(base.generate(frame.to_task(start), frame.to_task(goal)).position)
    mid = plain[int(round(obstacle_at * (len(plain) - 1)))]
    top = mid[2] - FINGERTIP + penetration
    return (0.025, 0.025, top / 2), (mid[0], mid[1], top / 2)


WALL_THICKNESS = 0.01   # m along the reach: a bin wall
WALL_WIDTH = 0.30       # m across the reach: going round it is far longer than over it


def reach_wall_box(base, start, goal, obstacle_at=0.5, penetration=OBSTACLE_PENETRATION, *,
                   thickness=WALL_THICKNESS, width=WALL_WIDTH):
    """Half extents and centre (world, m) of a wall standing across the plain plan.

    Like :func:`reach_obstacle_box`, a box on the table whose top is ``penetration`` above the
    closed fingertips' path at the plan's sample ``obstacle_at``, but thin along the reach
    (``thickness``) and wide across it (``width``, horizontal): the hand runs into its face
    head-on, and its contacts' normals are those of the face, of the top or of the edge
    between them.
    """
    frame = TaskFrame(start, goal)
    plain = frame.to_world(base.generate(frame.to_task(start), frame.to_task(goal)).position)
    mid = plain[int(round(obstacle_at * (len(plain) - 1)))]
    top = mid[2] - FINGERTIP + penetration
    along = np.abs(np.asarray(goal, float) - np.asarray(start, float))[:2]
    thin = int(np.argmax(along))            # the horizontal axis the reach mostly follows
    half = [0.5 * width, 0.5 * width, top / 2]
    half[thin] = 0.5 * thickness
    return tuple(half), (mid[0], mid[1], top / 2)


def reach_executor(scene, goal, frame):
    """The reach's executor: rest pose, move to the plan's start, play plan and finish.

    Kinematic playback with closed fingers and ``SAFETY_MARGIN``; trajectories are in
    ``frame`` (task frame), ``goal`` is the world goal (3,).
    """
    def prep(br, plan):
        scene.reset_robot(REST_POSE, 0.0)
        br.move_to(plan[0])

    return _FinishingExecutor(SimBridgeCore(scene), goal, prepare=prep, frame=frame,
                              fingers=0.0, safety_margin=SAFETY_MARGIN)


MODEL_SETTINGS = {}
"""PNDMP settings of the target loop on top of the reach's: none. What it needs is a default
now (issue 17): the positives' scatter about the signed mean and phase-binned initialisation
are PNDMP's, and ``dagger`` refits without a trust region (``TargetLoopSettings.trust_region``;
kappa = 3 capped the lift at about 8-10 mm here); the lambda path is PNDMP's (4 steps)."""


def obstacle_demo(out_dir=None, seed=0, max_iter=6, *, gui=False, negative_weight=0.6,
                  n_demos=6, obstacle_at=0.5, progress_stream=None, negative="target",
                  model_kwargs=None, dagger_kwargs=None):
    """DAgger around an unmodelled box obstacle on the Panda's learned reach (docs/method.md, 8.4).

    The expert reaches run over the grid box from its left column to its right one, with
    varied arcs. A box obstacle standing in the centre cell is placed under the middle of the
    plain (lambda = 0) plan, its top ``OBSTACLE_PENETRATION`` above the closed fingertips'
    path there; every colliding rollout becomes an informative negative and the model is
    refitted until the reach is collision-free with the safety margin.

    Parameters
    ----------
    out_dir : str or None
        Write ``obstacle_trajectories.png`` and ``obstacle.json`` here.
    seed : int, default=0
        Seeds the demonstrations and the models.
    max_iter : int, default=6
        Maximum DAgger iterations.
    gui : bool, default=False
        Show the PyBullet GUI.
    negative_weight : float, default=0.6
        lambda of PNDMP.
    n_demos : int, default=6
        Expert reaches.
    obstacle_at : float, default=0.5
        Where along the plain plan (fraction of its samples) the obstacle stands.
    progress_stream : file-like or None
        Where the per-iteration progress lines go (None: nowhere).
    negative : {"target", "informative", "executed"}, default="target"
        The DAgger loop's negatives (:func:`pndmp_core.dagger.dagger`).
    model_kwargs, dagger_kwargs : dict, optional
        Override :data:`MODEL_SETTINGS` and the other PNDMP settings / extra ``dagger``
        arguments (measurements of variants).

    Returns
    -------
    dict
        ``success``, ``status``, ``iterations``, ``obstacle``, ``baseline_lambda0``,
        ``timings``.
    """
    from pndmp_core.pndmp import PNDMP
    from .._scene import SceneConfig
    t_start = time.perf_counter()
    cfg = SceneConfig()
    timings = {}
    demos = reach_demonstrations(n_demos, seed, cfg)
    fdemos = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in demos]
    kw = dict(reach_model_kwargs(seed), **MODEL_SETTINGS)
    if model_kwargs:
        kw.update(model_kwargs)
    t0 = time.perf_counter()
    model = PNDMP(negative_weight=negative_weight, **kw).fit(fdemos)
    base = PNDMP(negative_weight=0.0, **kw).fit(fdemos)
    timings["fit"] = time.perf_counter() - t0
    start, goal = reach_task(cfg)
    frame = TaskFrame(start, goal)
    half, center = reach_obstacle_box(base, start, goal, obstacle_at)
    scene = GraspScene(seed, gui=gui, with_bottle=False, obstacles=[(half, center)])
    try:
        ex = reach_executor(scene, goal, frame)
        t0 = time.perf_counter()
        extra = {"negative": negative, **(dagger_kwargs or {})}
        res = _run_phase(model, frame, start, goal, ex, max_iter, None, fdemos,
                         _progress_printer("obstacle", progress_stream), **extra)

        timings["dagger"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        res0 = _run_baseline(base, frame, start, goal, ex, fdemos, "obstacle, lambda=0",
                             progress_stream)
        timings["baseline_lambda0"] = time.perf_counter() - t0
    finally:
        scene.close()
    result = {"seed": seed, "success": res.success, "status": res.status, "n_iter": res.n_iter,
              "negative_weight": negative_weight, "safety_margin": SAFETY_MARGIN,
              "obstacle": {"half_extents": half, "center": center},
              "start": start, "goal": goal,
              "iterations": [_record(r, frame) for r in res.iterations],
              "baseline_lambda0": res0,
              "demonstrations": [p for _, p in demos]}
    timings["total"] = time.perf_counter() - t_start
    result["timings"] = timings
    if out_dir is not None:
        os.makedirs(out_dir, exist_ok=True)
        _plot_obstacle(result, cfg, os.path.join(out_dir, "obstacle_trajectories.png"))
        with open(os.path.join(out_dir, "obstacle.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=1)
    return to_jsonable(result)
