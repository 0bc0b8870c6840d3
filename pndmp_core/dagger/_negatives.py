"""Negatives built from failed rollouts (docs/method.md, section 7)."""
from __future__ import annotations

import numbers

import numpy as np

from ..validation import check_array, check_scalar


# --------------------------------------------------------------------------- negatives

def _raised_cosine(offsets, half_width):
    """Raised-cosine bump, 1 at offset 0, 0 at |offset| >= half_width (C1-smooth)."""
    u = np.clip(np.abs(offsets) / half_width, 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * u))


def informative_negative(planned, contacts, *, push=0.5, window=30, executed=None,
                         perpendicular=False):
    """Build the informative negative of a failed rollout (docs/method.md, 7.3).

    The path (``executed`` extended by ``planned`` from where it was cut, or ``planned``) is
    displaced toward the failure, into the obstacle along each contact normal (or only its part
    across the path, see ``perpendicular``), by ``push``
    times the contact depth, smoothly over a raised-cosine window of half-width ``window``
    samples around each contact; far from every contact the path is unchanged. Around several
    contacts the displacement vectors are averaged with the depth-weighted window weights
    ``w_c(i) depth_c`` (the deepest contacts, where the failure is, dominate the grazing ones
    around them) and scaled by the envelope ``1 - prod_c (1 - w_c(i))`` (1 at every contact,
    smooth, in [0, 1]):

        negative_i = base_i + push * env_i * sum_c w_c(i) depth_c^2 n_c / sum_c w_c(i) depth_c.

    Parameters
    ----------
    planned : array-like of shape (n, n_dims)
        The planned path (the rollout's own plan).
    contacts : sequence of Contact
        Contacts of the rollout (indices into the path). Must not be empty.
    push : float, default=0.5
        Displacement as a fraction of each contact's depth (> 0). Measured on the obstacle2d
        cases (lambda = 0.6, no covariance cap, negatives with their planned goal) over
        K in {6, 8, 10} x window in {30, 50}: push 0.5 solved 15 of 24 case runs, push 1.0
        solved 8 of 24 (it clears the obstacle but breaks the shape bound more often).
    window : int, default=30
        Half-width of the smooth window in samples (>= 1); a narrow window puts the negative's
        forces out of every mixture component's reach (method 7.3).
    executed : array-like of shape (n_exec, n_dims), optional
        The executed path when it differs from the plan (e.g. cut short at a collision); its
        samples replace the plan's first ``n_exec`` ones.
    perpendicular : bool, default=False
        Remove from each contact normal its component along the path (the unit tangent of
        the base path at the contact, central differences), so that a normal along the path
        displaces nothing: a displacement along the path only retimes it. Motivation: a
        kinematic rollout that passes *through* an obstacle (the Panda's fingers through a
        box in ``pndmp demo obstacle``) gets the penetration solver's exit direction, which
        near the faces the motion enters and leaves is along the motion (mean normal (0.46,
        0, -0.33) in the task frame, depths up to 55 mm for a 13 mm deficit); projected, every
        negative of that demo was displaced 8-9 mm straight into the box instead of up to
        15 mm along the track. Measured, it does not pay: that demo still fails (clearance
        -7 to -13 mm over 8 iterations, as without it), the obstacle2d experiment solves
        1 of 4 cases (informative) and 1 of 4 (density) against 3 and 4 of 4 with the normals
        as given, and the grasp demo's transfer clears at iteration 3 instead of 2. Hence
        off by default; kept as the measured variant.

    Returns
    -------
    negative : ndarray of shape (n, n_dims)
        A new array; the inputs are not modified.

    Raises
    ------
    ValueError
        For bad shapes, an empty contact list, or out-of-range parameters.
    """
    planned = check_array(planned, "planned", ndim=2, min_rows=2)
    n, n_dims = planned.shape
    check_scalar(push, "push", low=0.0, low_closed=False)
    check_scalar(window, "window", kind=numbers.Integral, low=1)
    contacts = list(contacts)
    if not contacts:
        raise ValueError("contacts must not be empty, got 0 contacts.")
    base = planned
    if executed is not None:
        executed = check_array(executed, "executed", ndim=2)
        if executed.shape[1] != n_dims or executed.shape[0] > n:
            raise ValueError(
                f"executed must have shape (n_exec <= {n}, {n_dims}), got {executed.shape}."
            )
        base = planned.copy()
        base[: executed.shape[0]] = executed
    index = np.array([c.index for c in contacts], dtype=float)
    if np.any(index < 0) or np.any(index >= n):
        raise ValueError(f"contact indices must be in [0, {n - 1}], got {index.tolist()}.")
    normals = np.array([np.asarray(c.normal, dtype=float) for c in contacts])
    if normals.shape != (len(contacts), n_dims):
        raise ValueError(
            f"contact normals must have shape ({n_dims},), got {normals.shape[1:]}."
        )
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    if np.any(norms <= 0):
        raise ValueError("contact normals must be non-zero vectors.")
    normals = normals / norms
    if perpendicular:
        tangent = np.gradient(base, axis=0)[index.astype(int)]
        tn = np.linalg.norm(tangent, axis=1, keepdims=True)
        tangent = np.divide(tangent, tn, out=np.zeros_like(tangent), where=tn > 0)
        normals = normals - np.sum(normals * tangent, axis=1, keepdims=True) * tangent
    depth = np.array([float(c.depth) for c in contacts])
    if np.any(depth < 0) or not np.all(np.isfinite(depth)):
        raise ValueError(f"contact depths must be finite and >= 0, got {depth.tolist()}.")
    # (n, n_contacts) window weights; the average is depth-weighted so that the deepest
    # contacts (where the failure is) set the displacement, not the grazing ones around them
    w = _raised_cosine(np.arange(n)[:, None] - index[None, :], float(window))
    wd = w * depth[None, :]
    total = wd.sum(axis=1)
    vec = (wd @ (depth[:, None] * normals)) / np.where(total > 0, total, 1.0)[:, None]
    envelope = 1.0 - np.prod(1.0 - w, axis=1)
    return base + push * envelope[:, None] * vec
