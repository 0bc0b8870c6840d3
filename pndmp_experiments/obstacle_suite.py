"""The obstacle scenarios of ``pndmp experiment obstacles``, as :class:`ObstacleCase` objects.

- ``obstacle2d``: the four circle cases of :mod:`.obstacle2d` (positives on both sides).
- ``graded2d-inside`` / ``graded2d-outside``: one-sided positives (every arc bulges to +y,
  ``y = h sin(pi u)``, ``h = 2 + 0.3 N(0, 1)``, 8 per demonstration seed) and a circle of
  radius ``max(1, depth + 0.5)`` (:func:`graded_radius`) at x = 5 that penetrates the
  lambda = 0 plan by ``f * spread`` (clearance deficit including the margin 0.1), ``spread``
  the range of the positives' peak heights, ``f`` in :data:`GRADED_FRACTIONS` (a graze to
  beyond the spread). *inside*: the circle stands under the plan, between the arcs and the
  straight line (the plan must move outward, beyond the demonstrations); *outside*: above the
  plan (it must move inward).
- ``box2d-inside`` / ``box2d-outside``: the graded suite's arcs and an axis-aligned box at
  x = 5, ``w`` in :data:`BOX_WIDTHS` of the path's length wide, whose face reaches
  ``f * spread`` past the lambda = 0 plan (margin included), ``f`` in :data:`BOX_FRACTIONS`;
  *inside* a box rising from far below the straight line, *outside* one hanging from far
  above the arcs (:func:`place_box`). The executor reports contacts as a simulator does
  (:class:`~pndmp_experiments.executors.BoxObstacleExecutor`): the nearest face's normal and
  depth, so normals jump between faces at the edges, and deep inside a narrow box every
  contact is a side face's, along the motion.
- ``panda-reach``: the 3-D reach of ``pndmp demo obstacle``
  (:mod:`pndmp_sim_bridge.demos.obstacle`: its demonstrations, model settings, box and
  executor), planned in its task frame; lengths in m.
- ``panda-wall``: the same reach with a wall across it instead (1 cm thick along the reach,
  30 cm wide, its top 10 mm above the fingertips' plain path: ``reach_wall_box``), PyBullet's
  contacts (point, normal from the robot into the box, depth).
- ``pillar``: the ROS integration test's pillar (:mod:`pndmp_sim_bridge.scenarios`) beside
  one-sided arcs, calibrated so that the lambda = 0 plan penetrates it by 3, 8 or 15 mm;
  the collector's model settings (4 components, lambda 0.5, random_state 0), played through
  the ``PandaExecutor`` directly (no ROS); world frame, m.

Each case carries what every method needs: positives, start, goal, a model factory (the
scenario's PNDMP settings, any lambda), an executor factory, the obstacle's span along the
start -> goal axis (for the shape metric) and the oracle's point obstacle.
"""
from __future__ import annotations

import dataclasses
import warnings
from typing import Callable

import numpy as np

from ._common import model_seed, shape_of
from .executors import BoxObstacleExecutor, CircleObstacleExecutor
from .obstacle2d import CASES as OBSTACLE2D_CASES
from .obstacle2d import GOAL as GOAL_2D
from .obstacle2d import START as START_2D
from .obstacle2d import obstacle_task

__all__ = ["BOX_FRACTIONS", "BOX_WIDTHS", "GRADED_FRACTIONS", "PILLAR_DEPTHS", "PILLAR_MODEL",
           "SCENARIOS", "ObstacleCase", "box_cases", "place_box",
           "graded_positives", "outside_span_mask", "shape_outside_span", "case_specs",
           "build_case", "build_cases"]

SCENARIOS = ("obstacle2d", "graded2d-inside", "graded2d-outside", "box2d-inside",
             "box2d-outside", "panda-reach", "panda-wall", "pillar")
"""Scenario names, in table order."""

GRADED_FRACTIONS = (0.05, 0.25, 0.5, 1.0, 1.5)
"""Penetration depths of the graded suite, as fractions of the positives' spread."""

GRADED_RADIUS = 1.0
GRADED_X = 5.0
MARGIN_2D = 0.1
BOX_WIDTHS = (0.1, 0.2, 0.4)
"""Widths of the 2-D boxes, as fractions of the path's length (start to goal)."""
BOX_FRACTIONS = GRADED_FRACTIONS + (2.0, 3.0)
"""How far the 2-D boxes reach past the lambda = 0 plan, as fractions of the spread."""
BOX_FAR = 100.0
"""|y| of a 2-D box's far face: it rises from far below the straight line or hangs from far
above every arc, so the only way past it is across its near face (figures draw it to
``BOX_DRAW``)."""
BOX_DRAW = 4.0
PILLAR_MODEL = dict(n_components=4, random_state=0)
"""The pillar's PNDMP settings besides lambda: the ROS collector's fresh fit with its node's
default parameters (``n_components`` 4, ``random_seed`` 0; the rest PNDMP's defaults;
``test/ros_logic/test_ros_parameters.py`` holds the two equal)."""
PILLAR_DEPTHS = (0.003, 0.008, 0.015)
"""Penetrations (m) of the lambda = 0 plan into the pillar."""


@dataclasses.dataclass
class ObstacleCase:
    """One obstacle case: a task, its positives, its obstacle and how to build models.

    Attributes
    ----------
    scenario, name : str
    positives : list of (times (M,), positions (M, n_dims))
        Positive demonstrations in the planning frame.
    start, goal : ndarray of shape (n_dims,)
        The task, planning frame.
    negative_weight : float
        The scenario's training lambda of PNDMP.
    n_components : int
        Mixture components (PNDMP, and TLFSD's success GMM).
    make_model : callable
        ``make_model(negative_weight, **overrides)`` -> a PNDMP fitted on the positives.
    make_executor : callable
        ``make_executor()`` -> an Executor (a fresh one, or the case's shared simulator).
    span : (float, float)
        The obstacle's extent along the start -> goal axis (distance from ``start``), grown
        by the required clearance, planning-frame units.
    oracle_point : ndarray of shape (n_dims,)
        The oracle's point obstacle (planning frame).
    shape : dict
        Drawing data: ``kind`` ("circle" or "box") and its geometry (planning frame).
    unit : str
        Position unit ("unit" or "m").
    meta : dict
        Scenario parameters (seed, depth, side, ...), JSON-able.
    close : callable
        Releases the case's resources (a PyBullet scene).
    tlfsd_seed : int
        ``random_state`` of TLFSD's mixtures (the scenario's PNDMP seed).
    required_clearance : float
        Clearance the executor requires but does not subtract from its ``min_clearance``
        (the reach's safety margin); the benchmark reports ``min_clearance`` minus this, so
        that a rollout is clear exactly when its reported clearance is >= 0.
    """

    scenario: str
    name: str
    positives: list
    start: np.ndarray
    goal: np.ndarray
    negative_weight: float
    n_components: int
    make_model: Callable
    make_executor: Callable
    span: tuple
    oracle_point: np.ndarray
    shape: dict
    unit: str = "unit"
    meta: dict = dataclasses.field(default_factory=dict)
    close: Callable = lambda: None
    tlfsd_seed: int = 0
    required_clearance: float = 0.0


# --------------------------------------------------------------------------- shape metric

def outside_span_mask(path, start, goal, span):
    """Samples of ``path`` (n, D) whose progress along start -> goal lies outside ``span``."""
    path = np.asarray(path, float)
    start = np.asarray(start, float)
    axis = np.asarray(goal, float) - start
    axis = axis / np.linalg.norm(axis)
    progress = (path - start) @ axis
    return (progress < span[0]) | (progress > span[1])


def shape_outside_span(path, positives, start, goal, span):
    """RMSE to the nearest positive over the samples outside the obstacle's span.

    Every positive is resampled to ``len(path)`` samples in normalised time (as
    :func:`pndmp_core.dagger.shape_rmse`); the mask is the path's own samples whose progress
    along ``start -> goal`` lies outside ``span`` (:func:`outside_span_mask`).

    Returns
    -------
    float
        ``min_p sqrt(mean_{i outside} ||path_i - p_i||^2)``, position units (nan when no
        sample lies outside the span).
    """
    from ._common import resample

    path = np.asarray(path, float)
    mask = outside_span_mask(path, start, goal, span)
    if not np.any(mask):
        return float("nan")
    best = np.inf
    for demo in positives:
        p = resample(np.asarray(demo[1] if isinstance(demo, tuple) else demo, float),
                     path.shape[0])
        best = min(best, float(np.sqrt(np.mean(np.sum((path[mask] - p[mask]) ** 2,
                                                      axis=1)))))
    return best


# --------------------------------------------------------------------------- 2-D builders

def _fit_2d(positives, seed, n_components, n_points, negative_weight, **overrides):
    """PNDMP with its defaults (what a user gets; issue 17), K, lambda and n_points."""
    from pndmp_core.pndmp import PNDMP

    model = PNDMP(n_components, negative_weight=negative_weight, n_points=n_points,
                  random_state=model_seed(seed, 22), **overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return model.fit(positives)


def _circle_case(scenario, name, positives, center, radius, seed, n_components, n_points,
                 meta):
    center = np.asarray(center, float)
    axis = (GOAL_2D - START_2D) / np.linalg.norm(GOAL_2D - START_2D)
    mid = float((center - START_2D) @ axis)
    reach = radius + MARGIN_2D
    return ObstacleCase(
        scenario=scenario, name=name, positives=positives, start=START_2D.copy(),
        goal=GOAL_2D.copy(), negative_weight=0.6, n_components=n_components,
        make_model=lambda lam, **kw: _fit_2d(positives, seed, n_components, n_points, lam,
                                             **kw),
        make_executor=lambda: CircleObstacleExecutor(center, radius, margin=MARGIN_2D),
        span=(mid - reach, mid + reach), oracle_point=center.copy(),
        shape=dict(kind="circle", center=center.tolist(), radius=float(radius)),
        meta=dict(meta, center=center.tolist(), radius=float(radius), margin=MARGIN_2D),
        tlfsd_seed=model_seed(seed, 22))


def obstacle2d_cases(seed, *, cases=OBSTACLE2D_CASES, n_components=8, n_points=200):
    """The four circle cases of :mod:`.obstacle2d` (positives of ``obstacle_task(seed)``)."""
    positives = obstacle_task(seed, 8, n_points)
    for center, radius in cases:
        yield _circle_case("obstacle2d", f"({center[0]:g}, {center[1]:g}) r={radius:g}",
                           positives, center, radius, seed, n_components, n_points,
                           dict(seed=seed))


def graded_positives(seed, n_positives=8, n_points=200, duration=2.0):
    """One-sided arcs ``y = h sin(pi u)``, ``h = 2 + 0.3 N(0, 1)``: list of (times, positions)."""
    rng = np.random.default_rng(model_seed(seed, 31))
    x = np.linspace(0.0, 1.0, n_points)
    u = x ** 3 * (10.0 - 15.0 * x + 6.0 * x ** 2)
    demos = []
    for _ in range(n_positives):
        h = 2.0 + 0.3 * rng.standard_normal()
        demos.append((duration * x, np.column_stack([START_2D[0] + (GOAL_2D[0] - START_2D[0])
                                                     * u, h * np.sin(np.pi * u)])))
    return demos


def graded_radius(depth):
    """Radius of the graded suite's circle for a penetration ``depth``: ``max(1, depth + 0.5)``.

    A circle cannot be penetrated deeper than its radius plus the margin (the plan then runs
    through its centre), and the deepest cases (1.5 spreads, about 1.9) exceed the radius 1 of
    the shallow ones; growing the circle keeps its centre at least 0.6 off the plan on the
    obstacle's side, so which side is away stays unambiguous.
    """
    return max(GRADED_RADIUS, depth + 0.5)


def place_circle(plan, x, radius, depth, side, *, margin=MARGIN_2D, tol=1e-9, max_steps=50):
    """Centre (2,) of a circle at abscissa ``x`` that ``plan`` penetrates by ``depth``.

    ``side`` "inside" puts it under the plan (-y), "outside" above it; Newton steps on the
    executor's clearance (``|q - c| - radius - margin``, which falls one for one as the
    centre moves towards the plan).
    """
    if not depth < radius + margin:
        raise ValueError(f"depth must be below radius + margin = {radius + margin:g} (a "
                         f"deeper circle has the plan through its centre), got {depth:g}.")
    sign = -1.0 if side == "inside" else 1.0
    y_plan = float(np.interp(x, plan[:, 0], plan[:, 1]))
    cy = y_plan + sign * (radius + margin - depth)
    clearance = float("nan")
    for _ in range(max_steps):
        ex = CircleObstacleExecutor((x, cy), radius, margin=margin, build_negative=False)
        clearance = float(ex.clearance(plan)[0].min())
        if abs(clearance + depth) < tol:
            return np.array([x, cy])
        cy -= sign * (clearance + depth)
    raise RuntimeError(f"circle placement must converge within {max_steps} steps, got "
                       f"clearance {clearance} for depth {depth}.")


def place_box(plan, x, width, depth, side, *, margin=MARGIN_2D, far=BOX_FAR):
    """Corners ``(low (2,), high (2,))`` of a box over ``[x - width / 2, x + width / 2]``
    whose face reaches ``depth`` past ``plan`` (margin included).

    ``side`` "inside": a box rising from ``y = -far`` (below the straight line) whose top is
    ``depth - margin`` above the plan's lowest point over the box's span; "outside": a box
    hanging from ``y = +far`` whose bottom is ``depth - margin`` below the plan's highest
    point there. The plan must move at least ``depth`` across the path to clear that face
    with the margin; where the top is above the plan at the box's side, the plan runs into
    the side face, and a waypoint deep inside reads the nearest face's depth (at most half
    the width), as a simulator's penetration solver gives it.
    """
    lo_x, hi_x = x - 0.5 * width, x + 0.5 * width
    inside = (plan[:, 0] >= lo_x) & (plan[:, 0] <= hi_x)
    if not np.any(inside):
        raise ValueError(f"plan must have samples over the box's span [{lo_x:g}, {hi_x:g}], "
                         f"got none.")
    ys = np.r_[plan[inside, 1], np.interp([lo_x, hi_x], plan[:, 0], plan[:, 1])]
    if side == "inside":
        top = float(ys.min()) + depth - margin
        return np.array([lo_x, -far]), np.array([hi_x, top])
    bottom = float(ys.max()) - (depth - margin)
    return np.array([lo_x, bottom]), np.array([hi_x, far])


def _box_case_2d(scenario, name, positives, low, high, seed, n_components, n_points, meta):
    low, high = np.asarray(low, float), np.asarray(high, float)
    face_y = high[1] if meta["side"] == "inside" else low[1]
    return ObstacleCase(
        scenario=scenario, name=name, positives=positives, start=START_2D.copy(),
        goal=GOAL_2D.copy(), negative_weight=0.6, n_components=n_components,
        make_model=lambda lam, **kw: _fit_2d(positives, seed, n_components, n_points, lam,
                                             **kw),
        make_executor=lambda: BoxObstacleExecutor(low, high, margin=MARGIN_2D),
        span=(float(low[0]) - MARGIN_2D, float(high[0]) + MARGIN_2D),
        oracle_point=np.array([0.5 * (low[0] + high[0]), face_y]),
        shape=dict(kind="box", lo=[float(low[0]), max(float(low[1]), -BOX_DRAW)],
                   hi=[float(high[0]), min(float(high[1]), BOX_DRAW)]),
        meta=dict(meta, low=low.tolist(), high=high.tolist(), margin=MARGIN_2D),
        tlfsd_seed=model_seed(seed, 22))


def box_cases(seeds, *, widths=BOX_WIDTHS, fractions=BOX_FRACTIONS, sides=("inside", "outside"),
              n_components=8, n_points=200):
    """The 2-D boxes (:func:`place_box`) over the graded suite's arcs, per seed, side, width
    (fraction of the path's length) and depth (fraction of the positives' spread)."""
    length = float(np.linalg.norm(GOAL_2D - START_2D))
    for seed in seeds:
        positives = graded_positives(seed, n_points=n_points)
        heights = np.array([p[:, 1].max() for _, p in positives])
        spread = float(heights.max() - heights.min())
        base = _fit_2d(positives, seed, n_components, n_points, 0.0)
        plan = shape_of(base.generate(START_2D, GOAL_2D))
        for side in sides:
            for w in widths:
                for f in fractions:
                    depth = f * spread
                    low, high = place_box(plan, GRADED_X, w * length, depth, side)
                    clearance = float(BoxObstacleExecutor(low, high, margin=MARGIN_2D)
                                      .clearance(plan).min())
                    yield _box_case_2d(
                        f"box2d-{side}", f"seed {seed}, width {w:g}, {f:g} spread", positives,
                        low, high, seed, n_components, n_points,
                        dict(seed=seed, side=side, width_fraction=w, depth=depth,
                             depth_fraction=f, spread=spread, plan_clearance=clearance))


def graded_cases(seeds, *, fractions=GRADED_FRACTIONS, sides=("inside", "outside"),
                 n_components=8, n_points=200):
    """The graded 2-D suite (module docstring), per demonstration seed, side and depth."""
    for seed in seeds:
        positives = graded_positives(seed, n_points=n_points)
        heights = np.array([p[:, 1].max() for _, p in positives])
        spread = float(heights.max() - heights.min())
        base = _fit_2d(positives, seed, n_components, n_points, 0.0)
        plan = shape_of(base.generate(START_2D, GOAL_2D))
        for side in sides:
            for f in fractions:
                depth = f * spread
                radius = graded_radius(depth)
                center = place_circle(plan, GRADED_X, radius, depth, side)
                yield _circle_case(f"graded2d-{side}", f"seed {seed}, {f:g} spread",
                                   positives, center, radius, seed, n_components,
                                   n_points, dict(seed=seed, side=side, depth=depth,
                                                  depth_fraction=f, spread=spread,
                                                  radius=radius))


# --------------------------------------------------------------------------- 3-D builders

def _box_span(half, center, to_frame, start, goal, margin):
    pts = _corners(half, center, to_frame)
    axis = (goal - start) / np.linalg.norm(goal - start)
    proj = (pts - start) @ axis
    return float(proj.min() - margin), float(proj.max() + margin)


def _corners(half, center, to_frame):
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return to_frame(np.asarray(center, float) + signs * np.asarray(half, float))


def _box_shape(half, center, to_frame, view):
    pts = _corners(half, center, to_frame)
    return dict(kind="box", lo=pts.min(axis=0).tolist(), hi=pts.max(axis=0).tolist(),
                view=list(view))


def _box_face_point(half, center, plan_world):
    """Centre of the box face nearest the plan (world): the oracle's point obstacle."""
    half = np.asarray(half, float)
    center = np.asarray(center, float)
    best, point = np.inf, center
    for axis in range(3):
        for sign in (-1.0, 1.0):
            face = center.copy()
            face[axis] += sign * half[axis]
            d = float(np.min(np.linalg.norm(plan_world - face, axis=1)))
            if d < best:
                best, point = d, face
    return point


def panda_reach_cases(seeds, *, n_demos=6, obstacle_at=0.5, wall=False):
    """The reach of ``pndmp demo obstacle`` for each seed (one PyBullet scene per case).

    ``wall``: the box is a wall across the reach (``reach_wall_box``, scenario
    ``panda-wall``) instead of the demo's block under it.
    """
    from pndmp_core.pndmp import PNDMP
    from pndmp_sim_bridge import GraspScene, SceneConfig, TaskFrame
    from pndmp_sim_bridge.demos.obstacle import (SAFETY_MARGIN, reach_demonstrations,
                                                 reach_executor, reach_model_kwargs,
                                                 reach_obstacle_box, reach_task,
                                                 reach_wall_box)

    cfg = SceneConfig()
    for seed in seeds:
        demos = reach_demonstrations(n_demos, seed, cfg)
        fdemos = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in demos]
        kw = reach_model_kwargs(seed)

        def make_model(lam, _kw=kw, _demos=fdemos, **overrides):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return PNDMP(negative_weight=lam, **{**_kw, **overrides}).fit(_demos)

        start_w, goal_w = reach_task(cfg)
        frame = TaskFrame(start_w, goal_w)
        base = make_model(0.0)
        place = reach_wall_box if wall else reach_obstacle_box
        half, center = place(base, start_w, goal_w, obstacle_at)
        start, goal = frame.to_task(start_w), frame.to_task(goal_w)
        plain_w = frame.to_world(base.generate(start, goal).position)
        scene = GraspScene(seed, with_bottle=False, obstacles=[(half, center)])
        executor = reach_executor(scene, goal_w, frame)
        yield ObstacleCase(
            scenario="panda-wall" if wall else "panda-reach", name=f"seed {seed}",
            positives=fdemos, start=start,
            goal=goal, negative_weight=0.6, n_components=kw["n_components"],
            make_model=make_model, make_executor=lambda _ex=executor: _ex,
            span=_box_span(half, center, frame.to_task, start, goal, SAFETY_MARGIN),
            oracle_point=frame.to_task(_box_face_point(half, center, plain_w)),
            shape=_box_shape(half, center, frame.to_task, view=(0, 2)), unit="m",
            meta=dict(seed=seed, half_extents=list(half), center=list(center),
                      safety_margin=SAFETY_MARGIN),
            close=scene.close, tlfsd_seed=seed, required_clearance=SAFETY_MARGIN)


def pillar_cases(seeds, *, depths=PILLAR_DEPTHS):
    """The integration test's pillar for each (seed, depth) (one PyBullet scene per case)."""
    from pndmp_core.pndmp import PNDMP
    from pndmp_sim_bridge.scenarios import (PILLAR_HALF, calibrate_pillar, pillar_arcs,
                                            pillar_executor, pillar_scene, pillar_task)

    cap = None
    for seed in seeds:
        for depth in depths:
            scene, cap = pillar_scene(cap)
            start, goal = pillar_task(cap)
            positives = pillar_arcs(start, goal, seed)
            params = dict(PILLAR_MODEL)

            def make_model(lam, _pos=positives, **overrides):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    return PNDMP(negative_weight=lam, **{**params, **overrides}).fit(_pos)

            plan = make_model(0.0).generate(start, goal)
            try:
                center, clearance = calibrate_pillar(scene, cap, plan.t, plan.position, depth)
            except RuntimeError:
                scene.close()
                raise
            half = np.asarray(PILLAR_HALF)
            yield ObstacleCase(
                scenario="pillar", name=f"seed {seed}, {1e3 * depth:g} mm", positives=positives,
                start=start, goal=goal, negative_weight=0.5, n_components=4,
                make_model=make_model,
                make_executor=lambda _ex=pillar_executor(scene): _ex,
                span=_box_span(half, center, lambda p: p, start, goal, 0.0),
                oracle_point=_box_face_point(half, center, np.asarray(plan.position)),
                shape=_box_shape(half, center, lambda p: p, view=(0, 1)), unit="m",
                meta=dict(seed=seed, depth=depth, center=center.tolist(),
                          calibrated_clearance=clearance),
                close=scene.close, tlfsd_seed=0)


def case_specs(scenario, seed=0, *, quick=False):
    """Picklable specs of a scenario's cases (``build_case(spec)`` builds one), in order.

    Seeds: ``obstacle2d`` uses ``seed``; the graded suite ``seed + (0, 1, 2)``; the Panda
    reach ``seed + (0, ..., 4)``; the pillar ``seed + (0, 1, 2)``. ``quick``: the first
    obstacle2d case, one graded seed at the smallest and largest depth, one reach seed, one
    pillar case at 3 mm.
    """
    n_seeds = 1 if quick else None
    if scenario == "obstacle2d":
        return [(scenario, seed, k) for k in range(1 if quick else len(OBSTACLE2D_CASES))]
    if scenario.startswith("graded2d-"):
        fractions = (GRADED_FRACTIONS[0], GRADED_FRACTIONS[-1]) if quick else GRADED_FRACTIONS
        return [(scenario, seed + k, f) for k in range(n_seeds or 3) for f in fractions]
    if scenario.startswith("box2d-"):
        if quick:
            return [(scenario, seed, (BOX_WIDTHS[1], f))
                    for f in (BOX_FRACTIONS[0], BOX_FRACTIONS[-1])]
        return [(scenario, seed + k, (w, f)) for k in range(3) for w in BOX_WIDTHS
                for f in BOX_FRACTIONS]
    if scenario in ("panda-reach", "panda-wall"):
        return [(scenario, seed + k, None) for k in range(n_seeds or 5)]
    if scenario == "pillar":
        depths = PILLAR_DEPTHS[:1] if quick else PILLAR_DEPTHS
        return [(scenario, seed + k, d) for k in range(n_seeds or 3) for d in depths]
    raise ValueError(f"scenario must be one of {', '.join(SCENARIOS)}, got {scenario!r}.")


def build_case(spec, *, n_components_2d=8):
    """The :class:`ObstacleCase` of a spec from :func:`case_specs` (close it when done)."""
    scenario, seed, param = spec
    if scenario == "obstacle2d":
        return next(obstacle2d_cases(seed, cases=OBSTACLE2D_CASES[param:param + 1],
                                     n_components=n_components_2d))
    if scenario.startswith("graded2d-"):
        return next(graded_cases([seed], fractions=(param,), sides=(scenario.split("-")[1],),
                                 n_components=n_components_2d))
    if scenario.startswith("box2d-"):
        return next(box_cases([seed], widths=(param[0],), fractions=(param[1],),
                              sides=(scenario.split("-")[1],), n_components=n_components_2d))
    if scenario in ("panda-reach", "panda-wall"):
        return next(panda_reach_cases([seed], wall=scenario == "panda-wall"))
    if scenario == "pillar":
        return next(pillar_cases([seed], depths=(param,)))
    raise ValueError(f"scenario must be one of {', '.join(SCENARIOS)}, got {scenario!r}.")


def build_cases(scenario, seed=0, *, quick=False, n_components_2d=8):
    """The cases of one scenario, built one at a time (a generator; close each one)."""
    for spec in case_specs(scenario, seed, quick=quick):
        yield build_case(spec, n_components_2d=n_components_2d)
