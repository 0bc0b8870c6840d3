"""The simulation bridge's behaviour: play ``execute`` paths, report rollouts, render.

Wraps a :class:`pndmp_sim_bridge.SimBridgeCore`. For every accepted ``execute`` path it
publishes, in this order, ``rollout_contacts`` (a Path of contacts, empty when none),
``rollout_collided`` (Bool), ``rollouts`` (the executed path) and, on a collision when
``auto_mark_collisions`` is set, ``mark_negative``. All three rollout messages carry the
``execute`` message's header stamp, which is how the collector matches them (and the plan).
The camera timer publishes ``camera/image_raw`` (rgb8), ``camera/depth`` (32FC1, metres),
``camera/camera_info`` with one stamp; the joint-state timer publishes ``joint_states``.

Like a real arm under ros2_control, the bridge also takes ``joint_trajectory``
(trajectory_msgs/JointTrajectory, the topic interface of a joint_trajectory_controller): it
checks the joint path for contacts at once (kinematic playback, no IK), then moves the arm along
it in real time, one joint-state tick at a time (``joint_states`` at ``joint_state_rate``), and
when the last point's ``time_from_start`` has passed it publishes ``rollout_contacts``,
``rollout_collided`` and, on a collision with ``auto_mark_collisions``, ``mark_negative``, all
stamped with the trajectory's header stamp. The executed tip path (``rollouts``) comes from
whoever records ``joint_states`` (the arm executor), as on a real arm. It publishes the arm's
URDF on ``robot_description`` (latched), as robot_state_publisher does.

PyBullet is not thread-safe: the node runs every callback of this class in one callback
group, so calls never overlap.
"""
from __future__ import annotations

import logging

import numpy as np

from .. import conversions as cv
from ..validation import BadInput, check_path

__all__ = ["SimBridgeNodeCore", "parse_obstacles"]

_log = logging.getLogger(__name__)

DEFAULT_STEP = 0.01   # s between poses of a path sent without stamps


def parse_obstacles(text):
    """Parse the ``obstacles`` parameter: ``"hx hy hz x y z; ..."`` -> boxes (m).

    Each box is six numbers, its half extents then its centre in the world frame, metres;
    boxes are separated by ``;``; an empty text means no obstacle.

    Returns
    -------
    list of (half_extents (3,), center (3,))

    Raises
    ------
    ValueError
        A box that is not six numbers, or has a half extent that is not positive.
    """
    boxes = []
    for k, part in enumerate(p for p in str(text).split(";") if p.strip()):
        try:
            values = [float(v) for v in part.replace(",", " ").split()]
        except ValueError:
            raise ValueError(f"obstacle {k} ({part.strip()!r}): expected six numbers "
                             "'hx hy hz x y z' (m).") from None
        if len(values) != 6 or not np.all(np.isfinite(values)):
            raise ValueError(f"obstacle {k} ({part.strip()!r}): expected six finite numbers "
                             f"'hx hy hz x y z' (m), got {len(values)}.")
        if min(values[:3]) <= 0:
            raise ValueError(f"obstacle {k}: half extents must be positive, got "
                             f"{values[:3]}.")
        boxes.append((np.array(values[:3]), np.array(values[3:])))
    return boxes


class SimBridgeNodeCore:
    """Executes paths on the simulated Panda and publishes what happened.

    Parameters
    ----------
    bridge : SimBridgeCore
    factory : MessageFactory
    publish : callable
        ``publish(endpoint_name, msg)``.
    frame_id : str, default="world"
    camera_frame : str, default="camera_optical_frame"
    max_poses : int, default=10000
    auto_mark_collisions : bool, default=False
        Publish ``mark_negative`` after a collided rollout.
    mode : {"kinematic", "physics"}, default="kinematic"
    execute_paths : bool, default=True
        Play ``execute`` Paths; False leaves them to an arm executor (joint trajectories).
    log : logger-like, optional
    """

    def __init__(self, bridge, factory, *, publish, frame_id="world",
                 camera_frame="camera_optical_frame", max_poses=10000,
                 auto_mark_collisions=False, mode="kinematic", execute_paths=True,
                 log=None):
        if mode not in ("kinematic", "physics"):
            raise ValueError(f"mode must be 'kinematic' or 'physics', got {mode!r}.")
        self.bridge = bridge
        self.factory = factory
        self.publish = publish
        self.frame_id = str(frame_id)
        self.camera_frame = str(camera_frame)
        self.max_poses = int(max_poses)
        self.auto_mark_collisions = bool(auto_mark_collisions)
        self.mode = mode
        self.execute_paths = bool(execute_paths)
        self.log = log if log is not None else _log
        self.n_rollouts = 0
        self._active = None             # the joint trajectory being played, a dict
        self.arm_joint_names = list(bridge.arm_joint_names)

    def execute(self, path):
        """Play a :class:`PathArrays` from the rest pose; returns the Outcome.

        Every rollout starts with the arm at its rest pose (as a controller that first moves
        the arm to the plan's start would leave it), so that the same plan gives the same
        rollout whatever was executed before. Raises :class:`BadInput` for a bad path.
        """
        times, positions = check_path(path, expected_frame=self.frame_id,
                                      max_poses=self.max_poses, name="execute")
        if times is None:
            times = np.arange(len(positions)) * DEFAULT_STEP
        self.bridge.scene.reset_robot()
        return self.bridge.execute(times, positions, mode=self.mode)

    def on_execute(self, msg):
        """nav_msgs/Path on ``execute``: play it, publish the rollout. Returns the Outcome.

        With ``execute_paths`` false (an arm executor turns plans into joint trajectories)
        the Path is ignored.
        """
        if not self.execute_paths:
            return None
        try:
            path = cv.path_to_arrays(msg, max_poses=self.max_poses)
            outcome = self.execute(path)
        except (BadInput, ValueError) as exc:
            self.log.warning(f"execute refused, nothing played: {exc}")
            return None
        stamp = cv.header_to_seconds(msg.header)
        base = float(path.stamps[0]) if len(path.stamps) else stamp
        f = self.factory
        self.publish("rollout_contacts", cv.contacts_to_path(
            f, outcome.contacts, frame_id=self.frame_id, stamp=stamp, times=outcome.times))
        self.publish("rollout_collided", f.make("std_msgs/msg/Bool", data=not outcome.success))
        times = np.asarray(outcome.times, float)
        rel = times - times[0] if len(times) else times
        self.publish("rollouts", cv.arrays_to_path(f, rel, outcome.executed_path,
                                                   frame_id=self.frame_id, stamp=stamp,
                                                   pose_base=base))
        self.n_rollouts += 1
        if outcome.success:
            self.log.info(f"rollout {self.n_rollouts}: {len(outcome.executed_path)} poses, no "
                          f"contact (min clearance {outcome.min_clearance * 1000:.1f} mm)")
        else:
            first = min(outcome.contacts, key=lambda c: c.index)
            self.log.warning(f"rollout {self.n_rollouts} collided at pose {first.index} "
                             f"({len(outcome.contacts)} contacts, depth up to "
                             f"{max(c.depth for c in outcome.contacts) * 1000:.1f} mm)")
            if self.auto_mark_collisions:
                self.publish("mark_negative", f.make("std_msgs/msg/Empty"))
        return outcome

    def on_camera_timer(self, now):
        """Render and publish one camera frame and the joint states, stamped ``now``."""
        rgb, depth, camera = self.bridge.render_camera()
        f = self.factory
        self.publish("camera/image_raw", cv.array_to_image(
            f, rgb, "rgb8", frame_id=self.camera_frame, stamp=now))
        self.publish("camera/depth", cv.array_to_image(
            f, depth, "32FC1", frame_id=self.camera_frame, stamp=now))
        self.publish("camera/camera_info", cv.camera_model_to_info(
            f, camera, frame_id=self.camera_frame, stamp=now))
        return camera

    # ------------------------------------------------------------------ a real arm's topics
    def publish_robot_description(self):
        """Publish the arm's URDF on ``robot_description`` (latched); returns its length."""
        text = self.bridge.scene.urdf_text()
        self.publish("robot_description", self.factory.make("std_msgs/msg/String", data=text))
        return len(text)

    def on_joint_trajectory(self, msg):
        """trajectory_msgs/JointTrajectory on ``joint_trajectory``: check it, then play it.

        Returns the Outcome of the contact check, or None when the trajectory is refused
        (logged): no point, a Panda arm joint missing from ``joint_names``, points without
        positions for every joint, times not strictly increasing, non-finite values.
        """
        try:
            times, joints = self._joint_path(msg)
        except ValueError as exc:
            self.log.warning(f"joint_trajectory refused, nothing played: {exc}")
            return None
        before = self.bridge.scene.arm_positions()
        outcome = self.bridge.execute_joints(times, joints)
        self.bridge.set_arm_positions(before)           # the arm has not moved yet
        if self._active is not None:
            self.log.warning("joint_trajectory: a new trajectory replaces the one playing")
        self._active = {"start": None, "times": times, "joints": joints, "outcome": outcome,
                        "stamp": cv.header_to_seconds(msg.header)}
        self.log.info(f"joint_trajectory: {len(times)} points over {times[-1]:.2f} s")
        return outcome

    def _joint_path(self, msg):
        names = list(msg.joint_names)
        missing = [n for n in self.arm_joint_names if n not in names]
        if missing:
            raise ValueError(f"joint_names must name every arm joint "
                             f"({', '.join(self.arm_joint_names)}); missing: "
                             f"{', '.join(missing)}.")
        if len(msg.points) == 0:
            raise ValueError("a joint trajectory needs at least one point, got none.")
        index = [names.index(n) for n in self.arm_joint_names]
        times, joints = [], []
        for k, point in enumerate(msg.points):
            positions = np.asarray(point.positions, float)
            if positions.shape != (len(names),):
                raise ValueError(f"point {k} must have {len(names)} positions, got "
                                 f"{positions.shape[0]}.")
            times.append(point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec)
            joints.append(positions[index])
        times, joints = np.array(times), np.array(joints)
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(joints))):
            raise ValueError("time_from_start and positions must be finite.")
        if len(times) > 1 and np.any(np.diff(times) <= 0):
            k = int(np.argmax(np.diff(times) <= 0)) + 1
            raise ValueError(f"time_from_start must increase strictly; point {k} is at "
                             f"{times[k]:g} s after {times[k - 1]:g} s.")
        return times, joints

    def on_joint_state_timer(self, now):
        """Advance the playing joint trajectory to ``now`` (s) and publish ``joint_states``.

        Returns the Outcome when the trajectory ended at this tick (its report published).
        """
        active, ended = self._active, None
        velocities = None
        if active is not None:
            if active["start"] is None:
                active["start"] = now - active["times"][0]
            t = now - active["start"]
            times, joints = active["times"], active["joints"]
            q = np.array([np.interp(t, times, joints[:, i]) for i in range(joints.shape[1])])
            self.bridge.set_arm_positions(q)
            if len(times) > 1 and t < times[-1]:
                k = int(np.clip(np.searchsorted(times, t) - 1, 0, len(times) - 2))
                velocities = (joints[k + 1] - joints[k]) / (times[k + 1] - times[k])
            if t >= times[-1]:
                ended = active["outcome"]
                self._active = None
                self._report(ended, active["stamp"])
        names, positions, joint_velocities = self.bridge.joint_state()
        if velocities is not None:
            joint_velocities = np.concatenate([velocities, joint_velocities[len(velocities):]])
        else:
            joint_velocities = np.zeros_like(positions)
        self.publish("joint_states", cv.joint_state(self.factory, names, positions,
                                                    joint_velocities, stamp=now))
        return ended

    def _report(self, outcome, stamp):
        """Publish a joint trajectory's contacts, collided flag and (auto) mark_negative."""
        f = self.factory
        # the contacts' times are the trajectory's (time_from_start), which is the clock of
        # the executor's recording from joint_states to within a tick
        self.publish("rollout_contacts", cv.contacts_to_path(
            f, outcome.contacts, frame_id=self.frame_id, stamp=stamp, times=outcome.times))
        self.publish("rollout_collided", f.make("std_msgs/msg/Bool", data=not outcome.success))
        self.n_rollouts += 1
        if outcome.success:
            self.log.info(f"joint trajectory {self.n_rollouts}: no contact (min clearance "
                          f"{outcome.min_clearance * 1000:.1f} mm)")
            return
        first = min(outcome.contacts, key=lambda c: c.index)
        self.log.warning(f"joint trajectory {self.n_rollouts} collided at point {first.index} "
                         f"({len(outcome.contacts)} contacts, depth up to "
                         f"{max(c.depth for c in outcome.contacts) * 1000:.1f} mm)")
        if self.auto_mark_collisions:
            self.publish("mark_negative", f.make("std_msgs/msg/Empty"))
