"""Stored contacts as constraints on another request's plan (the plan service's guard).

The DAgger loop keeps a failure's contacts as constraints on *its* task's lambda = 0 plan
(:class:`Constraints`: a sample index, a reference point, an away direction, a need). A plan
service answers other requests (another start, another goal) with the same model, so each
stored contact is carried over to the request's own lambda = 0 plan ``p0``: the sample of
``p0`` nearest to where the tip was when the robot touched the obstacle stands for it, and the
need grows or shrinks with how much deeper or shallower that sample sits along the contact's
normal. A contact farther than ``radius`` from ``p0`` does not constrain the request (another
task, elsewhere: its plan stays the lambda = 0 plan), and neither does one the request
already clears by the margin.
"""
from __future__ import annotations

import numpy as np

from ._guard import Constraints

__all__ = ["StoredContacts", "constraints_for_plan"]


class StoredContacts:
    """Contacts of failed rollouts, in the world: where the tip was, the normal, the depth.

    Parameters
    ----------
    tips : array-like of shape (n_contacts, n_dims)
        The tip's position (the rollout sample) at each contact, m.
    normals : array-like of shape (n_contacts, n_dims)
        Unit contact normals, from the robot into the obstacle.
    depths : array-like of shape (n_contacts,)
        Penetration depths (>= 0), m.
    margin : float, default=0.0
        Clearance wanted beyond the surface, m.
    """

    def __init__(self, tips, normals, depths, margin=0.0):
        tips = np.asarray(tips, float)
        self.tips = tips.reshape(len(depths), tips.shape[-1] if tips.ndim == 2 else -1)
        normals = np.asarray(normals, float).reshape(self.tips.shape)
        norms = np.linalg.norm(normals, axis=1, keepdims=True)
        if np.any(norms == 0) or not np.all(np.isfinite(normals)):
            raise ValueError("contact normals must be finite and non-zero.")
        self.normals = normals / norms
        self.depths = np.asarray(depths, float)
        if self.depths.shape != (len(self.tips),) or np.any(self.depths < 0):
            raise ValueError(f"depths must be non-negative with shape ({len(self.tips)},), "
                             f"got {self.depths.shape}.")
        self.margin = float(margin)

    def __len__(self):
        return len(self.depths)

    def to_json(self):
        """A JSON-able dict (the ``constraints`` message of the collector)."""
        return {"margin": self.margin, "tips": self.tips.tolist(),
                "normals": self.normals.tolist(), "depths": self.depths.tolist()}

    @classmethod
    def from_json(cls, data):
        """The inverse of :meth:`to_json`; raises ``ValueError`` on a malformed dict."""
        try:
            depths = list(data["depths"])
            dims = len(data["tips"][0]) if depths else 3
            return cls(np.reshape(data["tips"], (len(depths), dims)),
                       np.reshape(data["normals"], (len(depths), dims)), depths,
                       margin=float(data.get("margin", 0.0)))
        except (KeyError, TypeError, IndexError) as exc:
            raise ValueError(f"constraints must have tips, normals and depths, got an error: "
                             f"{exc!r}") from None


def constraints_for_plan(p0, contacts, *, radius, need_factor=1.2):
    """The :class:`Constraints` that ``contacts`` put on the lambda = 0 plan ``p0``.

    Parameters
    ----------
    p0 : ndarray of shape (n, n_dims)
        The request's lambda = 0 plan (up to x = 1), m.
    contacts : StoredContacts
    radius : float
        Contacts whose tip position is farther than this from ``p0`` are ignored, m.
    need_factor : float, default=1.2
        The need is this times the deficit (depth + margin, corrected by how much deeper the
        nearest sample of ``p0`` sits along the normal than the rollout's tip did), as the
        DAgger loop scales its own (:class:`TargetLoopSettings.need_factor`).

    Returns
    -------
    Constraints
        Empty when no contact is near or every near one is already cleared.
    """
    p0 = np.asarray(p0, float)
    constraints = Constraints(p0.shape[1])
    if len(contacts) == 0:
        return constraints
    d = np.linalg.norm(p0[None, :, :] - contacts.tips[:, None, :], axis=2)   # (m, n)
    index = np.argmin(d, axis=1)
    near = d[np.arange(len(index)), index] <= radius
    # how much deeper (along the normal, into the obstacle) p0's sample is than the tip was
    deeper = np.sum((p0[index] - contacts.tips) * contacts.normals, axis=1)
    deficit = contacts.depths + contacts.margin + deeper
    keep = near & (deficit > 0)
    if np.any(keep):
        constraints.add(p0, index[keep], -contacts.normals[keep], need_factor * deficit[keep])
    return constraints
