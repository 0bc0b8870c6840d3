"""The trajectory server's behaviour: hold a model, swap it atomically, answer plans.

A plan request takes one reference to the current model at its start and finishes on it,
whatever arrives meanwhile; a new model is fully parsed and checked before the reference is
replaced (one assignment), so a request never sees half a model. Before the first model, a
plan answers an empty Path and says why. Every plan served (a non-empty Path) is also
published on ``planned_path`` for RViz, from a :class:`LatestPublisher` thread, after the
answer has been handed back, and only while the topic has a subscriber: the newest plan is
held otherwise and published when one comes (:meth:`TrajectoryServerCore.on_planned_path_matched`).
"""
from __future__ import annotations

import json
import logging
import math
import os
import threading
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pndmp_core.pndmp import PNDMP

from .. import conversions as cv
from ..validation import BadInput, check_frame, check_point
from .latest import LatestPublisher

GUARD_CACHE_SIZE = 64    # guarded choices remembered per (model, contacts) for repeated requests

__all__ = ["TrajectoryServerCore", "PlanResult"]

_log = logging.getLogger(__name__)


@dataclass
class PlanResult:
    """The answer to one plan request.

    Attributes
    ----------
    ok : bool
    message : str
        Why it failed, or a one-line summary.
    times : ndarray of shape (n_steps,)
        Seconds from the request time (empty on failure).
    positions : ndarray of shape (n_steps, 3)
        Metres (empty on failure).
    orientation : ndarray of shape (4,) or (n_steps, 4)
        The goal's orientation, kept along the path, or the learned orientation per pose.
    model_version : int
        Which model answered (0: none).
    """

    ok: bool
    message: str
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    model_version: int = 0


@dataclass(frozen=True)
class _Loaded:
    model: PNDMP
    version: int
    source: str


class TrajectoryServerCore:
    """Plans with the current PNDMP model.

    Parameters
    ----------
    factory : MessageFactory or None
        Needed by the message-level methods only.
    frame_id : str, default="world"
        Frame of requests and plans.
    negative_weight : float, default=0.5
        lambda at request time (method 6.2); changed at run time by :meth:`set_negative_weight`.
    duration : float, default=0.0
        Plan duration in seconds; 0 means the model's (mean of its positives).
    n_points : int, default=0
        Poses per plan; 0 means the model's.
    log : logger-like, optional
        Gets ``info``/``warning`` with formatted strings (an rclpy logger works).
    publish : callable or None
        ``publish(endpoint_name, msg)``; every plan served goes to ``"planned_path"``.
    subscriber_count : callable or None
        ``subscriber_count(endpoint_name) -> int``; when given, a plan is published only while
        ``"planned_path"`` has a subscriber (held otherwise). None publishes every plan.
    plan_mode : {"fixed", "guarded"}, default="fixed"
        ``fixed``: every plan at ``negative_weight``. ``guarded`` (the node's default): the
        DAgger loop's guard per request (:func:`pndmp_core.dagger.guard_line_search`, one
        implementation for both): the stored contacts (``constraints``, from the collector)
        near the request's own lambda = 0 plan become constraints, and the plan is the
        smallest lambda that clears them within the shape bound; with no contact near, the
        lambda = 0 plan.
    constraint_radius : float, default=0.05
        Guarded mode: contacts farther than this from the request's lambda = 0 plan are
        ignored, m.
    settings : TargetLoopSettings, optional
        The guard's settings (shape bound, window, grid); the loop's defaults when None, and
        the collector's (its ``target_*`` parameters) once a ``constraints`` message carries
        them.
    """

    def __init__(self, factory=None, *, frame_id="world", negative_weight=0.5, duration=0.0,
                 n_points=0, log=None, publish=None, subscriber_count=None, plan_mode="fixed",
                 constraint_radius=0.05, settings=None):
        self.factory = factory
        wanted = None if subscriber_count is None else (
            lambda: subscriber_count("planned_path") > 0)
        self._planned = None if publish is None else LatestPublisher(
            lambda msg: publish("planned_path", msg), name="pndmp-planned-path", log=log,
            wanted=wanted)
        self.frame_id = str(frame_id)
        self.duration = float(duration)
        self.n_points = int(n_points)
        self.log = log if log is not None else _log
        self._loaded: Optional[_Loaded] = None
        self._swap_lock = threading.Lock()
        self._version = 0
        reason = self.check_negative_weight(negative_weight)
        if reason:
            raise ValueError(reason)
        self.negative_weight = float(negative_weight)
        if plan_mode not in ("fixed", "guarded"):
            raise ValueError(f"plan_mode must be 'fixed' or 'guarded', got {plan_mode!r}.")
        self.plan_mode = plan_mode
        self.constraint_radius = float(constraint_radius)
        from pndmp_core.dagger import StoredContacts, TargetLoopSettings

        self.settings = TargetLoopSettings() if settings is None else settings
        self.contacts = StoredContacts(np.zeros((0, 3)), np.zeros((0, 3)), [])
        self.contacts_retrain = 0
        self._contacts_version = 0      # bumped with every set of stored contacts
        self._guard_cache = {}          # request -> (lambda, note): the line search's choice

    def set_constraints_json(self, text):
        """Install the collector's stored contacts (the ``constraints`` JSON); their count."""
        from pndmp_core.dagger import StoredContacts

        data = json.loads(text)
        settings = self.settings
        if data.get("settings") is not None:    # the collector's target loop settings
            from pndmp_core.dagger import TargetLoopSettings

            try:
                settings = TargetLoopSettings.from_dict(data["settings"])
            except TypeError as exc:
                raise ValueError(f"constraints settings refused: {exc}") from None
        self.contacts = StoredContacts.from_json(data)
        self.contacts_retrain = int(data.get("retrain", 0))
        self.settings = settings
        self._contacts_version += 1
        self._guard_cache = {}
        self.log.info(f"constraints of retrain {self.contacts_retrain}: {len(self.contacts)} "
                      f"stored contacts, margin {self.contacts.margin * 1000:g} mm")
        return len(self.contacts)

    def on_constraints(self, msg):
        """std_msgs/String on ``constraints`` (latched)."""
        try:
            return self.set_constraints_json(msg.data)
        except ValueError as exc:
            self.log.error(f"constraints refused, the old ones kept: {exc}")
            return None

    # ------------------------------------------------------------------ the model
    @property
    def model(self):
        """The current model, or None."""
        loaded = self._loaded
        return None if loaded is None else loaded.model

    @property
    def model_version(self):
        """How many models have been installed (0: none yet)."""
        loaded = self._loaded
        return 0 if loaded is None else loaded.version

    def set_model(self, model, source="direct"):
        """Install a fitted model (atomically); returns its version number."""
        if not hasattr(model, "path_"):
            raise ValueError("model must be a fitted PNDMP, got an unfitted one.")
        if int(model.n_dims_) != 3:
            raise ValueError(f"model must have 3 dimensions (x, y, z), got {model.n_dims_}.")
        warmed = ""
        if self.plan_mode == "guarded" and hasattr(model, "precompute_forcing"):
            # the guard's grid forcing now, so that the first request after a retrain (every
            # plan of the ROS DAgger loop) costs the line search's rollouts only
            from pndmp_core.dagger import search_grid

            t0 = time.perf_counter()
            grid = search_grid(model, self.settings)
            model.precompute_forcing(grid, self.duration if self.duration > 0 else None,
                                     self.n_points if self.n_points > 0 else None)
            warmed = (f"; the guard's {len(grid)} grid forcings in "
                      f"{(time.perf_counter() - t0) * 1000:.1f} ms")
        with self._swap_lock:
            self._version += 1
            self._loaded = _Loaded(model=model, version=self._version, source=source)
            version = self._version
        self.log.info(f"model {version} installed from {source} "
                      f"({model.n_components} components{warmed})")
        return version

    def set_model_json(self, text, source="model topic"):
        """Parse a model (JSON text of :meth:`PNDMP.to_dict`) and install it.

        Returns
        -------
        (ok, message)
        """
        try:
            model = PNDMP.from_dict(json.loads(text))
            version = self.set_model(model, source=source)
        except (ValueError, TypeError, KeyError) as exc:
            msg = f"model from {source} refused, keeping model {self.model_version}: {exc}"
            self.log.warning(msg)
            return False, msg
        return True, f"model {version} installed"

    def load_model_file(self, path):
        """Load ``path`` if it exists; returns ``(ok, message)``."""
        path = os.path.expanduser(os.fspath(path))
        if not path:
            return False, "no model_path given"
        if not os.path.exists(path):
            msg = f"model file not found, waiting for a model on the topic: {path}"
            self.log.info(msg)
            return False, msg
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as exc:
            msg = f"model file unreadable: {path}: {exc}"
            self.log.warning(msg)
            return False, msg
        return self.set_model_json(text, source=path)

    # ------------------------------------------------------------------ the dial
    def check_negative_weight(self, value):
        """Why ``value`` cannot be the negative weight (error-message form), or None."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"negative_weight must be a float, got {value!r}."
        if not math.isfinite(value) or value < 0:
            return f"negative_weight must be a finite value >= 0, got {value!r}."
        model = self.model
        top = 2.0 if model is None else float(model.max_negative_weight)
        if value > top:
            return f"negative_weight must be in [0, {top:g}] (the model's max_negative_weight)" \
                   f", got {value!r}."
        return None

    def set_negative_weight(self, value):
        """Apply a screened negative weight (the post-set parameter callback)."""
        self.negative_weight = float(value)
        self.log.info(f"negative_weight set to {self.negative_weight:g}")

    # ------------------------------------------------------------------ planning
    def plan(self, start, goal, goal_orientation=(0.0, 0.0, 0.0, 1.0),
             start_orientation=None):
        """Plan from ``start`` (3,) to ``goal`` (3,) with the current model.

        Orientation: a model that learned it (``orientation_``, from recorded
        demonstrations) turns the tip along the plan from ``start_orientation`` to
        ``goal_orientation``; an identity or zero quaternion there (the message default)
        means the demonstrations' mean start or goal. Otherwise the plan keeps
        ``goal_orientation`` along the whole path. Never raises for bad input: the result says
        what went wrong.
        """
        loaded = self._loaded          # one reference for the whole request
        if loaded is None:
            return PlanResult(False, "no model yet: plan answers an empty Path until a model "
                                     "arrives on the model topic or model_path exists")
        try:
            start = check_point(start, "start")
            goal = check_point(goal, "goal")
            q = np.asarray(goal_orientation, dtype=float)
            if not np.all(np.isfinite(q)) or np.linalg.norm(q) == 0:
                q = np.array([0.0, 0.0, 0.0, 1.0])
            else:
                q = q / np.linalg.norm(q)
            extra = {}
            if getattr(loaded.model, "orientation_", None) is not None:
                extra = {"start_orientation": _given(start_orientation),
                         "goal_orientation": _given(goal_orientation)}
            duration = self.duration if self.duration > 0 else None
            n_points = self.n_points if self.n_points > 0 else None
            lam, note, traj = self.negative_weight, "", None
            if self.plan_mode == "guarded":
                lam, note, traj = self._guard(loaded, start, goal, duration, n_points)
            if traj is None or extra:
                traj = loaded.model.generate(start, goal, duration=duration,
                                             n_points=n_points, negative_weight=lam, **extra)
            if getattr(traj, "orientation", None) is not None:
                q = traj.orientation
        except (BadInput, ValueError, TypeError, FloatingPointError) as exc:
            return PlanResult(False, f"plan refused: {exc}", model_version=loaded.version)
        if not np.all(np.isfinite(traj.position)):
            return PlanResult(False, "plan failed: the model produced non-finite positions",
                              model_version=loaded.version)
        return PlanResult(True, f"{len(traj.t)} poses over {traj.duration:.3f} s with model "
                                f"{loaded.version} at negative_weight {lam:g}{note}",
                          times=traj.t, positions=traj.position, orientation=q,
                          model_version=loaded.version)

    def _guard(self, loaded, start, goal, duration, n_points):
        """Guarded mode: ``(lambda, note, plan or None)`` for one request (class docstring).

        ``loaded`` is the installed model with its version: the remembered choices are keyed
        by the model's and the contacts' versions (an id could be reused by a new object).
        """
        model = loaded.model
        if len(self.contacts) == 0 or getattr(model, "negative_weight", 0) == 0:
            return 0.0, " (guarded: no stored contact)", None
        # the same request to the same model and contacts gets the same choice: remembered
        key = (loaded.version, self._contacts_version, tuple(np.round(start, 9)),
               tuple(np.round(goal, 9)), duration, n_points)
        if key in self._guard_cache:
            lam, note = self._guard_cache[key]
            return lam, note + " (remembered)", None
        lam, note, traj = self._guard_search(model, start, goal, duration, n_points)
        if len(self._guard_cache) >= GUARD_CACHE_SIZE:
            self._guard_cache.pop(next(iter(self._guard_cache)))
        self._guard_cache[key] = (lam, note)
        return lam, note, traj

    def _guard_search(self, model, start, goal, duration, n_points):
        """One line search of the guard for a request (uncached): ``(lambda, note, plan)``.

        The lambda = 0 plan and the grid's plans are positions up to x = 1 only
        (``PNDMP.generate_positions``, the grid in batches); the plan returned is the chosen
        lambda's, settling tail included, what ``model.generate`` gives for the request.
        """
        from pndmp_core.dagger import constraints_for_plan, guard_line_search

        p0 = model.generate_positions(start, goal, [0.0], duration=duration,
                                      n_points=n_points)[0]
        constraints = constraints_for_plan(p0, self.contacts, radius=self.constraint_radius,
                                           need_factor=self.settings.need_factor,
                                           side_across=self.settings.side_across,
                                           window=self.settings.window)
        if len(constraints) == 0:
            return 0.0, " (guarded: no stored contact near this plan)", None
        step = guard_line_search(model, start, goal, constraints, self.settings, p0=p0,
                                 duration=duration, n_points=n_points)
        record = step.record
        limited = f", {record.limited_by}" if record.limited_by else ""
        return float(step.negative_weight), (
            f" (guarded: {len(constraints)} contacts near, min slack "
            f"{record.min_slack * 1000:.1f} mm, shape {record.shape_to_p0 * 1000:.1f} mm of "
            f"bound {record.bound * 1000:.1f} mm{limited})"), step.trajectory

    # ------------------------------------------------------------------ messages
    def handle_plan(self, request, now):
        """nav_msgs/GetPlan request -> response (an empty Path on failure)."""
        result = None
        try:
            start, start_q, start_frame, _ = cv.pose_stamped_to_arrays(request.start)
            goal, goal_q, goal_frame, _ = cv.pose_stamped_to_arrays(request.goal)
            check_frame(start_frame, self.frame_id, "request.start")
            check_frame(goal_frame, self.frame_id, "request.goal")
        except (BadInput, ValueError, TypeError, AttributeError) as exc:
            result = PlanResult(False, f"plan refused: {exc}")
        if result is None:
            result = self.plan(start, goal, goal_q, start_orientation=start_q)
        if result.ok:
            self.log.info(f"plan: {result.message}")
        else:
            self.log.warning(f"plan: empty Path: {result.message}")
        path = cv.arrays_to_path(self.factory, result.times, result.positions,
                                 frame_id=self.frame_id, stamp=now,
                                 orientations=result.orientation)
        if result.ok and self._planned is not None:
            self._planned.submit(path)
        return self.factory.make("nav_msgs/srv/GetPlan_Response", plan=path)

    def on_planned_path_matched(self):
        """Publish the newest plan served (if any): a subscriber joined ``planned_path``."""
        if self._planned is not None:
            self._planned.republish()

    def flush(self, timeout=None):
        """Wait until the plans handed to ``planned_path`` are published; False on timeout."""
        return True if self._planned is None else self._planned.flush(timeout)

    def close(self):
        """Stop the ``planned_path`` thread (after publishing what is waiting)."""
        if self._planned is not None:
            self._planned.close()

    def on_model(self, msg):
        """std_msgs/String with the model JSON."""
        self.set_model_json(msg.data)


def _given(q):
    """Return a request's unit quaternion, or None (the mean) for a missing/zero/identity one."""
    if q is None:
        return None
    q = np.asarray(q, dtype=float)
    norm = np.linalg.norm(q)
    if not np.all(np.isfinite(q)) or norm == 0 or np.allclose(q / norm, [0, 0, 0, 1]):
        return None
    return q / norm
