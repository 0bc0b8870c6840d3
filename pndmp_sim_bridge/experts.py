"""Reproducible expert demonstrations for the grasp scene (grasp-target paths, m, s).

*Transfer* (bottle held, from the grasp point over cell A to the place point over cell B):
lift, carry, lower, the way a person would do it: the carry starts as soon as the room the
bottle has in its cell allows (a few millimetres from the walls, as a human's would be), passes
through a via point beside the straight line, and reaches the target cell just before the bottle
is lowered in. The lift height, the timing of the phases, the margin
and the via point vary with the seed; every phase uses a minimum-jerk profile, so the paths are
smooth and start and end at rest.

*Approach* (fingers open, from the home pose to the grasp point over the bottle): move over the
bottle at a varied height while descending, then come straight down onto it.

Each demonstration is ``(times (n_points,), positions (n_points, 3))``.
"""
from __future__ import annotations

import numpy as np

from pndmp_core.validation import check_random_state

from ._scene import SceneConfig

__all__ = ["HOME_POSITION", "grasp_point", "place_point", "expert_transfer", "expert_approach",
           "transfer_demonstrations", "approach_demonstrations"]

#: Grasp-target position of the home configuration (``_scene.REST_POSE``), m.
HOME_POSITION = np.array([0.3, 0.0, 0.45])

#: The bottle is released this far above the table (m): it is placed, not pushed into it.
PLACE_CLEARANCE = 0.005


def _min_jerk(u):
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def grasp_point(xy, config=None):
    """Grasp-target position (3,) for a bottle standing at ``xy`` (m)."""
    cfg = config or SceneConfig()
    return np.array([xy[0], xy[1], cfg.grasp_height])


def place_point(xy, config=None):
    """Grasp-target position (3,) that holds the bottle just above the table at ``xy``."""
    cfg = config or SceneConfig()
    return np.array([xy[0], xy[1], cfg.grasp_height + PLACE_CLEARANCE])


def _inside(xy, center, half):
    """True where the points (n, 2) lie in the square ``center +- half``."""
    return np.all(np.abs(xy - center) <= half, axis=-1)


def expert_transfer(start, goal, random_state=None, *, config=None, n_points=200,
                    duration=4.0):
    """One expert lift-carry-lower demonstration from ``start`` to ``goal``.

    The expert uses the room the bottle has in its cell: the carry may start while the bottle
    is still below the wall tops, as long as it stays ``h_margin`` (3 to 8 mm, drawn) inside
    its cell's walls until its bottom is ``v_margin`` (3 to 8 mm, drawn) above them; the
    earliest such start is found by bisection, and likewise the latest arrival over the target
    cell. So a bottle with more room in front of it leaves its cell earlier, as a person's
    would; the walls are vertical boxes and the carried bottle is the lowest part of the robot,
    so this 2-D check is exact for the scene's geometry.

    Parameters
    ----------
    start, goal : array-like of shape (3,)
        Grasp-target start (the grasp point) and goal (the place point), m, each over a cell.
    random_state : int, Generator or None
        Seeds the lift height (0.15 to 0.22 m above the start), the margins, the phase timing
        and the via point (up to 40 mm beside the straight line).
    config : SceneConfig, optional
    n_points : int, default=200
    duration : float, default=4.0
        Seconds.

    Returns
    -------
    times : ndarray of shape (n_points,)
    positions : ndarray of shape (n_points, 3)
    """
    cfg = config or SceneConfig()
    rng = check_random_state(random_state)
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    s = np.linspace(0.0, 1.0, n_points)
    top = max(start[2], goal[2]) + rng.uniform(0.15, 0.22)
    s_up = rng.uniform(0.28, 0.40)
    s_down = rng.uniform(0.60, 0.72)
    z = np.where(s < 0.5, start[2] + (top - start[2]) * _min_jerk(s / s_up),
                 top + (goal[2] - top) * _min_jerk((s - s_down) / (1.0 - s_down)))
    h_margin = rng.uniform(0.003, 0.008)
    v_margin = rng.uniform(0.003, 0.008)
    offset = rng.uniform(-0.04, 0.04)
    low = z - cfg.grasp_height < cfg.wall_height + v_margin      # bottle bottom below the tops
    low_start = low & (s < 0.5)
    low_end = low & (s >= 0.5)
    half = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius - h_margin
    c_start = cfg.cell_center(_cell_of(cfg, start))
    c_goal = cfg.cell_center(_cell_of(cfg, goal))
    d = goal[:2] - start[:2]
    length = np.linalg.norm(d)
    normal = np.array([-d[1], d[0]]) / length if length > 0 else np.zeros(2)

    def path(s_a, s_b):
        w = np.clip((s - s_a) / (s_b - s_a), 0.0, 1.0)
        bump = np.sin(np.pi * w) ** 2
        return start[:2] + d * _min_jerk(w)[:, None] + normal * offset * bump[:, None]

    def ok(s_a, s_b):
        xy = path(s_a, s_b)
        return (np.all(_inside(xy[low_start], c_start, half))
                and np.all(_inside(xy[low_end], c_goal, half)))

    s_a_safe = s[low_start].max() if low_start.any() else 0.0
    s_b_safe = s[low_end].min() if low_end.any() else 1.0
    s_a, s_b = _bisect(lambda a: ok(a, s_b_safe), s_a_safe, 0.0), s_b_safe
    s_b = _bisect(lambda b: ok(s_a, b), s_b, 1.0)
    return s * duration, np.column_stack([path(s_a, s_b), z])


def _bisect(feasible, safe, bold, n_iter=30):
    """The value nearest ``bold`` between ``safe`` (feasible) and ``bold`` that is feasible."""
    if feasible(bold):
        return bold
    for _ in range(n_iter):
        mid = 0.5 * (safe + bold)
        if feasible(mid):
            safe = mid
        else:
            bold = mid
    return safe


def _cell_of(cfg, point):
    rel = (np.asarray(point, float)[:2] - np.asarray(cfg.box_center)) / cfg.cell_size + 1.5
    row, col = np.clip(np.floor(rel).astype(int), 0, 2)
    return int(3 * row + col)


def expert_approach(start, goal, random_state=None, *, n_points=200, duration=3.0):
    """One expert approach: over the bottle while descending, then straight down.

    Parameters
    ----------
    start, goal : array-like of shape (3,)
        Home position and grasp point, m.
    random_state : int, Generator or None
        Seeds the pre-grasp height (40 to 90 mm above the grasp point) and the timing.

    Returns
    -------
    times : ndarray of shape (n_points,)
    positions : ndarray of shape (n_points, 3)
    """
    rng = check_random_state(random_state)
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    s = np.linspace(0.0, 1.0, n_points)
    s_over = rng.uniform(0.55, 0.7)
    pre = goal[2] + rng.uniform(0.04, 0.09)
    u = _min_jerk(s / s_over)
    xy = start[:2] + (goal[:2] - start[:2]) * u[:, None]
    z = np.where(s <= s_over, start[2] + (pre - start[2]) * _min_jerk(s / s_over),
                 pre + (goal[2] - pre) * _min_jerk((s - s_over) / (1.0 - s_over)))
    return s * duration, np.column_stack([xy, z])


def _cell_point(cfg, cell, rng, kind):
    reach = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius - cfg.bottle_margin
    xy = cfg.cell_center(cell) + rng.uniform(-reach, reach, 2)
    return grasp_point(xy, cfg) if kind == "grasp" else place_point(xy, cfg)


def transfer_demonstrations(n_demos=8, random_state=0, *, config=None, n_points=200,
                            duration=4.0):
    """``n_demos`` expert transfers between random pairs of distinct cells.

    Returns
    -------
    demos : list of (times (n_points,), positions (n_points, 3))
    pairs : list of (start_cell, goal_cell)
    """
    cfg = config or SceneConfig()
    rng = check_random_state(random_state)
    demos, pairs = [], []
    for _ in range(n_demos):
        a, b = rng.choice(9, size=2, replace=False)
        start = _cell_point(cfg, a, rng, "grasp")
        goal = _cell_point(cfg, b, rng, "place")
        demos.append(expert_transfer(start, goal, rng, config=cfg, n_points=n_points,
                                     duration=duration))
        pairs.append((int(a), int(b)))
    return demos, pairs


def approach_demonstrations(n_demos=6, random_state=0, *, config=None, n_points=200,
                            duration=3.0):
    """``n_demos`` expert approaches from the home pose to random cells.

    Returns
    -------
    demos : list of (times (n_points,), positions (n_points, 3))
    cells : list of int
    """
    cfg = config or SceneConfig()
    rng = check_random_state(random_state)
    demos, cells = [], []
    for _ in range(n_demos):
        cell = int(rng.integers(9))
        goal = _cell_point(cfg, cell, rng, "grasp")
        demos.append(expert_approach(HOME_POSITION, goal, rng, n_points=n_points,
                                     duration=duration))
        cells.append(cell)
    return demos, cells
