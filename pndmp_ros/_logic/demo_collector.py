"""The demonstration collector's behaviour: store, label, mark rollouts, retrain.

- Every demonstration, rollout and label goes into the :class:`pndmp_ros.store.DemoStore`
  (committed) before the callback returns or the service answers.
- ``label_demonstration`` labels the most recent unlabelled operator demonstration.
- ``mark_negative`` labels the most recent rollout negative. When no unmarked rollout is
  there yet (the mark can overtake its rollout on another topic), the next rollout arriving
  within ``mark_timeout`` seconds is marked.
- At training time the negative rollouts become the target loop's negatives (method 7.4, 7.6)
  (``negative_mode="target"``, the default; :func:`pndmp_ros._logic.negatives.target_negatives`):
  the rollouts with contacts of one task are replayed, oldest first, into failure regions with
  an integral update against the model's lambda = 0 plan, giving one negative per task that
  replaces the previous one. ``negative_mode="informative"``: each negative rollout becomes its
  informative negative (:func:`pndmp_core.dagger.informative_negative`), the rollout extended
  by its plan when it was cut short, displaced into the obstacle along its contact normals. A
  rollout without contacts is used as executed in both modes.
- Degenerate demonstrations are refused like the other bad paths, and nothing stored changes:
  one that does not move (extent under ``min_extent``), one that barely moves for the task
  (extent under ``min_relative_extent`` of the stored positives' median start-goal
  distance), one with two poses at the same stamp, one in a frame other than the store's.
  After a refused demonstration the next ``label_demonstration`` is refused too (once), so
  that the label meant for it does not land on an older demonstration.
- Every change of the store is republished on ``demonstrations_markers``
  (:mod:`pndmp_ros._logic.markers`).
- Retraining runs on a worker thread owned by this class (never on the thread that serves
  the other callbacks); concurrent requests share one run. It warm-starts from the last model
  with the demonstrations that model has not seen (:meth:`PNDMP.partial_fit`), saves the
  model atomically (write, fsync, rename) and publishes it.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import logging
import os
import threading
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pndmp_core.model_io import atomic_write_text, dumps_model
from pndmp_core.pndmp import PNDMP

from .. import conversions as cv
from ..validation import BadInput, check_motion, check_path
from .markers import demonstration_markers, displaced_part
from .negatives import StampCache, contacts_with_index, negative_of, target_negatives

__all__ = ["DemoCollectorCore", "Reply"]

_log = logging.getLogger(__name__)

TARGET_REFIT = {}
"""PNDMP settings of the target mode's fits on top of ``model_params``: none (the obstacles
benchmark measures PNDMP's defaults, its 4-step lambda path included; issue 17)."""


@dataclass
class Reply:
    """Outcome of one request: ``ok``, a message for the caller, and an id if one was made."""

    ok: bool
    message: str
    id: Optional[int] = None


class DemoCollectorCore:
    """Collects demonstrations and rollouts into a store and trains PNDMP from them.

    Parameters
    ----------
    store : DemoStore
    model_path : str
        Where the trained model is saved (atomically).
    factory : MessageFactory or None
        Needed by the message-level methods only.
    publish : callable or None
        ``publish(endpoint_name, msg)``; the trained model goes to ``"model"``.
    frame_id : str, default="world"
    max_poses : int, default=10000
        Larger paths are refused.
    retrain_on_negative : bool, default=False
        Retrain (in the background) after every new negative.
    model_params : dict or None
        Hyperparameters of a freshly fitted :class:`PNDMP`.
    negative_push : float, default=0.5
        Displacement of an informative negative, as a fraction of the contact depth.
    negative_window : int, default=30
        Half-width in samples of the informative negative's window (the target loop's is
        ``settings.window``).
    negative_mode : {"target", "informative"}, default="target"
        How negative rollouts become training negatives (see the module docstring).
    settings : TargetLoopSettings, optional
        The target loop's settings (the node's ``target_*`` parameters, one per field:
        :func:`pndmp_ros.parameters.target_settings`); None: those parameters' defaults,
        ``margin`` 3 mm (the simulated demos' kinematic safety margin: without it the
        integral update approaches contact from inside and a plan grazes for many cycles).
    target_push, target_gain, target_ramp, target_margin : optional
        Aliases of ``settings``' ``push``, ``gain``, ``ramp`` and ``margin`` (they replace
        those fields when given).
    mark_timeout : float, default=5.0
        Seconds a ``mark_negative`` without an unmarked rollout waits for the next one.
    min_extent : float, default=0.001
        Operator demonstrations whose extent (largest per-axis range) is smaller are refused,
        metres.
    min_relative_extent : float, default=0.05
        Operator demonstrations whose extent is smaller than this fraction of the median
        start-goal distance of the stored positive operator demonstrations are refused (no
        test before the first positive).
    log : logger-like, optional
        Gets ``info``/``warning`` with formatted strings (an rclpy logger works).
    clock : callable, default=time.monotonic
    """

    def __init__(self, store, *, model_path, factory=None, publish=None, frame_id="world",
                 max_poses=10000, retrain_on_negative=False, model_params=None,
                 negative_push=0.5, negative_window=30, mark_timeout=5.0, min_extent=0.001,
                 min_relative_extent=0.05, log=None, clock=time.monotonic,
                 negative_mode="target", settings=None, target_push=None, target_gain=None,
                 target_ramp=None, target_margin=None):
        self.store = store
        self.model_path = os.path.expanduser(os.fspath(model_path))
        self.factory = factory
        self.publish = publish
        self.frame_id = str(frame_id)
        self.max_poses = int(max_poses)
        self.retrain_on_negative = bool(retrain_on_negative)
        self.model_params = dict(model_params or {})
        self.negative_push = float(negative_push)
        self.negative_window = int(negative_window)
        if negative_mode not in ("target", "informative"):
            raise ValueError(f"negative_mode must be one of 'target', 'informative', got "
                             f"{negative_mode!r}.")
        self.negative_mode = negative_mode
        if settings is None:
            from ..parameters import target_settings
            settings = target_settings()
        aliases = {"push": target_push, "gain": target_gain, "ramp": target_ramp,
                   "margin": target_margin}
        self.settings = settings.replace(**{k: v for k, v in aliases.items() if v is not None})
        self.mark_timeout = float(mark_timeout)
        self.min_extent = float(min_extent)
        self.min_relative_extent = float(min_relative_extent)
        self.log = log if log is not None else _log
        self.clock = clock
        self.model_listeners = []          # callables(text) told of every new model
        self._lock = threading.RLock()
        self._pending_mark = None          # deadline (clock seconds) of a mark in waiting
        self._pending_contacts = StampCache()  # stamp -> contacts that came before their rollout
        self._plans = StampCache()         # stamp -> (times, positions) sent to execute
        self._trained = None               # (model, positive ids, negative ids)
        self._train_lock = threading.Lock()
        self._worker = concurrent.futures.ThreadPoolExecutor(
            max_workers=1, thread_name_prefix="pndmp-retrain")
        self._queued = None
        self._last_refused = None          # why the last demonstration was refused
        self._markers_lock = threading.Lock()
        self._marker_cache = {}
        self._displaced_cache = {}
        self._restore_trained()
        self._store_frames = {d.frame_id for d in self.store.list()}

    # ------------------------------------------------------------------ lifecycle
    def shutdown(self, wait=True):
        """Stop the retrain worker (a running fit finishes first when ``wait``)."""
        self._worker.shutdown(wait=wait, cancel_futures=True)

    def _restore_trained(self):
        record = self.store.latest_model()
        if record is None or record.path != self.model_path or not os.path.exists(
                self.model_path):
            return
        try:
            model = PNDMP.load(self.model_path)
        except (OSError, ValueError) as exc:
            self.log.warning(f"model file {self.model_path} unreadable, the next retrain fits "
                             f"from scratch: {exc}")
            return
        self._trained = (model, set(record.positive_ids), set(record.negative_ids))

    # ------------------------------------------------------------------ demonstrations
    def add_demonstration(self, path, with_orientations=False):
        """Store an operator demonstration (a :class:`PathArrays`).

        ``with_orientations``: store the poses' orientations too (a recorded demonstration's
        tip orientations, from which the model learns orientation); a published Path's are
        not kept, as before.
        """
        try:
            times, positions = check_path(path, expected_frame=self.frame_id,
                                          max_poses=self.max_poses, name="demonstration")
            self._check_store_frame("demonstration")
            check_motion(positions, min_extent=self.min_extent,
                         task_distance=self._task_distance(),
                         min_relative_extent=self.min_relative_extent)
        except BadInput as exc:
            return self._refuse_demonstration(str(exc))
        orientations = None
        if with_orientations:
            q = np.asarray(path.orientations, float)
            orientations = q / np.linalg.norm(q, axis=1, keepdims=True)
        demo_id = self.store.add(positions, times, frame_id=self.frame_id, source="operator",
                                 stamp=path.stamp, orientations=orientations)
        self._stored()
        return self._accept(f"demonstration {demo_id} stored ({len(positions)} poses"
                            f"{'' if times is not None else ', no stamps'}); "
                            f"{self._counts_text()}", demo_id)

    def _refuse_demonstration(self, reason):
        self._last_refused = reason
        return self._refuse(f"demonstration refused, nothing stored: {reason}")

    def _stored(self):
        """After a demonstration or rollout is stored: its frame is the store's now."""
        self._last_refused = None
        self._store_frames.add(self.frame_id)
        self.publish_markers()

    def _check_store_frame(self, name):
        """Refuse new data when the store holds data in another frame than ``frame_id``."""
        other = sorted(self._store_frames - {self.frame_id})
        if other:
            raise BadInput(f"{name} frame_id must be the frame of the stored demonstrations "
                           f"and of the model trained on them ({', '.join(map(repr, other))}), "
                           f"got {self.frame_id!r} (the frame_id parameter); use another "
                           f"data_dir for another frame")

    def _task_distance(self):
        """Median start-goal distance of the stored positive operator demonstrations, or None."""
        positives = self.store.list(source="operator", label="positive")
        if not positives:
            return None
        return float(np.median([np.linalg.norm(d.points[-1] - d.points[0])
                                for d in positives]))

    def label(self, positive):
        """Label the most recent unlabelled operator demonstration."""
        label = "positive" if positive else "negative"
        if self._last_refused is not None:
            reason, self._last_refused = self._last_refused, None
            return self._refuse(f"nothing labelled: the last demonstration was refused "
                                f"({reason}); publish it again, or call label_demonstration "
                                f"again to label the most recent stored one")
        demo_id = self.store.label_latest_unlabelled(label, source="operator")
        if demo_id is None:
            return self._refuse(f"nothing to label: no unlabelled demonstration; "
                                f"{self._counts_text()}")
        reply = self._accept(f"demonstration {demo_id} labelled {label}; {self._counts_text()}",
                             demo_id)
        self.publish_markers()
        if not positive and self.retrain_on_negative:
            self.request_retrain()
        return reply

    # ------------------------------------------------------------------ rollouts
    def add_plan(self, path):
        """Remember a path sent for execution (to extend its rollout if cut short)."""
        try:
            times, positions = check_path(path, expected_frame=self.frame_id,
                                          max_poses=self.max_poses, name="execute")
        except BadInput as exc:
            self.log.debug(f"execute path not remembered: {exc}")
            return
        with self._lock:
            self._plans.put(path.stamp, (times, positions))

    def add_rollout(self, path, contacts=None):
        """Store an executed rollout; apply a waiting mark and waiting contacts."""
        try:
            times, positions = check_path(path, expected_frame=self.frame_id,
                                          max_poses=self.max_poses, name="rollout")
            self._check_store_frame("rollout")
        except BadInput as exc:
            return self._refuse(f"rollout refused, nothing stored: {exc}")
        with self._lock:
            plan = self._plans.get(path.stamp)
            if contacts is None:
                contacts = self._pending_contacts.pop(path.stamp, [])
            marked = self._pending_mark is not None and self.clock() <= self._pending_mark
            self._pending_mark = None
            plan_times, plan_points = (None, None) if plan is None else plan
            if plan_times is None:
                plan_points = None     # a plan without stamps cannot extend a timed rollout
            rollout_id = self.store.add(
                positions, times, frame_id=self.frame_id, source="rollout", stamp=path.stamp,
                label="negative" if marked else None,
                contacts=contacts_with_index(contacts, positions, times),
                plan=plan_points, plan_times=plan_times)
        self._store_frames.add(self.frame_id)
        self.publish_markers()
        if marked:
            reply = self._accept(f"rollout {rollout_id} stored and marked negative (the mark "
                                 f"came first); {self._counts_text()}", rollout_id)
            if self.retrain_on_negative:
                self.request_retrain()
            return reply
        return self._accept(f"rollout {rollout_id} stored ({len(positions)} poses, "
                            f"{len(contacts)} contacts)", rollout_id)

    def add_contacts(self, stamp, contacts):
        """Attach contacts to the rollout with header stamp ``stamp`` (or keep them for it)."""
        contacts = list(contacts)
        with self._lock:
            row = self.store.find_by_stamp(stamp, tol=1e-6)
            if row is None:
                self._pending_contacts.put(stamp, contacts)
                return Reply(True, "contacts kept for their rollout")
            if contacts:
                indexed = contacts_with_index(contacts, row.points, row.times)
                self.store.set_contacts(row.id, indexed)
        if contacts:
            self.publish_markers()
        return Reply(True, f"{len(contacts)} contacts attached to rollout {row.id}", row.id)

    def mark_negative(self):
        """Mark the most recent rollout as a negative demonstration."""
        with self._lock:
            latest = self.store.latest(source="rollout")
            if latest is None or latest.label is not None:
                self._pending_mark = self.clock() + self.mark_timeout
                return self._refuse(f"no unmarked rollout yet: the next rollout within "
                                    f"{self.mark_timeout:g} s will be marked negative")
            self.store.set_label(latest.id, "negative")
        self.publish_markers()
        reply = self._accept(f"rollout {latest.id} marked negative "
                             f"({len(latest.contacts)} contacts); {self._counts_text()}",
                             latest.id)
        if self.retrain_on_negative:
            self.request_retrain()
        return reply

    # ------------------------------------------------------------------ training
    def negative_of(self, demo):
        """Return the negative demonstration a stored one stands for (:func:`negative_of`)."""
        trained = self._trained
        return negative_of(demo, push=self.negative_push, window=self.negative_window,
                           duration=None if trained is None else float(trained[0].duration_))

    @property
    def target_push(self):
        """``settings.push``."""
        return self.settings.push

    @property
    def target_gain(self):
        """``settings.gain``."""
        return self.settings.gain

    @property
    def target_ramp(self):
        """``settings.ramp``."""
        return self.settings.ramp

    @property
    def target_margin(self):
        """``settings.margin`` (m)."""
        return self.settings.margin

    def target_negatives(self, model, rows):
        """Return the target loop's negatives of the stored negative ``rows`` (oldest first).

        As the core loop builds them (``settings``): the deficit of each rollout is its
        deepest contact plus ``settings.margin``, at least ``settings.deficit_floor`` of the
        positives' spread.
        """
        from pndmp_core.dagger import demos_spread

        s = self.settings
        floor = s.deficit_floor * demos_spread(model.positive_paths_, model.n_points)
        return target_negatives(model, rows, duration=float(model.duration_), margin=s.margin,
                                least_deficit=floor, **s.negatives_kwargs())

    @property
    def fit_params(self):
        """The ``PNDMP`` parameters of a fresh fit: ``model_params`` over the loop's own.

        In ``target`` mode the model is fitted with what the DAgger target loop sets before it
        refits (:meth:`pndmp_core.dagger.TargetLoopSettings.model_params`: no trust region)
        (``settings``) and :data:`TARGET_REFIT` (none), so that the node trains exactly the model
        the obstacles benchmark measures for the target loop (``test_ros_collector_retrain``
        holds the two equal); an explicit ``model_params`` entry wins.
        """
        params = {}
        if self.negative_mode == "target":
            params.update(TARGET_REFIT)
            params.update(self.settings.model_params())
        params.update(self.model_params)
        return params

    def training_set(self, model=None):
        """``(positives, negatives, positive_ids, negative_ids)`` from the store.

        In target mode the negatives need a fitted model (its lambda = 0 plans): ``model``,
        else the last trained one; without either they are built as informative ones. The
        ids are then those of every negative row, not aligned with the (fewer) negatives.
        """
        pos_rows, neg_rows = self.store.labelled()
        # orientation is learned when every positive carries it (all recorded), else not
        oriented = bool(pos_rows) and all(r.orientations is not None for r in pos_rows)
        positives = [r.as_training_demo(with_orientations=oriented) for r in pos_rows]
        if model is None and self._trained is not None:
            model = self._trained[0]
        if self.negative_mode == "target" and model is not None:
            try:
                negatives = self.target_negatives(model, neg_rows)
                return positives, negatives, [r.id for r in pos_rows], [r.id for r in neg_rows]
            except ValueError as exc:
                self.log.warning(f"target negatives failed, informative ones used: {exc}")
        negatives, neg_ids = [], []
        for r in neg_rows:
            try:
                negatives.append(self.negative_of(r))
                neg_ids.append(r.id)
            except ValueError as exc:
                self.log.warning(f"negative {r.id} left out of training: {exc}")
        return positives, negatives, [r.id for r in pos_rows], neg_ids

    def request_retrain(self):
        """Queue a retrain on the worker thread; returns a Future of its :class:`Reply`.

        A request made while another is still queued shares that one.
        """
        with self._lock:
            if self._queued is not None and not self._queued.running() \
                    and not self._queued.done():
                return self._queued
            try:
                self._queued = self._worker.submit(self.retrain)
            except RuntimeError:
                done = concurrent.futures.Future()
                done.set_result(Reply(False, "retrain refused: the collector is shutting down"))
                return done
            return self._queued

    def retrain(self):
        """PNEM on all labelled data, warm-started; save, publish, return a :class:`Reply`.

        Runs on the caller's thread (the worker calls it; tests may call it directly).
        """
        with self._train_lock:
            t0 = time.perf_counter()
            try:
                positives, negatives, pos_ids, neg_ids = self.training_set()
                if not positives:
                    return self._refuse(
                        f"retrain needs at least one positive demonstration, got 0 "
                        f"({len(negatives)} negatives); label one with "
                        f"label_demonstration first")
                model, how = self._fit(positives, negatives, pos_ids, neg_ids)
                text = dumps_model(model)
                folder = os.path.dirname(os.path.abspath(self.model_path))
                os.makedirs(folder, exist_ok=True)
                atomic_write_text(self.model_path, text)
                self.store.record_model(self.model_path, pos_ids, neg_ids, note=how)
                self._trained = (model, set(pos_ids), set(neg_ids))
            except (ValueError, TypeError, FloatingPointError, np.linalg.LinAlgError,
                    OSError) as exc:
                return self._refuse(f"retrain failed, model unchanged: {exc}")
            elapsed = time.perf_counter() - t0
            self._emit_model(text)
            self.publish_markers()     # the informative negatives are cut at the new duration
            return self._accept(f"model trained ({how}) on {len(positives)} positives and "
                                f"{len(negatives)} negatives in {elapsed:.2f} s, saved to "
                                f"{self.model_path}")

    def _fit(self, positives, negatives, pos_ids, neg_ids):
        if self.negative_mode == "target" and neg_ids:
            return self._fit_target(positives, pos_ids, neg_ids)
        trained = self._trained
        if trained is not None:
            model, seen_pos, seen_neg = trained
            if seen_pos <= set(pos_ids) and seen_neg <= set(neg_ids):
                new_pos = [d for i, d in zip(pos_ids, positives) if i not in seen_pos]
                new_neg = [d for i, d in zip(neg_ids, negatives) if i not in seen_neg]
                warm = PNDMP.from_dict(model.to_dict())     # never mutate the last good one
                warm.partial_fit(positives=new_pos, negatives=new_neg)
                return warm, (f"warm start, +{len(new_pos)} positives, "
                              f"+{len(new_neg)} negatives")
        model = PNDMP(**self.fit_params).fit(positives, negatives)
        return model, "fresh fit"

    def _fit_target(self, positives, pos_ids, neg_ids):
        """Fit the positives (warm when possible), then refit with the target negatives."""
        trained = self._trained
        how = None
        if trained is not None:
            model, seen_pos, seen_neg = trained
            if seen_pos <= set(pos_ids) and seen_neg <= set(neg_ids):
                new_pos = [d for i, d in zip(pos_ids, positives) if i not in seen_pos]
                base = PNDMP.from_dict(model.to_dict())     # never mutate the last good one
                if new_pos:
                    base.partial_fit(positives=new_pos)
                how = (f"warm start, +{len(new_pos)} positives, "
                       f"+{len(set(neg_ids) - seen_neg)} negatives")
        if how is None:
            base = PNDMP(**self.fit_params).fit(positives)
            how = "fresh fit"
        _, neg_rows = self.store.labelled()
        rows = [r for r in neg_rows if r.id in set(neg_ids)]
        base.set_params(**self.settings.model_params())     # as dagger() refits (no trust region)
        base.partial_fit(negatives=self.target_negatives(base, rows), replace_negatives=True)
        return base, how

    def stored_contacts(self):
        """Return the negative rollouts' contacts as :class:`pndmp_core.dagger.StoredContacts`.

        Each contact's tip position is the rollout's sample at the contact (its ``index``);
        the margin is ``target_margin``. What the plan service's guard plans against.
        """
        from pndmp_core.dagger import StoredContacts

        tips, normals, depths = [], [], []
        _, neg_rows = self.store.labelled()
        for row in neg_rows:
            if row.source != "rollout":
                continue
            for c in row.contacts:
                index = int(c.get("index", -1))
                if 0 <= index < len(row.points) and float(c.get("depth", 0.0)) > 0:
                    tips.append(row.points[index])
                    normals.append(c["normal"])
                    depths.append(float(c["depth"]))
        dims = 3 if not tips else len(tips[0])
        return StoredContacts(np.reshape(tips, (len(tips), dims)),
                              np.reshape(normals, (len(tips), dims)), depths,
                              margin=self.target_margin)

    def _emit_model(self, text):
        for listener in list(self.model_listeners):
            listener(text)
        if self.publish is not None and self.factory is not None:
            # the constraints first: a server that has the new model has them too
            self._constraints_seq = getattr(self, "_constraints_seq", 0) + 1
            data = dict(self.stored_contacts().to_json(), retrain=self._constraints_seq,
                        settings=self.settings.to_dict())
            self.publish("constraints", self.factory.make("std_msgs/msg/String",
                                                          data=json.dumps(data)))
            self.publish("model", self.factory.make("std_msgs/msg/String", data=text))

    # ------------------------------------------------------------------ markers
    def markers(self):
        """Build the ``demonstrations_markers`` MarkerArray of the store as it is now."""
        demos = self.store.list()
        displaced = {}
        trained = self._trained
        duration = None if trained is None else float(trained[0].duration_)
        for d in demos:
            if d.source != "rollout" or d.label != "negative" or not d.contacts:
                continue
            key = (d.id, len(d.contacts), duration)
            if key not in self._displaced_cache:
                try:
                    negative = self.negative_of(d)["positions"]
                    plain = self.negative_of(dataclasses.replace(d, contacts=[]))["positions"]
                    self._displaced_cache[key] = displaced_part(negative, plain)
                except ValueError as exc:
                    self.log.warning(f"markers: negative {d.id} not shown: {exc}")
                    self._displaced_cache[key] = np.zeros((0, 3))
            displaced[d.id] = self._displaced_cache[key]
        return demonstration_markers(self.factory, demos, displaced=displaced,
                                     cache=self._marker_cache)

    def publish_markers(self):
        """Publish :meth:`markers` on ``demonstrations_markers`` (no-op without a publisher)."""
        if self.publish is None or self.factory is None:
            return
        with self._markers_lock:      # one array at a time, so the newest one is published last
            self.publish("demonstrations_markers", self.markers())

    # ------------------------------------------------------------------ messages
    def on_demonstration(self, msg):
        """nav_msgs/Path on ``demonstrations``."""
        try:
            path = cv.path_to_arrays(msg, max_poses=self.max_poses)
        except ValueError as exc:
            return self._refuse_demonstration(str(exc))
        return self.add_demonstration(path)

    def handle_label(self, request):
        """std_srvs/SetBool on ``label_demonstration``."""
        reply = self.label(bool(request.data))
        return self.factory.make("std_srvs/srv/SetBool_Response", success=reply.ok,
                                 message=reply.message)

    def on_execute(self, msg):
        """nav_msgs/Path on ``execute`` (remembered as the plan of its rollout)."""
        try:
            self.add_plan(cv.path_to_arrays(msg, max_poses=self.max_poses))
        except ValueError as exc:
            self.log.debug(f"execute path not remembered: {exc}")

    def on_rollout(self, msg):
        """nav_msgs/Path on ``rollouts``."""
        try:
            path = cv.path_to_arrays(msg, max_poses=self.max_poses)
        except ValueError as exc:
            return self._refuse(f"rollout refused, nothing stored: {exc}")
        return self.add_rollout(path)

    def on_rollout_contacts(self, msg):
        """nav_msgs/Path of contacts on ``rollout_contacts`` (a PoseArray is read too)."""
        try:
            contacts = cv.contacts_from_message(msg)
            for c in contacts:
                if not (np.all(np.isfinite(c["point"])) and np.isfinite(c["depth"])):
                    raise ValueError("contact points must be finite, got NaN or inf.")
                c["index"] = -1
        except ValueError as exc:
            return self._refuse(f"rollout contacts refused: {exc}")
        return self.add_contacts(cv.header_to_seconds(msg.header), contacts)

    # ------------------------------------------------------------------ recording
    def configure_recording(self, *, base_frame="", tip_frame="", joint_names=(), urdf=None):
        """Enable ``record_demonstration``: the tip's poses from ``joint_states``.

        The kinematics come from ``urdf`` (text) when given, else from the first
        ``robot_description`` message. Returns the :class:`DemoRecorder`.
        """
        from .arm import DemoRecorder

        self.recorder = DemoRecorder(self.add_demonstration, frame_id=self.frame_id,
                                     base_frame=base_frame, tip_frame=tip_frame,
                                     joint_names=joint_names, log=self.log)
        if urdf is not None:
            self.recorder.set_robot_description(urdf)
        return self.recorder

    def on_robot_description(self, msg):
        """std_msgs/String on ``robot_description`` (latched): the recording's kinematics."""
        recorder = getattr(self, "recorder", None)
        if recorder is not None and recorder.chain is None:
            recorder.set_robot_description(msg.data)

    def on_joint_state(self, msg):
        """sensor_msgs/JointState on ``joint_states``: a sample while recording."""
        recorder = getattr(self, "recorder", None)
        if recorder is not None:
            recorder.on_joint_state(msg)

    def handle_record(self, request, now=None):
        """std_srvs/SetBool on ``record_demonstration``: true starts, false stops and stores."""
        recorder = getattr(self, "recorder", None)
        if recorder is None:
            ok, message = False, "recording is not configured on this collector"
        else:
            ok, message = recorder.record(bool(request.data), self.clock() if now is None
                                          else now)
        (self.log.info if ok else self.log.warning)(f"record_demonstration: {message}")
        return self.factory.make("std_srvs/srv/SetBool_Response", success=ok, message=message)

    def on_mark_negative(self, msg):
        """std_msgs/Empty on ``mark_negative``."""
        return self.mark_negative()

    def handle_retrain(self, request):
        """std_srvs/Trigger on ``retrain``: waits for the worker, not on it."""
        reply = self.request_retrain().result()
        return self.factory.make("std_srvs/srv/Trigger_Response", success=reply.ok,
                                 message=reply.message)

    # ------------------------------------------------------------------ helpers
    def _counts_text(self):
        c = self.store.counts()
        return (f"{c['positive']} positive, {c['negative']} negative, {c['unlabelled']} "
                f"unlabelled")

    def _accept(self, message, demo_id=None):
        self.log.info(message)
        return Reply(True, message, demo_id)

    def _refuse(self, message):
        self.log.warning(message)
        return Reply(False, message)
