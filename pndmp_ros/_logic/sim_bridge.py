"""The simulation bridge's behaviour: play ``execute`` paths, report rollouts, render.

Wraps a :class:`pndmp_sim_bridge.SimBridgeCore`. For every accepted ``execute`` path it
publishes, in this order, ``rollout_contacts`` (PoseArray, empty when there was no contact),
``rollout_collided`` (Bool), ``rollouts`` (the executed path) and, on a collision when
``auto_mark_collisions`` is set, ``mark_negative``. All three rollout messages carry the
``execute`` message's header stamp, which is how the collector matches them (and the plan).
The camera timer publishes ``camera/image_raw`` (rgb8), ``camera/depth`` (32FC1, metres),
``camera/camera_info`` and ``joint_states`` with one stamp.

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
    log : logger-like, optional
    """

    def __init__(self, bridge, factory, *, publish, frame_id="world",
                 camera_frame="camera_optical_frame", max_poses=10000,
                 auto_mark_collisions=False, mode="kinematic", log=None):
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
        self.log = log if log is not None else _log
        self.n_rollouts = 0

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
        """nav_msgs/Path on ``execute``: play it, publish the rollout. Returns the Outcome."""
        try:
            path = cv.path_to_arrays(msg, max_poses=self.max_poses)
            outcome = self.execute(path)
        except (BadInput, ValueError) as exc:
            self.log.warning(f"execute refused, nothing played: {exc}")
            return None
        stamp = cv.header_to_seconds(msg.header)
        base = float(path.stamps[0]) if len(path.stamps) else stamp
        f = self.factory
        self.publish("rollout_contacts", cv.contacts_to_pose_array(
            f, outcome.contacts, frame_id=self.frame_id, stamp=stamp))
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
        names, positions, velocities = self.bridge.joint_state()
        self.publish("joint_states", cv.joint_state(f, names, positions, velocities,
                                                    stamp=now))
        return camera
