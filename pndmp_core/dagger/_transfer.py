"""Stored contacts as constraints on another request's plan (the plan service's guard).

The DAgger loop keeps a failure's contacts as constraints on *its* task's lambda = 0 plan
(:class:`Constraints`: a sample index, a reference point, an away direction, a need). A plan
service answers other requests (another start, another goal) with the same model, so each
stored contact is carried over to the request's own lambda = 0 plan ``p0``: the sample of
``p0`` nearest to where the tip was when the robot touched the obstacle stands for it, and the
need grows or shrinks with how much deeper or shallower that sample sits towards the
obstacle. A contact farther than ``radius`` from ``p0`` does not constrain the request
(another task, elsewhere: its plan stays the lambda = 0 plan), and neither does one the
request already clears by the margin.

The away directions are the loop's (docs/method.md, 7.4): across the path, one per failure
region. Contacts within ``window`` samples of each other form a region; its direction is the
sum of the across-path parts of its contacts' normals (the component along ``p0``'s tangent
removed), each weighted by its deficit, over the contacts that say the side (across part at
least ``side_across`` long), or over all of them when none does. A raw normal along the
motion (a hand sliding past an edge) would ask the plan to move along the path, which only a
retimed, far larger deformation does.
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


def constraints_for_plan(p0, contacts, *, radius, need_factor=1.0, side_across=0.5,
                         window=30):
    """The :class:`Constraints` that ``contacts`` put on the lambda = 0 plan ``p0``.

    Parameters
    ----------
    p0 : ndarray of shape (n, n_dims)
        The request's lambda = 0 plan (up to x = 1), m.
    contacts : StoredContacts
    radius : float
        Contacts whose tip position is farther than this from ``p0`` are ignored, m.
    need_factor : float, default=1.0
        The need is this times the deficit (depth + margin, corrected by how much deeper the
        nearest sample of ``p0`` sits towards the obstacle than the rollout's tip did), as the
        DAgger loop scales its own (:class:`TargetLoopSettings.need_factor`).
    side_across : float, default=0.5
        A contact says the side when its unit normal's part across the path is at least this
        long (:class:`TargetLoopSettings.side_across`).
    window : int, default=30
        Samples: contacts closer than this along ``p0`` belong to one region
        (:class:`TargetLoopSettings.window`).

    Returns
    -------
    Constraints
        Empty when no contact is near or every near one is already cleared; the away
        directions are unit vectors across the path, one per region.
    """
    p0 = np.asarray(p0, float)
    constraints = Constraints(p0.shape[1])
    if len(contacts) == 0:
        return constraints
    d = np.linalg.norm(p0[None, :, :] - contacts.tips[:, None, :], axis=2)   # (m, n)
    index = np.argmin(d, axis=1)
    near = d[np.arange(len(index)), index] <= radius
    if not np.any(near):
        return constraints
    index, normals = index[near], contacts.normals[near]
    tips, depths = contacts.tips[near], contacts.depths[near]
    toward = _region_directions(p0, index, normals, depths + contacts.margin, side_across,
                                window)
    # how much deeper (towards the obstacle) p0's sample is than the tip was
    deeper = np.sum((p0[index] - tips) * toward, axis=1)
    deficit = depths + contacts.margin + deeper
    keep = deficit > 0
    if np.any(keep):
        constraints.add(p0, index[keep], -toward[keep], need_factor * deficit[keep])
    return constraints


def _region_directions(p0, index, normals, weights, side_across, window):
    """Return each contact's region direction (m, D): unit, across the path, into the obstacle."""
    n = len(p0)
    tangent = p0[np.minimum(index + 1, n - 1)] - p0[np.maximum(index - 1, 0)]
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = np.divide(tangent, length, out=np.zeros_like(tangent), where=length > 0)
    across = normals - np.sum(normals * tangent, axis=1, keepdims=True) * tangent
    sided = np.linalg.norm(across, axis=1) >= side_across
    order = np.argsort(index, kind="stable")
    region = np.empty(len(index), int)
    region[order] = np.r_[0, np.cumsum(np.diff(index[order]) > window)]
    out = np.empty_like(normals)
    for r in np.unique(region):
        members = region == r
        use = members & sided if np.any(members & sided) else members
        direction = np.sum(weights[use, None] * across[use], axis=0)
        norm = np.linalg.norm(direction)
        if norm <= 1e-12:              # no across part at all: the normals as they are
            direction, norm = np.sum(weights[members, None] * normals[members], axis=0), 1.0
            norm = max(np.linalg.norm(direction), 1e-300)
        out[members] = direction / norm
    return out
