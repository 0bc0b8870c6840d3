"""From stored rollouts to training negatives, and matching rollouts to their plans.

- :func:`negative_of` turns a stored demonstration into the negative it stands for (method 7.3): an
  operator's negative as it is; a rollout, with its planned start and goal, as its informative
  negative (with contacts) or as executed, extended by its plan when it was cut short.
- :func:`target_negatives` turns all stored negatives into the target loop's training set
  (docs/method.md, 7.4 and 7.6): the rollouts with contacts of one task are replayed, in
  order, into one :class:`pndmp_core.dagger.TargetNegatives` (integral update per failure
  region against the model's lambda = 0 plan), which gives ONE negative per task.
- :class:`StampCache` keeps what arrives before the message it belongs to (a plan before its
  rollout, contacts before their rollout), keyed by header stamp, bounded in size.
"""
from __future__ import annotations

import numpy as np

from pndmp_core.dagger import Contact, informative_negative, target_negatives_for

__all__ = ["StampCache", "contacts_with_index", "cut_settling_tail", "nearest_index",
           "negative_of", "target_negatives"]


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


def contacts_with_index(contacts, positions, times=None):
    """Contacts as dicts with a valid waypoint index of the rollout they belong to.

    The index is the contact's own when valid, else the sample of ``times`` nearest to the
    contact's ``time`` (s from the rollout's first pose, as ``rollout_contacts`` carries
    it), else the sample of ``positions`` nearest to its point (the contact point is on the
    robot's surface, up to the hand's size from the tip: a last resort).

    Parameters
    ----------
    contacts : iterable of Contact or dict with ``point``, ``normal``, ``depth`` and
        optionally ``index`` or ``time``
    positions : array-like of shape (n, n_dims)
        The rollout the contacts belong to.
    times : array-like of shape (n,), optional
        The rollout's sample times (s from its first pose).

    Returns
    -------
    list of dict
        ``{"index", "point", "normal", "depth"}`` with plain-Python values.
    """
    times = None if times is None else np.asarray(times, float).reshape(-1)
    out = []
    for c in contacts or ():
        get = c.get if isinstance(c, dict) else lambda k, d=None, c=c: getattr(c, k, d)
        index = get("index", None)
        index = -1 if index is None else int(index)
        time = get("time", None)
        if not 0 <= index < len(positions):
            if time is not None and times is not None and len(times) == len(positions):
                index = int(np.argmin(np.abs(times - times[0] - float(time))))
            else:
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
    """Return the negative demonstration a stored one stands for (docs/method.md, 7.3).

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
    executed, planned, use_plan, times, start, goal, contacts = _rollout_geometry(demo)
    if not contacts:
        negative = planned.copy()
        negative[: len(executed)] = executed
    else:
        negative = informative_negative(planned, contacts, push=push, window=window,
                                        executed=executed if use_plan else None)
    if times is not None:
        times, negative = cut_settling_tail(times, negative, duration)
    out = {"positions": negative, "start": start, "goal": goal}
    if times is not None:
        out["times"] = times
    return out


def _rollout_geometry(demo):
    """Split a stored rollout: (executed, planned, use_plan, times, start, goal, contacts).

    ``planned`` is the plan when it is longer than the executed path (the rollout was cut
    short), else the executed path; ``times`` go with it; start and goal are the planned
    ones; each contact's index is its own, or the executed sample nearest to its point.
    """
    executed = demo.points
    use_plan = (demo.plan is not None and demo.plan_times is not None
                and len(demo.plan) > len(executed))
    planned = demo.plan if use_plan else executed
    times = demo.plan_times if use_plan else demo.times
    reference = demo.plan if demo.plan is not None else executed
    start, goal = reference[0].copy(), reference[-1].copy()
    contacts = [Contact(index=int(c["index"]) if 0 <= c["index"] < len(executed)
                        else nearest_index(executed, c["point"]),
                        point=np.asarray(c["point"], float),
                        normal=np.asarray(c["normal"], float), depth=float(c["depth"]))
                for c in demo.contacts]
    return executed, planned, use_plan, times, start, goal, contacts


def _rollout_parts(demo, duration):
    """Return (times, base, start, goal, contacts) of a rollout, cut at x = 1.

    ``base`` is the executed path extended by its plan.
    """
    executed, planned, _, times, start, goal, contacts = _rollout_geometry(demo)
    base = planned.copy()
    base[: len(executed)] = executed
    times, base = cut_settling_tail(times, base, duration)
    contacts = [c for c in contacts if c.index < len(base)]
    return times, base, start, goal, contacts


def target_negatives(model, demos, *, duration=None, margin=0.0, least_deficit=0.0, **kwargs):
    """Return the target loop's negatives for stored negative demonstrations (in store order).

    Parameters
    ----------
    model : PNDMP
        A fitted model whose lambda = 0 fit has seen the current positives (``p0`` of each
        task is its lambda = 0 plan on the rollout's own time grid).
    demos : sequence of pndmp_ros.store.Demonstration
        The stored negatives, oldest first.
    duration : float or None
        The model's duration (s): rollouts are cut there (:func:`cut_settling_tail`).
    margin : float, default=0.0
        Clearance the negatives aim for (position units): a rollout's deficit is its deepest
        contact's depth (at least ``least_deficit``) plus this (a robot's rollouts report
        penetrations, margin 0).
    least_deficit : float, default=0.0
        The least deficit of a rollout before the margin (``TargetLoopSettings``'
        ``deficit_floor`` times the positives' spread, as the core loop takes it).
    **kwargs
        :class:`pndmp_core.dagger.TargetNegatives` parameters (push, gain, window, ramp,
        domain, direction, side_across).

    Returns
    -------
    list
        Operator negatives as they are, timed rollouts without contacts as executed (extended
        by their plan), and for each task (planned start and goal) with contacts one mapping
        ``{"times", "positions", "start", "goal"}``: ``p0`` displaced by every failure
        region's target. Rollouts without stamps fall back to :func:`negative_of`.
    """
    out, states = [], {}
    for demo in demos:
        if demo.source != "rollout" or not demo.contacts or (
                demo.times is None and demo.plan_times is None):
            out.append(negative_of(demo, duration=duration))
            continue
        times, base, start, goal, contacts = _rollout_parts(demo, duration)
        if not contacts or len(times) < 3:
            out.append(negative_of(demo, duration=duration))
            continue
        # one task: same grid, start and goal within 1e-3 of the path's extent (a settled
        # plan's last point differs from plan to plan by about that)
        tol = 1e-3 * max(float(np.max(np.ptp(base, axis=0))), 1e-12)
        key = next((k for k, e in states.items()
                    if len(e[1]) == len(times) and abs(e[1][-1] - times[-1]) <= 1e-9
                    and np.allclose(e[2], start, rtol=0, atol=tol)
                    and np.allclose(e[3], goal, rtol=0, atol=tol)), len(states))
        entry = states.get(key)
        if entry is None:
            state = target_negatives_for(model, start, goal,
                                         duration=float(times[-1] - times[0]),
                                         n_points=len(times), **kwargs)
            entry = states[key] = (state, times, start, goal, len(out))
            out.append(None)           # the task's negative, filled in below
        state = entry[0]
        depth = max(max(c.depth for c in contacts), float(least_deficit))
        state.add_failure(base, contacts, deficit=depth + float(margin))
    for state, times, start, goal, slot in states.values():
        out[slot] = {"times": np.asarray(times, float).copy(), "positions": state.negative(),
                     "start": start, "goal": goal}
    return out
