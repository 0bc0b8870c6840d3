"""A real arm's two ends: tip poses from ``joint_states``, plans sent as joint trajectories.

- :func:`chain_from_description` builds the arm's kinematics (:mod:`pndmp_kinematics`) from the
  URDF text that robot_state_publisher latches on ``robot_description``.
- :class:`TipRecorder` turns ``sensor_msgs/JointState`` samples into the tip frame's poses
  (forward kinematics), for the collector's ``record_demonstration`` and the executor's
  rollouts.
- :class:`DemoRecorder` is the collector's ``record_demonstration``: start, sample
  ``joint_states``, stop, and hand the tip's pose path to the collector's own validation and
  store, exactly as a published demonstration.
- :class:`ArmExecutorCore` takes the ``execute`` Path, solves IK along it from the arm's current
  joint state and publishes a ``trajectory_msgs/JointTrajectory`` on ``joint_trajectory``
  (positions, velocities, ``time_from_start`` from the plan's stamps, the controller's joint
  names), which a launch remaps onto ``/<controller>/joint_trajectory`` (ros2_control's
  joint_trajectory_controller topic interface). While the arm moves it records the executed tip
  path from ``joint_states`` and publishes it on ``rollouts`` with the ``execute`` stamp, so
  the DAgger loop works unchanged on a real arm. An unreachable plan is refused with the
  waypoint and the reason, and nothing is sent to the arm.

Poses are in the base frame of the chain, which must be the frame of the paths (``frame_id``).
Lengths in m, angles in rad, times in s, quaternions (x, y, z, w).
"""
from __future__ import annotations

import logging
import threading

import numpy as np

from pndmp_kinematics import KinematicChain, UnreachableWaypointError, URDFError

from .. import conversions as cv
from ..validation import BadInput, check_path

__all__ = ["ArmExecutorCore", "DemoRecorder", "TipRecorder", "chain_from_description"]

_log = logging.getLogger(__name__)


def chain_from_description(urdf, base_frame="", tip_frame="", joint_names=()):
    """Build the :class:`KinematicChain` from ``base_frame`` to ``tip_frame`` of a URDF text.

    Empty ``base_frame`` means the URDF's root; empty ``tip_frame`` its one leaf; empty
    ``joint_names`` the chain's movable joints from the base. Raises ``URDFError``.
    """
    return KinematicChain.from_urdf(urdf, base_frame or None, tip_frame or None,
                                    joint_names=list(joint_names) or None)


class TipRecorder:
    """Collects the tip's poses from joint states between :meth:`start` and :meth:`stop`.

    Parameters
    ----------
    chain : KinematicChain
    """

    def __init__(self, chain):
        self.chain = chain
        self.recording = False
        self.times, self.positions, self.orientations = [], [], []
        self.started_at = None
        self.first_stamp = None

    def start(self, now):
        """Start a recording at ``now`` (s); an earlier one is discarded."""
        self.recording = True
        self.started_at = float(now)
        self.times, self.positions, self.orientations = [], [], []

    def add(self, names, positions, stamp):
        """Add one joint state (names, positions, stamp s) while recording.

        Raises ``ValueError`` naming the missing joints when the state lacks a chain joint.
        """
        if not self.recording:
            return False
        q = self.chain.joint_vector(names, positions)
        p, quat = self.chain.forward(q)
        self.times.append(float(stamp))
        self.positions.append(p)
        self.orientations.append(quat)
        return True

    def stop(self):
        """End the recording; returns ``(times (n,) from 0, positions (n, 3), quats (n, 4))``.

        Samples with a repeated or earlier stamp are dropped (the stamps must increase).
        """
        self.recording = False
        if not self.times:
            return np.zeros(0), np.zeros((0, 3)), np.zeros((0, 4))
        t = np.asarray(self.times)
        keep = np.concatenate([[True], np.diff(np.maximum.accumulate(t)) > 0])
        keep &= t >= np.maximum.accumulate(t)
        t = t[keep]
        self.first_stamp = float(t[0])
        return (t - t[0], np.asarray(self.positions)[keep],
                np.asarray(self.orientations)[keep])


class _FromDescription:
    """The chain and a :class:`TipRecorder` from URDF text (the executor's and the recorder's).

    Uses the owner's ``base_frame``, ``tip_frame``, ``joint_names``, ``log`` and ``_lock``.
    """

    _what = "kinematics"

    def set_robot_description(self, urdf):
        """Build the chain from URDF text; returns it (None, logged, on a bad URDF)."""
        try:
            chain = chain_from_description(urdf, self.base_frame, self.tip_frame,
                                           self.joint_names)
        except URDFError as exc:
            self.log.error(f"robot_description refused: {exc}")
            return None
        with self._lock:
            self.chain, self.recorder = chain, TipRecorder(chain)
        self.log.info(f"{self._what}: {chain.base_link} -> {chain.tip_link}, joints "
                      f"{', '.join(chain.joint_names)}")
        return chain


class ArmExecutorCore(_FromDescription):
    """Plans in, joint trajectories out, rollouts recorded back (see the module docstring).

    Parameters
    ----------
    factory : MessageFactory
    publish : callable
        ``publish(endpoint_name, msg)``.
    frame_id : str, default="world"
        Frame of ``execute`` paths and of ``rollouts``: the chain's base frame.
    base_frame, tip_frame : str
        The chain's links (empty: the URDF's root / its one leaf).
    joint_names : sequence of str, default=()
        The controller's joints (empty: the chain's, from the base).
    settle_time : float, default=0.5
        s after the trajectory's end that the rollout keeps recording.
    max_poses : int, default=10000
    log : logger-like, optional
    """

    def __init__(self, factory, *, publish, frame_id="world", base_frame="", tip_frame="",
                 joint_names=(), settle_time=0.5, max_poses=10000, log=None):
        self.factory = factory
        self.publish = publish
        self.frame_id = str(frame_id)
        self.base_frame = str(base_frame)
        self.tip_frame = str(tip_frame)
        self.joint_names = tuple(joint_names)
        self.settle_time = float(settle_time)
        self.max_poses = int(max_poses)
        self.log = log if log is not None else _log
        self.chain = None
        self.recorder = None
        self._joint_state = None          # (names, positions, stamp)
        self._rollout = None              # {"stamp", "end"} of the trajectory being recorded
        self._lock = threading.Lock()

    # ------------------------------------------------------------------ inputs
    def on_robot_description(self, msg):
        """std_msgs/String on ``robot_description`` (latched)."""
        return self.set_robot_description(msg.data)

    def on_joint_state(self, msg):
        """sensor_msgs/JointState on ``joint_states``: the current state, and the rollout."""
        names, positions = list(msg.name), np.asarray(msg.position, float)
        stamp = cv.header_to_seconds(msg.header)
        with self._lock:
            self._joint_state = (names, positions, stamp)
            if self._rollout is not None and self.recorder is not None:
                try:
                    self.recorder.add(names, positions, stamp)
                except ValueError as exc:
                    self.log.warning(f"joint state not recorded: {exc}")

    # ------------------------------------------------------------------ execute
    def plan_trajectory(self, path):
        """Solve IK along a :class:`PathArrays` from the current joint state.

        Returns ``(JointPath, times (n,) from 0)``; raises :class:`BadInput` with the reason
        (no URDF yet, no joint state yet, a bad path, or the first unreachable waypoint).
        """
        times, positions = check_path(path, expected_frame=self.frame_id,
                                      max_poses=self.max_poses, name="execute")
        if self.chain is None:
            raise BadInput("no robot_description received yet: the arm's kinematics are "
                           "unknown")
        if self._joint_state is None:
            raise BadInput("no joint_states received yet: the arm's current state is unknown")
        if times is None:
            raise BadInput("execute paths need pose stamps (the plan's timing)")
        names, current, _ = self._joint_state
        try:
            joint_path = self.chain.inverse_path(positions, path.orientations,
                                                 (names, current), times=times)
        except UnreachableWaypointError as exc:
            raise BadInput(f"unreachable plan: {exc}") from None
        except ValueError as exc:
            raise BadInput(f"IK failed: {exc}") from None
        return joint_path, times

    def on_execute(self, msg, now=None):
        """nav_msgs/Path on ``execute``: publish its joint trajectory; the message or None."""
        try:
            path = cv.path_to_arrays(msg, max_poses=self.max_poses)
            joint_path, times = self.plan_trajectory(path)
        except (BadInput, ValueError) as exc:
            self.log.warning(f"execute refused, nothing sent to the arm: {exc}")
            return None
        stamp = cv.header_to_seconds(msg.header)
        trajectory = self.joint_trajectory(joint_path, times, stamp)
        with self._lock:
            self.recorder.start(stamp if now is None else now)
            self._rollout = {"stamp": stamp, "duration": float(times[-1]), "start": now}
        self.publish("joint_trajectory", trajectory)
        self.log.info(f"execute: {len(times)} points over {times[-1]:.2f} s sent as a joint "
                      f"trajectory (IK error up to "
                      f"{joint_path.position_error.max() * 1000:.3f} mm)")
        return trajectory

    def joint_trajectory(self, joint_path, times, stamp):
        """``trajectory_msgs/JointTrajectory`` of a solved path (header stamp ``stamp``)."""
        f = self.factory
        secs, nanosecs = cv.seconds_to_sec_nanosec(times)
        velocities = joint_path.velocities
        points = [f.make("trajectory_msgs/msg/JointTrajectoryPoint",
                         positions=f.float64_seq(joint_path.positions[k]),
                         velocities=f.float64_seq(velocities[k]),
                         accelerations=f.float64_seq(np.zeros(0)),
                         effort=f.float64_seq(np.zeros(0)),
                         time_from_start=f.make("builtin_interfaces/msg/Duration",
                                                sec=int(secs[k]), nanosec=int(nanosecs[k])))
                  for k in range(len(times))]
        return f.make("trajectory_msgs/msg/JointTrajectory",
                      header=cv.make_header(f, stamp, self.frame_id),
                      joint_names=list(joint_path.joint_names), points=points)

    def on_timer(self, now):
        """Finish the rollout once the trajectory and ``settle_time`` have passed (s).

        Returns the published rollout Path, or None.
        """
        with self._lock:
            rollout = self._rollout
            if rollout is None:
                return None
            if rollout["start"] is None:
                rollout["start"] = now
            if now < rollout["start"] + rollout["duration"] + self.settle_time:
                return None
            self._rollout = None
            times, positions, orientations = self.recorder.stop()
        if len(times) < 2:
            self.log.warning(f"rollout of execute {rollout['stamp']:.3f}: {len(times)} joint "
                             "states while the arm moved, nothing published (is joint_states "
                             "streaming?)")
            return None
        msg = cv.arrays_to_path(self.factory, times, positions, frame_id=self.frame_id,
                                stamp=rollout["stamp"], orientations=orientations)
        self.publish("rollouts", msg)
        self.log.info(f"rollout of execute {rollout['stamp']:.3f}: {len(times)} poses over "
                      f"{times[-1]:.2f} s")
        return msg


STILL_TOLERANCE = 5e-4   # m: a recording's ends closer than this to its first/last pose


def trim_still_ends(times, positions, orientations, started, tolerance=STILL_TOLERANCE):
    """Drop the still samples at both ends of a recording (before and after the motion).

    An operator starts the recording, pauses, guides the arm, pauses and stops it: the
    samples within ``tolerance`` (m) of the first pose before the motion, and of the last pose
    after it, are dropped except one at each end, so that the demonstration's timing is the
    motion's. Returns ``(times from 0, positions, orientations, first stamp)``; a recording
    that never leaves ``tolerance`` is returned as it is (the motion check refuses it).
    """
    moved_from_start = np.linalg.norm(positions - positions[0], axis=1) > tolerance
    moved_from_end = np.linalg.norm(positions - positions[-1], axis=1) > tolerance
    if not moved_from_start.any() or not moved_from_end.any():
        return times, positions, orientations, started
    lo = max(int(np.argmax(moved_from_start)) - 1, 0)
    hi = min(len(times) - 1 - int(np.argmax(moved_from_end[::-1])) + 1, len(times) - 1)
    keep = slice(lo, hi + 1)
    t = times[keep]
    return t - t[0], positions[keep], orientations[keep], started + float(times[lo])


class DemoRecorder(_FromDescription):
    """``record_demonstration`` (std_srvs/SetBool): true starts, false stops and stores.

    Parameters
    ----------
    store_demonstration : callable
        ``store_demonstration(PathArrays, with_orientations=True) -> Reply``: the
        collector's ``add_demonstration`` (validation and store of a published
        demonstration), keeping the recorded tip orientations.
    frame_id : str
        Frame of the stored path (the chain's base frame).
    base_frame, tip_frame : str
    joint_names : sequence of str
        Empty: the chain's joints.
    log : logger-like, optional
    """

    _what = "recording kinematics"

    def __init__(self, store_demonstration, *, frame_id="world", base_frame="", tip_frame="",
                 joint_names=(), still_tolerance=STILL_TOLERANCE, log=None):
        self.store_demonstration = store_demonstration
        self.still_tolerance = float(still_tolerance)
        self.frame_id = str(frame_id)
        self.base_frame, self.tip_frame = str(base_frame), str(tip_frame)
        self.joint_names = tuple(joint_names)
        self.log = log if log is not None else _log
        self.chain = None
        self.recorder = None
        self._error = None
        self._lock = threading.Lock()

    def on_joint_state(self, msg):
        """sensor_msgs/JointState: one sample while recording."""
        with self._lock:
            if self.recorder is None or not self.recorder.recording or self._error:
                return
            try:
                self.recorder.add(list(msg.name), np.asarray(msg.position, float),
                                  cv.header_to_seconds(msg.header))
            except ValueError as exc:
                self._error = str(exc)

    def record(self, start, now):
        """Start (``start`` true) or stop and store a recording; returns ``(ok, message)``."""
        with self._lock:
            if self.recorder is None:
                return False, ("no robot_description received yet (or urdf_file): the tip's "
                               "pose cannot be computed")
            if start:
                restarted = self.recorder.recording
                self.recorder.start(now)
                self._error = None
                return True, ("recording restarted, the earlier samples dropped" if restarted
                              else f"recording joint_states ({self.chain.tip_link} in "
                                   f"{self.chain.base_link})")
            if not self.recorder.recording:
                return False, "stop without start: call record_demonstration(true) first"
            error, self._error = self._error, None
            times, positions, orientations = self.recorder.stop()
            started = getattr(self.recorder, "first_stamp", now)
        if error:
            return False, f"recording refused, nothing stored: {error}"
        if len(times) < 2:
            return False, (f"recording refused, nothing stored: {len(times)} joint state(s) "
                           "while recording (is joint_states streaming, in this namespace?)")
        times, positions, orientations, started = trim_still_ends(
            times, positions, orientations, started, self.still_tolerance)
        extent = float(np.max(np.ptp(positions, axis=0)))
        path = cv.PathArrays(positions=positions, orientations=orientations,
                             stamps=started + times, frame_id=self.frame_id,
                             pose_frames=[""] * len(times), stamp=started)
        reply = self.store_demonstration(path, with_orientations=True)
        summary = (f"{len(times)} samples over {times[-1]:.2f} s, extent {extent * 1000:.1f} "
                   "mm")
        if not reply.ok:
            return False, f"recording refused ({summary}): {reply.message}"
        return True, f"recorded {summary}; {reply.message}"
