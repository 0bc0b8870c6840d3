"""From stored rollouts to training negatives, and matching rollouts to their plans.

- :func:`negative_of` turns a stored demonstration into the negative it stands for (spec 7): an
  operator's negative as it is; a rollout, with its planned start and goal, as its informative
  negative (with contacts) or as executed, extended by its plan when it was cut short.
- :class:`StampCache` keeps what arrives before the message it belongs to (a plan before its
  rollout, contacts before their rollout), keyed by header stamp, bounded in size.
"""
from __future__ import annotations

import numpy as np

from pndmp_core.dagger import Contact, informative_negative

__all__ = ["StampCache", "contacts_with_index", "cut_settling_tail", "nearest_index",
           "negative_of"]


class StampCache:
    """A bounded mapping from header stamps (seconds, rounded to 1 us) to values.

    Parameters
    ----------
    max_items : int, default=64
        The oldest entries are dropped beyond this many.
    """

    def __init__(self, max_items=64):
        self.max_items = int(max_items)
        self._items = {}

    @staticmethod
    def key(stamp):
        """Return the cache key of a stamp in seconds."""
        return round(float(stamp), 6)

    def put(self, stamp, value):
        """Remember ``value`` for ``stamp``, dropping the oldest entries past ``max_items``."""
        self._items[self.key(stamp)] = value
        while len(self._items) > self.max_items:
            self._items.pop(next(iter(self._items)))

    def get(self, stamp, default=None):
        """Return the value kept for ``stamp``, or ``default``."""
        return self._items.get(self.key(stamp), default)

    def pop(self, stamp, default=None):
        """Remove and return the value kept for ``stamp``, or ``default``."""
        return self._items.pop(self.key(stamp), default)

    def __len__(self):
        return len(self._items)


def nearest_index(path, point):
    """Index of the sample of ``path`` (n, D) nearest to ``point`` (D,)."""
    d = np.linalg.norm(np.asarray(path, float) - np.asarray(point, float)[None, :], axis=1)
    return int(np.argmin(d))


def contacts_with_index(contacts, positions):
    """Contacts as dicts with a valid waypoint index (the nearest sample when unknown).

    Parameters
    ----------
    contacts : iterable of Contact or dict with ``point``, ``normal``, ``depth`` and
        optionally ``index``
    positions : array-like of shape (n, n_dims)
        The rollout the contacts belong to.

    Returns
    -------
    list of dict
        ``{"index", "point", "normal", "depth"}`` with plain-Python values.
    """
    out = []
    for c in contacts or ():
        get = c.get if isinstance(c, dict) else lambda k, c=c: getattr(c, k)
        index = int(get("index")) if (not isinstance(c, dict) or "index" in c) else -1
        if not 0 <= index < len(positions):
            index = nearest_index(positions, get("point"))
        out.append({"index": index, "point": np.asarray(get("point"), float).tolist(),
                    "normal": np.asarray(get("normal"), float).tolist(),
                    "depth": float(get("depth"))})
    return out


def cut_settling_tail(times, positions, duration):
    """Keep a timed negative up to the model's duration (x = 1): past it a plan only settles.

    PNDMP plans continue past ``x = 1`` until they settle on the goal; that tail is executed
    but is not part of the motion's shape, and a negative extracted over a longer duration
    would put its forces at the wrong phases (``pndmp_core.dagger`` cuts at
    ``Trajectory.end_index`` the same way).

    Parameters
    ----------
    times : ndarray of shape (n,)
        Seconds from the start.
    positions : ndarray of shape (n, n_dims)
    duration : float or None
        The trained model's duration in seconds; None keeps everything.

    Returns
    -------
    (times, positions)
    """
    if duration is None:
        return times, positions
    keep = int(np.searchsorted(times, float(duration) * (1 + 1e-9), side="right"))
    if keep >= len(times) or keep < 2:
        return times, positions
    return times[:keep], positions[:keep]


def negative_of(demo, *, push=0.5, window=30, duration=None):
    """Return the negative demonstration a stored one stands for (spec 7).

    Parameters
    ----------
    demo : pndmp_ros.store.Demonstration
        A stored demonstration labelled negative.
    push : float, default=0.5
        Displacement of an informative negative, as a fraction of the contact depth.
    window : int, default=30
        Half-width in samples of the informative negative's window.
    duration : float or None
        The trained model's duration (s): a timed negative is cut there
        (:func:`cut_settling_tail`).

    Returns
    -------
    array, (times, positions) or dict
        An operator's negative as it is (an array (n, D) or ``(times, positions)``). A rollout
        becomes a mapping ``{"times", "positions", "start", "goal"}`` with its planned start
        and goal (its forces are extracted with them): with contacts, its informative
        negative; without, the path as executed, extended by its plan when it was cut short.
    """
    if demo.source != "rollout":
        return demo.as_training_demo()
    executed = demo.points
    use_plan = (demo.plan is not None and demo.plan_times is not None
                and len(demo.plan) > len(executed))
    planned = demo.plan if use_plan else executed
    times = demo.plan_times if use_plan else demo.times
    reference = demo.plan if demo.plan is not None else executed
    start, goal = reference[0].copy(), reference[-1].copy()     # the planned ones
    if not demo.contacts:
        negative = planned.copy()
        negative[: len(executed)] = executed
    else:
        contacts = [Contact(index=int(c["index"]) if 0 <= c["index"] < len(executed)
                            else nearest_index(executed, c["point"]),
                            point=np.asarray(c["point"], float),
                            normal=np.asarray(c["normal"], float), depth=float(c["depth"]))
                    for c in demo.contacts]
        negative = informative_negative(planned, contacts, push=push, window=window,
                                        executed=executed if use_plan else None)
    if times is not None:
        times, negative = cut_settling_tail(times, negative, duration)
    out = {"positions": negative, "start": start, "goal": goal}
    if times is not None:
        out["times"] = times
    return out
