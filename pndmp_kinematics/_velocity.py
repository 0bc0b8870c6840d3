"""Joint velocities of a joint path at its waypoint times: the derivative of a cubic spline."""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from pndmp_core.validation import check_array, check_option

__all__ = ["joint_velocities"]

_BC_TYPES = ("not-a-knot", "clamped", "natural")


def joint_velocities(times, positions, *, bc_type="not-a-knot"):
    """Joint velocities at the waypoint times, continuous in time.

    The velocities are those of the cubic spline through the waypoints (twice continuously
    differentiable: velocities and accelerations have no jumps), so that a controller
    interpolating ``(times, positions, velocities)`` follows one smooth motion.

    Parameters
    ----------
    times : array-like of shape (n_waypoints,)
        Strictly increasing times, s.
    positions : array-like of shape (n_waypoints, n_joints)
        Joint positions, rad (or m).
    bc_type : {"not-a-knot", "clamped", "natural"}, default="not-a-knot"
        The spline's end conditions: ``"clamped"`` makes the first and last velocities zero
        (a motion from rest to rest), ``"natural"`` zero end accelerations.

    Returns
    -------
    ndarray of shape (n_waypoints, n_joints)
        rad/s (or m/s). One waypoint gives zeros; two give the straight line's velocity
        (``"not-a-knot"``).
    """
    check_option(bc_type, "bc_type", _BC_TYPES)
    times = check_array(times, "times", ndim=1)
    positions = check_array(positions, "positions", ndim=2)
    n = times.shape[0]
    if positions.shape[0] != n:
        raise ValueError(f"positions must have one row per time ({n}), got "
                         f"{positions.shape[0]}.")
    if n > 1 and np.any(np.diff(times) <= 0):
        k = int(np.argmax(np.diff(times) <= 0))
        raise ValueError(f"times must be strictly increasing, got times[{k}] = {times[k]} and "
                         f"times[{k + 1}] = {times[k + 1]}.")
    if n == 1:
        return np.zeros_like(positions)
    if n == 2 and bc_type == "not-a-knot":
        return np.repeat((positions[1:] - positions[:1]) / (times[1] - times[0]), 2, axis=0)
    return CubicSpline(times, positions, axis=0, bc_type=bc_type)(times, 1)
