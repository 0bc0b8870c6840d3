"""``SimBridgeCore`` (what the ROS ``sim_bridge`` node wraps) and the DAgger ``PandaExecutor``.

Trajectories are 3-D grasp-target paths (panda_grasptarget, joint/link 11) with the hand
pointing down and a fixed yaw; :class:`SimBridgeCore` plays them (kinematic or physics) and
returns a :class:`pndmp_core.dagger.Outcome` whose contacts have normals from the robot into
the obstacle, so that the DAgger loop can build informative negatives (docs/method.md, 7.3).
"""
from __future__ import annotations

import logging

import numpy as np

from pndmp_core.dagger import Contact, Outcome, informative_negative

from ._camera import OverheadCamera
from ._playback import play_joints, play_path, solve_path_ik
from ._scene import ARM_JOINTS, DOWN_EULER, FINGER_JOINTS, FINGER_MAX_FORCE

__all__ = ["SimBridgeCore", "PandaExecutor"]

logger = logging.getLogger(__name__)


class SimBridgeCore:
    """Plays Cartesian trajectories on the scene's Panda and renders its camera.

    Parameters
    ----------
    scene : GraspScene
    yaw : float, default=0.0
        Default yaw (rad) of the downward grasp orientation.
    image_size : (int, int), optional
        Camera (width, height); the scene config's by default.
    """

    def __init__(self, scene, *, yaw=0.0, image_size=None):
        self.scene = scene
        self.yaw = float(yaw)
        w, h = image_size if image_size is not None else scene.config.image_size
        self.camera = OverheadCamera(scene, w, h)

    # ------------------------------------------------------------------ helpers
    def orientation(self, yaw=None):
        """Quaternion (4,) of the downward grasp orientation with ``yaw`` (rad)."""
        yaw = self.yaw if yaw is None else yaw
        return np.array(self.scene.client.getQuaternionFromEuler(
            (DOWN_EULER[0], DOWN_EULER[1], DOWN_EULER[2] + yaw)))

    def _orientations(self, orientation, n):
        if orientation is None:
            return np.tile(self.orientation(), (n, 1))
        o = np.asarray(orientation, float)
        if o.shape == (4,):
            return np.tile(o, (n, 1))
        if o.shape != (n, 4):
            raise ValueError(f"orientation must have shape (4,) or ({n}, 4), got {o.shape}.")
        return o

    def move_to(self, position, orientation=None):
        """Put the grasp target at ``position`` (3,) instantly (kinematic, no contact check)."""
        q, err = solve_path_ik(self.scene, np.asarray(position, float)[None],
                               self._orientations(orientation, 1))
        for j, qj in zip(ARM_JOINTS, q[0]):
            self.scene.client.resetJointState(self.scene.robot, j, qj)
        return float(err[0])

    def set_fingers(self, opening, *, physics=False, steps=120):
        """Set the finger opening (m per finger): instantly, or by position control."""
        c, robot = self.scene.client, self.scene.robot
        if not physics:
            for j in FINGER_JOINTS:
                c.resetJointState(robot, j, opening)
            return
        c.setJointMotorControlArray(robot, FINGER_JOINTS, c.POSITION_CONTROL,
                                    targetPositions=[opening] * 2,
                                    forces=[FINGER_MAX_FORCE] * 2)
        for _ in range(steps):
            c.stepSimulation()

    def hold_arm(self):
        """Command the arm to hold its current joint positions (physics)."""
        c, robot = self.scene.client, self.scene.robot
        c.setJointMotorControlArray(robot, ARM_JOINTS, c.POSITION_CONTROL,
                                    targetPositions=list(self.scene.arm_positions()),
                                    forces=[87.0] * 4 + [12.0] * 3)

    # ------------------------------------------------------------------ API
    def execute(self, times, positions, orientation=None, mode="kinematic", *, carry=False,
                fingers=None, stop_on_contact=None, ignore_fingers_bottle=False,
                safety_margin=0.0):
        """Play a grasp-target trajectory and report the outcome.

        Parameters
        ----------
        times : array-like of shape (n_steps,)
            Waypoint times, s.
        positions : array-like of shape (n_steps, 3)
            Grasp-target positions, m (world frame).
        orientation : array-like of shape (4,) or (n_steps, 4), optional
            Quaternion(s) (x, y, z, w); downward with ``self.yaw`` by default.
        mode : {"kinematic", "physics"}, default="kinematic"
        carry : bool, default=False
            The bottle is held (its contacts count as the robot's).
        fingers : float, optional
            Finger opening to command (m per finger).
        stop_on_contact : bool, optional
            Default: False for kinematic (every contact known), True for physics.
        ignore_fingers_bottle : bool, default=False
            Do not count finger contacts with the free bottle.
        safety_margin : float, default=0.0
            Required clearance (m); closer waypoints are contacts with the clearance deficit as
            depth (0: penetrations only).

        Returns
        -------
        Outcome
            ``success`` is no contact; ``contacts`` one per colliding waypoint (the deepest),
            normals from the robot into the obstacle; ``info`` holds per-contact link and
            obstacle names, the IK error and the wall time.
        """
        times = np.asarray(times, float)
        positions = np.asarray(positions, float)
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise ValueError(f"positions must have shape (n_steps, 3), got {positions.shape}.")
        if times.shape != (positions.shape[0],):
            raise ValueError(f"times must have shape ({positions.shape[0]},), got "
                             f"{times.shape}.")
        res = play_path(self.scene, positions, self._orientations(orientation, len(positions)),
                        mode=mode, carry=carry, fingers=fingers, stop_on_contact=stop_on_contact,
                        ignore_fingers_bottle=ignore_fingers_bottle,
                        safety_margin=safety_margin)
        contacts = [Contact(index=wc.index, point=wc.point, normal=wc.normal, depth=wc.depth)
                    for wc in res.contacts]
        n = res.executed_path.shape[0]
        info = {
            "mode": mode, "carry": carry, "stopped_at": res.stopped_at,
            "wall_time": res.wall_time, "n_waypoints": int(positions.shape[0]),
            "ik_error_max": float(np.nanmax(res.ik_error)) if n else float("nan"),
            "contact_links": [wc.robot_link for wc in res.contacts],
            "contact_obstacles": [wc.obstacle for wc in res.contacts],
            "max_depth": max((wc.depth for wc in res.contacts), default=0.0),
            "safety_margin": safety_margin,
            "clearance": res.clearance,
        }
        return Outcome(success=not contacts, executed_path=res.executed_path.copy(),
                       times=times[:n].copy(), contacts=contacts,
                       min_clearance=res.min_clearance, negative=None, info=info)

    @property
    def arm_joint_names(self):
        """The Panda's arm joint names (``panda_joint1`` ... ``panda_joint7``)."""
        return [self.scene.joint_names[j] for j in ARM_JOINTS]

    def set_arm_positions(self, q):
        """Set the arm's 7 joint positions (rad) at once, velocities zero (kinematic)."""
        c, robot = self.scene.client, self.scene.robot
        for j, qj in zip(ARM_JOINTS, np.asarray(q, float)):
            c.resetJointState(robot, j, float(qj))

    def execute_joints(self, times, joints):
        """Play an arm joint path (what a joint trajectory controller runs); an Outcome.

        Parameters
        ----------
        times : array-like of shape (n_steps,)
            Waypoint times, s.
        joints : array-like of shape (n_steps, 7)
            Arm joint positions, rad (the Panda's ``panda_joint1`` ... ``panda_joint7``).

        Returns
        -------
        Outcome
            As :meth:`execute`; ``executed_path`` is the grasp target's path.
        """
        times = np.asarray(times, float)
        joints = np.asarray(joints, float)
        if times.shape != (joints.shape[0],):
            raise ValueError(f"times must have shape ({joints.shape[0]},), got {times.shape}.")
        res = play_joints(self.scene, joints)
        contacts = [Contact(index=wc.index, point=wc.point, normal=wc.normal, depth=wc.depth)
                    for wc in res.contacts]
        info = {"mode": "joints", "wall_time": res.wall_time,
                "n_waypoints": int(joints.shape[0]),
                "contact_links": [wc.robot_link for wc in res.contacts],
                "contact_obstacles": [wc.obstacle for wc in res.contacts],
                "max_depth": max((wc.depth for wc in res.contacts), default=0.0),
                "clearance": res.clearance}
        return Outcome(success=not contacts, executed_path=res.executed_path.copy(),
                       times=times.copy(), contacts=contacts, min_clearance=res.min_clearance,
                       negative=None, info=info)

    def render_camera(self):
        """Render the overhead camera: (rgb (H, W, 3) uint8, depth (H, W) float32 m, camera)."""
        return self.camera.render()

    def joint_state(self):
        """Names, positions and velocities of the Panda's movable joints (9: arm + fingers)."""
        c, robot = self.scene.client, self.scene.robot
        idx = list(ARM_JOINTS) + list(FINGER_JOINTS)
        states = c.getJointStates(robot, idx)
        names = [self.scene.joint_names[j] for j in idx]
        return names, np.array([s[0] for s in states]), np.array([s[1] for s in states])


class PandaExecutor:
    """DAgger executor (``pndmp_core.dagger.Executor``) over a :class:`SimBridgeCore`.

    Every call first runs ``prepare(bridge, world_positions)`` (when given) to put the world in
    the rollout's start state, then plays the trajectory and, for a failed rollout, builds the
    informative negative from its contacts (docs/method.md, section 7.3).

    Parameters
    ----------
    bridge : SimBridgeCore
    mode : {"kinematic", "physics"}, default="kinematic"
    carry : bool, default=False
    fingers : float, optional
    prepare : callable, optional
        ``prepare(bridge, positions)`` with the world-frame plan (n_steps, 3), e.g. put the arm
        at the start and the bottle in hand.
    push : float, default=0.5
        Fraction of the contact depth by which the negative is displaced into the obstacle.
    window : int, default=30
        Half-width of the negative's smooth window, samples.
    min_push : float, default=0.01
        The displacement of each contact is at least this (m): a graze of 0.1 mm must still
        say where the failure is (the clearance deficit includes the wanted margin).
    safety_margin : float, default=0.0
        Required clearance (m): closer is a failure whose contacts carry the deficit.
    frame : TaskFrame, optional
        The trajectories are planned in this frame: they are mapped to the world to be played,
        and the outcome (executed path, contact points and normals, negative) is mapped back,
        so that the DAgger loop works in the planning frame.
    """

    def __init__(self, bridge, *, mode="kinematic", carry=False, fingers=None, prepare=None,
                 push=0.5, window=30, min_push=0.01, safety_margin=0.0, frame=None):
        self.bridge = bridge
        self.mode = mode
        self.carry = carry
        self.fingers = fingers
        self.prepare = prepare
        self.push = push
        self.window = window
        self.min_push = min_push
        self.frame = frame
        self.safety_margin = safety_margin
        self.outcomes = []
        self.world_outcomes = []

    def execute(self, trajectory):
        """Play ``trajectory`` (``.t`` (n,), ``.position`` (n, 3)) and return an Outcome."""
        plan = np.asarray(trajectory.position, float)
        world_plan = plan if self.frame is None else self.frame.to_world(plan)
        if self.prepare is not None:
            self.prepare(self.bridge, world_plan)
        outcome = self.bridge.execute(trajectory.t, world_plan, mode=self.mode,
                                      carry=self.carry, fingers=self.fingers,
                                      safety_margin=self.safety_margin)
        self.world_outcomes.append(outcome)
        if self.frame is not None:
            f = self.frame
            outcome = Outcome(
                success=outcome.success, executed_path=f.to_task(outcome.executed_path),
                times=outcome.times,
                contacts=[Contact(c.index, f.to_task(c.point), f.vector_to_task(c.normal),
                                  c.depth) for c in outcome.contacts],
                min_clearance=outcome.min_clearance, negative=None, info=outcome.info)
        if outcome.contacts:
            scaled = [Contact(c.index, c.point, c.normal,
                              max(c.depth, self.min_push / self.push))
                      for c in outcome.contacts]
            outcome.negative = informative_negative(plan, scaled, push=self.push,
                                                    window=self.window,
                                                    executed=outcome.executed_path)
        self.outcomes.append(outcome)
        return outcome
