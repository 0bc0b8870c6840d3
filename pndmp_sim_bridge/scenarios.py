"""Reusable obstacle scenarios on the simulated Panda: the integration test's pillar.

The pillar scenario of ``test/ros_logic/test_ros_integration.py``, without ROS: an operator
moves the hand ``PILLAR_SPAN`` in -x, ``PILLAR_HEIGHT`` above the bottle's cap, always on the
+y side of where an unmodelled pillar (half extents ``PILLAR_HALF``, centre height
``PILLAR_Z``) stands at mid-span beside the straight line, on the inside of the arcs; the
pillar is moved along y until a given plan penetrates it by a given depth (Newton steps on
the kinematic rollout's clearance, as the test does). Lengths in m, times in s, world frame.
"""
from __future__ import annotations

import numpy as np

from ._bridge import PandaExecutor, SimBridgeCore
from ._scene import GraspScene

__all__ = ["PILLAR_HALF", "PILLAR_HEIGHT", "PILLAR_SPAN", "PILLAR_Y0", "PILLAR_Z",
           "pillar_arcs", "pillar_task", "pillar_scene", "place_pillar", "calibrate_pillar",
           "pillar_executor", "plot_pillar_runs"]

PILLAR_HEIGHT = 0.14      # m above the cap: where the motion starts
PILLAR_SPAN = 0.30        # m travelled in -x
PILLAR_HALF = (0.03, 0.02, 0.10)   # m, half extents of the pillar
PILLAR_Z = 0.30           # m, centre height: it spans the hand's height
PILLAR_Y0 = -0.06         # m from the straight line: where the calibration starts


def pillar_arcs(start, goal, seed, n_demos=6, n=100, duration=2.0):
    """The operator's arcs, all passing on the +y side: widths 9-13 cm, heights 1-4 cm.

    Parameters
    ----------
    start, goal : array-like of shape (3,)
        World start and goal, m.
    seed : int
        Seeds the arcs (``numpy.random.default_rng(seed)``, as the integration test).
    n_demos, n : int
        Number of demonstrations and samples per demonstration.
    duration : float
        Seconds.

    Returns
    -------
    list of (times (n,), positions (n, 3))
    """
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, n)
    s = t / duration
    u = s**3 * (10 - 15 * s + 6 * s**2)
    out = []
    for _ in range(n_demos):
        width, height = rng.uniform(0.09, 0.13), rng.uniform(0.01, 0.04)
        p = start + (goal - start) * u[:, None]
        p[:, 1] += width * np.sin(np.pi * u)
        p[:, 2] += height * np.sin(np.pi * u)
        out.append((t, p))
    return out


def pillar_task(cap):
    """World start and goal (3,): ``PILLAR_HEIGHT`` above the cap's top ``cap`` (3,), -x."""
    start = np.asarray(cap, float) + np.array([0.0, 0.0, PILLAR_HEIGHT])
    return start, start + np.array([-PILLAR_SPAN, 0.0, 0.0])


def pillar_scene(cap=None, gui=False):
    """The grasp scene (bottle seed 0) with the pillar beside the line at ``PILLAR_Y0``.

    Parameters
    ----------
    cap : array-like of shape (3,), optional
        The cap's top centre; measured on a probe scene when None.
    gui : bool, default=False

    Returns
    -------
    scene : GraspScene
    cap : ndarray of shape (3,)
    """
    if cap is None:
        probe = GraspScene(seed=0)
        try:
            cap = probe.cap_top_center()
        finally:
            probe.close()
    cap = np.asarray(cap, float)
    pillar = (cap[0] - PILLAR_SPAN / 2, cap[1] + PILLAR_Y0, PILLAR_Z)
    return GraspScene(seed=0, gui=gui, obstacles=[(PILLAR_HALF, pillar)]), cap


def place_pillar(scene, cap, y):
    """Move the pillar to ``y`` (m) from the cap's y; returns its centre (3,)."""
    center = np.array([cap[0] - PILLAR_SPAN / 2, cap[1] + y, PILLAR_Z])
    scene.client.resetBasePositionAndOrientation(scene.obstacle_ids[0], tuple(center),
                                                 (0.0, 0.0, 0.0, 1.0))
    return center


def calibrate_pillar(scene, cap, times, positions, depth, *, tol=2e-5, max_steps=30):
    """Move the pillar along y until the path penetrates it by ``depth`` (m).

    The kinematic rollout's clearance falls one for one as the pillar moves to +y, towards
    the hand: Newton steps from ``PILLAR_Y0``.

    Parameters
    ----------
    scene : GraspScene
        From :func:`pillar_scene`.
    cap : ndarray of shape (3,)
    times : array-like of shape (n,)
    positions : array-like of shape (n, 3)
        The path (world, m), played from the rest pose (``scene.reset_robot()``).
    depth : float
        Wanted penetration (> 0), m.

    Returns
    -------
    center : ndarray of shape (3,)
        The pillar's centre.
    clearance : float
        The path's minimum clearance there (about ``-depth``), m.

    Raises
    ------
    RuntimeError
        When the steps do not converge.
    """
    bridge = SimBridgeCore(scene)
    y = PILLAR_Y0
    clearance = float("nan")
    for _ in range(max_steps):
        center = place_pillar(scene, cap, y)
        scene.reset_robot()
        clearance = bridge.execute(times, positions).min_clearance
        if abs(clearance + depth) < tol:
            return center, float(clearance)
        y += clearance + depth
    raise RuntimeError(f"pillar calibration must converge within {max_steps} steps, got "
                       f"clearance {clearance} for depth {depth}.")


def pillar_executor(scene, *, push=0.5, window=30):
    """The DAgger executor of the pillar: rest pose, kinematic playback, no safety margin.

    ``push`` and ``window`` are the demo collector's defaults; ``min_push=0`` (the collector
    takes the contacts' depths as they are).
    """
    return PandaExecutor(SimBridgeCore(scene), prepare=lambda br, plan: scene.reset_robot(),
                         push=push, window=window, min_push=0.0)


def plot_pillar_runs(path, demos, plans, collided, center, title=None):
    """Top and side views of a pillar run: demonstrations, each plan, the pillar; a PNG.

    Parameters
    ----------
    path : path-like
        The PNG to write.
    demos : list of (times (n,), positions (n, 3))
    plans : list of ndarray of shape (m, 3)
        Each cycle's plan, world m.
    collided : list of bool
        Whether each plan's rollout collided (red) or not (green).
    center : array-like of shape (3,)
        The pillar's centre (half extents :data:`PILLAR_HALF`).
    title : str, optional

    Returns
    -------
    str
        ``path``. Raises ImportError without matplotlib.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (i, j), names in ((axes[0], (0, 1), ("x", "y")), (axes[1], (0, 2), ("x", "z"))):
        for k, (_, p) in enumerate(demos):
            ax.plot(p[:, i], p[:, j], color="0.6", lw=1,
                    label="demonstrations" if k == 0 else None)
        for k, (plan, hit) in enumerate(zip(plans, collided)):
            ax.plot(plan[:, i], plan[:, j], color="tab:red" if hit else "tab:green", lw=2,
                    alpha=0.4 + 0.6 * (k + 1) / len(plans),
                    label=f"plan {k + 1} ({'collided' if hit else 'clear'})")
        ax.add_patch(Rectangle((center[i] - PILLAR_HALF[i], center[j] - PILLAR_HALF[j]),
                               2 * PILLAR_HALF[i], 2 * PILLAR_HALF[j], color="tab:blue",
                               alpha=0.3, label="pillar (unmodelled)"))
        ax.set_xlabel(f"{names[0]} [m]")
        ax.set_ylabel(f"{names[1]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].set_title("top view")
    axes[1].set_title("side view")
    axes[1].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)
