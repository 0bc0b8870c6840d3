"""Inverse kinematics along a path of poses: damped least squares, warm-started, in limits.

One step at joint vector ``q`` toward the target pose is the damped least-squares step

    dq = J^T (J J^T + lambda^2 I)^-1 e,    lambda^2 = damping^2 + |e|^2,

with ``e = [p_target - p(q); log(R_target R(q)^T)]`` (m; rad) and ``J`` the geometric Jacobian
at the tip (base frame): Levenberg-Marquardt's damping, large far from the target (a short
safe step) and small at it (Newton's quadratic convergence). ``q + dq`` is clipped into the
joint limits; a joint held at its limit by the clip leaves the next step's Jacobian (the other
joints take up its part).

A path is solved in two passes. The sequential pass walks the waypoints from the given current
joint state: each waypoint starts from the previous waypoint's answer and takes steps until it
is within ``predict_tolerance`` times the tolerances (one step on a smooth path), reusing the
damped pseudo-inverse of an earlier waypoint while its steps land there (the chord method;
refreshed at the current joints when a step falls short or a joint reaches a limit). The
polishing pass then runs full steps (a fresh Jacobian each) on every waypoint still outside the
tolerances, all of them at once (one batched step per iteration), until every waypoint is in
or ``max_iter`` steps were taken on it. Each waypoint's answer thus descends from its
predecessor's: the joint path stays on one branch of the redundant arm's solutions.
"""
from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from scipy.linalg import lapack

from pndmp_core.validation import check_array, check_scalar

from ._rotations import _rotation_log_one, quaternion_to_matrix, rotation_log
from ._velocity import joint_velocities

__all__ = ["JointPath", "UnreachableWaypointError", "solve_path"]


@dataclasses.dataclass
class JointPath:
    """A solved joint path.

    Attributes
    ----------
    joint_names : tuple of str
        Column order of ``positions`` and ``velocities``.
    positions : ndarray of shape (n_waypoints, n_joints)
        Joint positions, rad (m for prismatic joints), within the joint limits.
    velocities : ndarray of shape (n_waypoints, n_joints) or None
        Joint velocities at the waypoint times (rad/s), the derivative of the cubic spline
        through ``positions`` (continuous, with continuous accelerations); None without times.
    times : ndarray of shape (n_waypoints,) or None
        Waypoint times, s.
    position_error : ndarray of shape (n_waypoints,)
        Distance of the reached tip position from the target, m.
    orientation_error : ndarray of shape (n_waypoints,)
        Angle between the reached and the target orientation, rad.
    n_iter : ndarray of shape (n_waypoints,)
        Damped least-squares steps taken on each waypoint.
    reached : ndarray of shape (n_waypoints,) of bool
        Waypoints within both tolerances.
    """

    joint_names: tuple
    positions: np.ndarray
    velocities: np.ndarray | None
    times: np.ndarray | None
    position_error: np.ndarray
    orientation_error: np.ndarray
    n_iter: np.ndarray
    reached: np.ndarray

    @property
    def success(self):
        """Every waypoint reached."""
        return bool(np.all(self.reached))


class UnreachableWaypointError(ValueError):
    """No joint vector within the limits puts the tip on a waypoint (within the tolerances).

    Attributes
    ----------
    index : int
        The first unreachable waypoint.
    target_position : ndarray of shape (3,)
        Its position, m.
    target_orientation : ndarray of shape (4,)
        Its orientation (x, y, z, w).
    position_error : float
        Distance of the best answer found from the target, m.
    orientation_error : float
        Angle of the best answer found from the target, rad.
    unreachable : ndarray of int
        Every waypoint outside the tolerances.
    result : JointPath
        The path as solved (``result.reached`` marks the waypoints within the tolerances).
    """

    def __init__(self, message, *, index, target_position, target_orientation, position_error,
                 orientation_error, unreachable, result):
        super().__init__(message)
        self.index = index
        self.target_position = target_position
        self.target_orientation = target_orientation
        self.position_error = position_error
        self.orientation_error = orientation_error
        self.unreachable = unreachable
        self.result = result


def _check_poses(positions, orientations):
    positions = check_array(positions, "positions", ndim=2)
    if positions.shape[1] != 3:
        raise ValueError(f"positions must have shape (n_waypoints, 3) (x, y, z in m), got "
                         f"shape {positions.shape}.")
    n = positions.shape[0]
    orientations = np.asarray(orientations, dtype=float)
    if orientations.shape == (4,):
        orientations = np.broadcast_to(orientations, (n, 4))
    if orientations.shape != (n, 4):
        raise ValueError(f"orientations must have shape ({n}, 4) (one quaternion x, y, z, w "
                         f"per waypoint) or (4,) (one for all), got shape {orientations.shape}.")
    if not np.all(np.isfinite(orientations)):
        raise ValueError("orientations must contain only finite values.")
    norms = np.linalg.norm(orientations, axis=1)
    if np.any(norms < 1e-6):
        k = int(np.argmax(norms < 1e-6))
        raise ValueError(f"orientations must be non-zero quaternions (x, y, z, w); waypoint {k} "
                         f"is {orientations[k].tolist()}.")
    return positions, orientations / norms[:, None]


class _Solver:
    """The damped least-squares step of one chain and one set of settings (chain order)."""

    def __init__(self, chain, damping, max_step):
        self.chain = chain
        self.lower = chain._to_chain(chain.lower)
        self.upper = chain._to_chain(chain.upper)
        self.damping2 = damping * damping
        self.max_step = max_step

    def error(self, q, p_target, R_target):
        """Pose error e (..., 6) at q, and the frames and tip pose used."""
        frames, tip = self.chain._frames(q)
        e = np.empty(q.shape[:-1] + (6,))
        e[..., :3] = p_target - tip[..., :3, 3]
        e[..., 3:] = rotation_log(R_target @ tip[..., :3, :3].swapaxes(-1, -2))
        return e, frames, tip

    def step(self, q, e, frames, tip, free):
        """q after one step (clipped), and the joints now held at a limit (bool, like q)."""
        J = self.chain._jacobian(frames, tip) * free[..., None, :]
        lam2 = self.damping2 + np.sum(e * e, axis=-1)
        A = J @ J.swapaxes(-1, -2)
        idx = np.arange(6)
        A[..., idx, idx] += lam2[..., None]
        dq = (J.swapaxes(-1, -2) @ np.linalg.solve(A, e[..., None]))[..., 0]
        big = np.max(np.abs(dq), axis=-1, keepdims=True)
        if np.any(big > self.max_step):
            dq = dq * np.minimum(1.0, self.max_step / np.maximum(big, 1e-300))
        new = q + dq
        held = (new < self.lower) | (new > self.upper)
        return np.clip(new, self.lower, self.upper), held

    def sequential(self, q, positions, R_target, loose_p, loose_r, max_iter, Q, n_iter):
        """The sequential pass (one waypoint after the other; fills Q and n_iter).

        The step of :meth:`step` for one joint vector, with the damped pseudo-inverse
        ``J^T (J J^T + lambda^2 I)^-1`` kept from waypoint to waypoint while its steps land
        within the loose tolerances (the chord method: the Jacobian moves little between
        neighbouring waypoints); a step that does not, or a joint reaching a limit, refreshes
        it at the current joints. Each waypoint thus costs one forward kinematics and one
        matrix-vector product; the polishing pass takes every waypoint the rest of the way
        with fresh Jacobians.
        """
        chain, lower, upper = self.chain, self.lower, self.upper
        loose_p2, loose_r2 = loose_p * loose_p, loose_r * loose_r
        damping2, max_step = self.damping2, self.max_step
        held = None
        pinv = None
        tip = chain._tip_pose(q)
        e = np.empty(6)
        for k in range(positions.shape[0]):
            p_k, R_k = positions[k], R_target[k]
            steps = 0
            while True:
                e[:3] = p_k - tip[:3, 3]
                e[3:] = _rotation_log_one(R_k.dot(tip[:3, :3].T))
                ex, ey, ez, rx, ry, rz = e.tolist()
                err_p, err_r = ex * ex + ey * ey + ez * ez, rx * rx + ry * ry + rz * rz
                if (err_p <= loose_p2 and err_r <= loose_r2) or steps >= max_iter:
                    break
                if pinv is None or steps:        # none yet, or its last step fell short
                    frames, tip = chain._frames(q)
                    J = chain._jacobian_one(frames, tip)
                    if held is not None:
                        J[:, held] = 0.0
                    A = J.dot(J.T)
                    A.flat[::7] += damping2 + err_p + err_r
                    pinv = lapack.dposv(A, J)[1].T        # J^T A^-1, (n_joints, 6)
                dq = pinv.dot(e)
                big = max(dq.max(), -dq.min())
                if big > max_step:
                    dq *= max_step / big
                q = q + dq
                out = (q < lower) | (q > upper)
                if out.any():
                    q = np.minimum(np.maximum(q, lower), upper)
                    held, pinv = out, None
                elif held is not None:
                    held, pinv = None, None
                tip = chain._tip_pose(q)
                steps += 1
            Q[k] = q
            n_iter[k] = steps


def _within(e, tol_p, tol_r):
    """(position error, orientation error, both within) of pose errors e (..., 6)."""
    ep = np.linalg.norm(e[..., :3], axis=-1)
    er = np.linalg.norm(e[..., 3:], axis=-1)
    return ep, er, (ep <= tol_p) & (er <= tol_r)


def solve_path(chain, positions, orientations, initial, *, times=None,
               position_tolerance=1e-5, orientation_tolerance=1e-4, max_iter=100,
               damping=1e-3, max_step=0.5, warm_start=True, predict_tolerance=10.0,
               raise_unreachable=True, bc_type="not-a-knot"):
    """Joint path that puts the chain's tip on each pose of a path.

    Parameters
    ----------
    chain : KinematicChain
    positions : array-like of shape (n_waypoints, 3)
        Target tip positions in the base frame, m.
    orientations : array-like of shape (n_waypoints, 4) or (4,)
        Target tip orientations, quaternions (x, y, z, w) (normalised here); one quaternion is
        used for every waypoint.
    initial : array-like of shape (n_joints,), or a pair (names, positions)
        The current joint state, in :attr:`KinematicChain.joint_names` order, or as the names
        and positions of a ``sensor_msgs/JointState`` (other joints ignored). It is clipped
        into the limits. The first waypoint starts from it.
    times : array-like of shape (n_waypoints,), optional
        Strictly increasing waypoint times (s); when given, the joint velocities are
        computed (see :func:`joint_velocities`).
    position_tolerance : float, default=1e-5
        A waypoint is reached when the tip is within this distance of it, m.
    orientation_tolerance : float, default=1e-4
        ... and within this angle, rad (1e-4 rad = 0.0057 deg).
    max_iter : int, default=100
        Steps allowed per waypoint.
    damping : float, default=1e-3
        The damping floor ``lambda`` (m, rad); the damping grows with the error.
    max_step : float, default=0.5
        Largest joint change of one step, rad (or m).
    warm_start : bool, default=True
        Start each waypoint from the previous waypoint's answer (the sequential pass). False
        starts every waypoint from ``initial`` (no sequential pass; for comparison, and for
        scattered poses that are no path).
    predict_tolerance : float, default=10.0
        The sequential pass hands a waypoint on once within this multiple of the tolerances.
    raise_unreachable : bool, default=True
        Raise :class:`UnreachableWaypointError` when a waypoint stays outside the tolerances;
        False returns the path with ``reached`` marking them.
    bc_type : str, default="not-a-knot"
        Boundary condition of the velocity spline (``"clamped"``: zero end velocities).

    Returns
    -------
    JointPath

    Raises
    ------
    UnreachableWaypointError
        A waypoint outside the tolerances after ``max_iter`` steps; the message names the first
        (index, target, residual in mm and degrees).
    ValueError, TypeError
        Malformed inputs (shapes, non-finite values, zero quaternions, unordered times).
    """
    if chain.n_joints == 0:
        raise ValueError(f"the chain from '{chain.base_link}' to '{chain.tip_link}' has no "
                         "movable joint: there is nothing to solve.")
    positions, orientations = _check_poses(positions, orientations)
    n = positions.shape[0]
    for value, name in ((position_tolerance, "position_tolerance"),
                        (orientation_tolerance, "orientation_tolerance"),
                        (max_step, "max_step")):
        check_scalar(value, name, low=0.0, low_closed=False)
    check_scalar(damping, "damping", low=0.0)
    check_scalar(predict_tolerance, "predict_tolerance", low=1.0)
    check_scalar(max_iter, "max_iter", kind=numbers.Integral, low=1)
    if not isinstance(warm_start, bool):
        raise TypeError(f"warm_start must be a bool, got {warm_start!r}.")
    if isinstance(initial, tuple) and len(initial) == 2 and not np.isscalar(initial[0]):
        q0 = chain.joint_vector(*initial)
    else:
        q0 = np.asarray(initial, dtype=float)
        if q0.shape != (chain.n_joints,):
            raise ValueError(
                f"initial must be the current joint vector of shape ({chain.n_joints},) "
                f"({', '.join(chain.joint_names)}) or a pair (names, positions), got shape "
                f"{q0.shape}.")
        if not np.all(np.isfinite(q0)):
            raise ValueError("initial must contain only finite values.")
    if times is not None:
        times = check_array(times, "times", ndim=1)
        if times.shape[0] != n:
            raise ValueError(f"times must have one entry per waypoint ({n}), got "
                             f"{times.shape[0]}.")
        if n > 1 and np.any(np.diff(times) <= 0):
            k = int(np.argmax(np.diff(times) <= 0))
            raise ValueError(f"times must be strictly increasing, got times[{k}] = {times[k]} "
                             f"and times[{k + 1}] = {times[k + 1]}.")

    solver = _Solver(chain, float(damping), float(max_step))
    R_target = quaternion_to_matrix(orientations)
    q = np.clip(chain._to_chain(q0), solver.lower, solver.upper)
    Q = np.empty((n, chain.n_joints))
    n_iter = np.zeros(n, dtype=int)
    tol_p, tol_r = float(position_tolerance), float(orientation_tolerance)
    if warm_start:
        solver.sequential(q, positions, R_target, tol_p * predict_tolerance,
                          tol_r * predict_tolerance, max_iter, Q, n_iter)
    else:
        Q[:] = q
    # the polishing pass: every waypoint outside the tolerances, one batched step at a time
    E, frames, tip = solver.error(Q, positions, R_target)
    ep, er, ok = _within(E, tol_p, tol_r)
    free = np.ones_like(Q)
    active = np.flatnonzero(~ok)
    while active.size:
        active = active[n_iter[active] < max_iter]
        if not active.size:
            break
        Q[active], held = solver.step(Q[active], E[active], frames[active], tip[active],
                                      free[active])
        free[active] = 1.0 - held
        n_iter[active] += 1
        E[active], frames[active], tip[active] = solver.error(
            Q[active], positions[active], R_target[active])
        ep[active], er[active], ok[active] = _within(E[active], tol_p, tol_r)
        active = active[~ok[active]]

    joints = chain._to_user(Q)
    velocities = None if times is None else joint_velocities(times, joints, bc_type=bc_type)
    result = JointPath(tuple(chain.joint_names), joints, velocities, times, ep, er, n_iter, ok)
    if raise_unreachable and not ok.all():
        bad = np.flatnonzero(~ok)
        k = int(bad[0])
        more = f" ({bad.size} of the {n} waypoints miss; this is the first)" if bad.size > 1 \
            else ""
        raise UnreachableWaypointError(
            f"waypoint {k} of {n} is unreachable{more}: target position "
            f"{np.array2string(positions[k], precision=4)} m, orientation "
            f"{np.array2string(orientations[k], precision=4)} (x, y, z, w); the closest joint "
            f"vector found within the joint limits misses it by {ep[k] * 1e3:.3f} mm and "
            f"{math.degrees(er[k]):.3f} deg after {n_iter[k]} steps (allowed: "
            f"{tol_p * 1e3:g} mm and {math.degrees(tol_r):.4g} deg). Move the waypoint into "
            "the workspace, or pass larger position_tolerance / orientation_tolerance, or "
            "raise_unreachable=False to get the path with `reached` marking the misses.",
            index=k, target_position=positions[k].copy(),
            target_orientation=orientations[k].copy(), position_error=float(ep[k]),
            orientation_error=float(er[k]), unreachable=bad, result=result)
    return result
