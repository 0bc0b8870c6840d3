"""Cartesian playback on the Panda: IK per waypoint, kinematic or physics, with contacts.

Every waypoint of a grasp-target path (positions (n, 3), orientations) is solved by IK in two
steps (docs/ARCHITECTURE.md): a null-space solve within the joint limits, seeded by the previous
waypoint's answer, then a plain refine from there, kept only if it stays inside the limits.
Kinematic playback resets the joints (fast, for checks); physics playback drives them with
position control for ``substeps`` simulation steps per waypoint (for grasping).

After each waypoint the contacts of every robot link (and of the carried bottle, which is then
part of the robot) with the box, the table, the free bottle and any extra obstacle are read
*after* ``performCollisionDetection()`` (otherwise the previous step's contacts come back).
PyBullet's ``contactNormalOnB`` points from body B to body A; the robot is always body A here,
so the normal from the robot *into* the obstacle is ``-contactNormalOnB``.
"""
from __future__ import annotations

import dataclasses
import logging
import time

import numpy as np

from ._scene import ARM_JOINTS, FINGER_JOINTS, FINGER_MAX_FORCE, GRASP_LINK

__all__ = ["WaypointContact", "PlaybackResult", "solve_ik", "solve_path_ik", "play_path",
           "carried_offset"]

logger = logging.getLogger(__name__)

_ARM_FORCES = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)   # N m, Panda joint torque limits


@dataclasses.dataclass
class WaypointContact:
    """The deepest contact at one waypoint.

    Attributes
    ----------
    index : int
        Waypoint index.
    point : ndarray of shape (3,)
        Contact point on the robot (or carried bottle) side, world frame, m.
    normal : ndarray of shape (3,)
        Unit vector from the robot into the obstacle.
    depth : float
        Clearance deficit (>= 0), m: the penetration depth plus the safety margin.
    robot_link : str
        Robot link name, or ``"bottle(carried)"``.
    obstacle : str
        ``"box"``, ``"table"``, ``"bottle"`` or ``"obstacle<i>"``.
    """

    index: int
    point: np.ndarray
    normal: np.ndarray
    depth: float
    robot_link: str
    obstacle: str


@dataclasses.dataclass
class PlaybackResult:
    """What a playback did.

    Attributes
    ----------
    executed_path : ndarray of shape (n_exec, 3)
        Grasp-target positions reached (n_exec < n when stopped at a contact), m.
    executed_orientation : ndarray of shape (n_exec, 4)
    joint_path : ndarray of shape (n_exec, 7)
        Arm joint angles, rad.
    contacts : list of WaypointContact
        One per colliding waypoint, in order.
    clearance : ndarray of shape (n_exec,)
        Signed distance robot (+ carried bottle) to the nearest obstacle at each waypoint, m;
        negative = penetration; capped at ``clearance_margin``.
    ik_error : ndarray of shape (n_exec,)
        Position error of the IK solution (FK of the answer vs the target), m; in physics
        mode the tracking error is ``executed_path - positions``.
    stopped_at : int or None
        Waypoint index where playback stopped at a contact.
    wall_time : float
        Seconds.
    """

    executed_path: np.ndarray
    executed_orientation: np.ndarray
    joint_path: np.ndarray
    contacts: list
    clearance: np.ndarray
    ik_error: np.ndarray
    stopped_at: int | None
    wall_time: float

    @property
    def collided(self):
        return bool(self.contacts)

    @property
    def min_clearance(self):
        return float(self.clearance.min()) if self.clearance.size else float("inf")


def solve_ik(scene, position, orientation, seed_q, *, refine=True, tol=1e-5):
    """Arm joint angles (7,) that put the grasp target at ``position`` with ``orientation``.

    PyBullet's solver starts from the body's *current* joint state (its ``currentPositions``
    argument gave wrong answers for the grasp-target link in pybullet 3.2.7), so
    the caller keeps the robot at (or near) ``seed_q``; ``seed_q`` is the null-space rest pose.

    Parameters
    ----------
    scene : GraspScene
    position : array-like of shape (3,)
        Target grasp-target position, m.
    orientation : array-like of shape (4,)
        Target quaternion (x, y, z, w).
    seed_q : array-like of shape (7,)
        Starting configuration (never all zeros: a singular start).
    refine : bool, default=True
        Follow the null-space solve by plain solves (docs/ARCHITECTURE.md), up to
        four rounds until the position error is below ``tol`` (m); a plain answer outside the
        joint limits is rejected.

    Returns
    -------
    q : ndarray of shape (7,)
        Joint angles within the joint limits, rad. The arm is left at the null-space answer
        (``refine=True``) or untouched; use :func:`solve_path_ik` to keep the state.
    """
    c, robot = scene.client, scene.robot
    lower, upper = scene.lower, scene.upper
    seed = list(np.clip(seed_q, lower, upper)) + [0.0, 0.0]
    q = c.calculateInverseKinematics(
        robot, GRASP_LINK, tuple(position), tuple(orientation),
        lowerLimits=list(lower) + [0.0, 0.0], upperLimits=list(upper) + [0.04, 0.04],
        jointRanges=list(upper - lower) + [0.04, 0.04], restPoses=seed,
        maxNumIterations=100, residualThreshold=1e-5)
    q = np.clip(np.array(q[:7]), lower, upper)
    if refine:
        # The plain solve starts from the current state too: put the arm at the null-space
        # answer first. A few rounds: a long jump between waypoints may need more than one.
        target = np.asarray(position, float)
        for _ in range(4):
            for j in range(7):
                c.resetJointState(robot, j, q[j])
            if np.linalg.norm(scene.grasp_pose()[0] - target) < tol:
                break
            q2 = np.array(c.calculateInverseKinematics(
                robot, GRASP_LINK, tuple(position), tuple(orientation), maxNumIterations=100,
                residualThreshold=1e-6)[:7])
            if not (np.all(q2 >= lower) and np.all(q2 <= upper)):
                break
            q = q2
    return q


def solve_path_ik(scene, positions, orientations):
    """Joint path (n_steps, 7) and IK position errors (n_steps,) for a grasp-target path.

    Solves waypoint after waypoint, each seeded by the previous answer, then restores the arm's
    joint positions and velocities, so that it can run inside a physics simulation.
    """
    c, robot = scene.client, scene.robot
    saved = c.getJointStates(robot, ARM_JOINTS)
    n = positions.shape[0]
    joints = np.empty((n, 7))
    err = np.empty(n)
    q = scene.arm_positions()
    for k in range(n):
        q = solve_ik(scene, positions[k], orientations[k], q)
        for j, qj in zip(ARM_JOINTS, q):
            c.resetJointState(robot, j, qj)
        joints[k] = q
        err[k] = np.linalg.norm(scene.grasp_pose()[0] - positions[k])
    for j, st in zip(ARM_JOINTS, saved):
        c.resetJointState(robot, j, st[0], st[1])
    return joints, err


def carried_offset(scene):
    """Pose of the bottle base in the grasp-target frame, from the current poses.

    Returns
    -------
    (position (3,), quaternion (4,)) : the transform grasp_from_bottle.
    """
    c = scene.client
    g_pos, g_orn = scene.grasp_pose()
    b_pos, b_orn = c.getBasePositionAndOrientation(scene.bottle)
    inv_pos, inv_orn = c.invertTransform(tuple(g_pos), tuple(g_orn))
    return c.multiplyTransforms(inv_pos, inv_orn, b_pos, b_orn)


def _obstacles(scene, carrying):
    obs = [("box", scene.box, 0), ("table", scene.table, 1)]
    obs += [(f"obstacle{i}", b, 0) for i, b in enumerate(scene.obstacle_ids)]
    if scene.bottle is not None and not carrying:
        obs.append(("bottle", scene.bottle, 0))
    return obs


def _contacts_and_clearance(scene, index, carrying, margin, ignore_fingers_bottle,
                            safety_margin=0.0):
    """Deepest contact (or None) and the signed clearance at the current state.

    A contact is a penetration (``getContactPoints`` after ``performCollisionDetection``) or,
    with ``safety_margin > 0``, a clearance below the margin (``getClosestPoints``); its depth is
    the clearance deficit ``safety_margin - signed distance``.
    """
    c = scene.client
    c.performCollisionDetection()
    best = None
    nearest = None          # (distance, closest-point record, label, obstacle name)
    groups = [(scene.robot, None)]
    if carrying:
        groups.append((scene.bottle, "bottle(carried)"))
    query = max(margin, safety_margin)

    def skip(label, name, link, min_link):
        if label is not None:
            return False
        if name == "table" and link < min_link:
            return True
        return name == "bottle" and ignore_fingers_bottle and link in FINGER_JOINTS

    for body, label in groups:
        for name, obstacle, min_link in _obstacles(scene, carrying):
            if label is not None and name == "table":
                continue   # the carried bottle starts and ends on its support
            for cp in c.getContactPoints(bodyA=body, bodyB=obstacle):
                d = cp[8]
                if d >= 0.0 or skip(label, name, cp[3], min_link):
                    continue
                if best is None or safety_margin - d > best.depth:
                    best = WaypointContact(
                        index=index, point=np.array(cp[5]), normal=-np.array(cp[7]),
                        depth=float(safety_margin - d),
                        robot_link=_link_name(scene, cp[3], label), obstacle=name)
            for cp in c.getClosestPoints(body, obstacle, distance=query):
                if skip(label, name, cp[3], min_link):
                    continue
                if nearest is None or cp[8] < nearest[0]:
                    nearest = (float(cp[8]), cp, label, name)
    clearance = margin if nearest is None else min(margin, nearest[0])
    if best is None and nearest is not None and nearest[0] < safety_margin:
        d, cp, label, name = nearest
        normal = -np.array(cp[7])
        if np.linalg.norm(normal) < 0.5:       # degenerate: aim from A's point to B's point
            normal = np.array(cp[6]) - np.array(cp[5])
            normal = normal / max(np.linalg.norm(normal), 1e-12)
        best = WaypointContact(index=index, point=np.array(cp[5]), normal=normal,
                               depth=float(safety_margin - d),
                               robot_link=_link_name(scene, cp[3], label), obstacle=name)
    return best, clearance


def _link_name(scene, link, label):
    if label is not None:
        return label
    return scene.link_names[link] if link >= 0 else "panda_link0"


def play_path(scene, positions, orientations, *, mode="kinematic", carry=False,
              fingers=None, stop_on_contact=None, clearance_margin=0.05, substeps=8,
              ignore_fingers_bottle=False, safety_margin=0.0):
    """Play a grasp-target path on the scene's Panda and record contacts per waypoint.

    Parameters
    ----------
    scene : GraspScene
    positions : ndarray of shape (n_steps, 3)
        Grasp-target positions, m.
    orientations : ndarray of shape (n_steps, 4)
        Quaternions (x, y, z, w).
    mode : {"kinematic", "physics"}, default="kinematic"
    carry : bool, default=False
        The bottle is held: kinematic mode moves it rigidly with the hand (its offset taken at
        the first waypoint), and its contacts with the box count as the robot's.
    fingers : float or None
        Finger opening per finger (m) to command; None keeps the current one.
    stop_on_contact : bool or None
        Stop at the first colliding waypoint; default False for kinematic playback (so every
        contact of the path is known), True for physics.
    clearance_margin : float, default=0.05
        Clearances are computed up to this distance (m); beyond it they read as the margin.
    substeps : int, default=8
        Physics steps (1/240 s each) per waypoint.
    ignore_fingers_bottle : bool, default=False
        Do not count finger contacts with the free bottle (while closing on it).
    safety_margin : float, default=0.0
        Required clearance (m): a waypoint closer than this to an obstacle is a contact whose
        depth is the clearance deficit ``safety_margin - distance`` (0: penetrations only).

    Returns
    -------
    PlaybackResult
    """
    if mode not in ("kinematic", "physics"):
        raise ValueError(f"mode must be 'kinematic' or 'physics', got {mode!r}.")
    if stop_on_contact is None:
        stop_on_contact = mode == "physics"
    c, robot = scene.client, scene.robot
    positions = np.asarray(positions, float)
    orientations = np.asarray(orientations, float)
    n = positions.shape[0]
    t0 = time.perf_counter()
    offset = None
    if carry and scene.bottle is not None and mode == "kinematic":
        offset = carried_offset(scene)
    if fingers is not None:
        if mode == "kinematic":
            for j in FINGER_JOINTS:
                c.resetJointState(robot, j, fingers)
        else:
            c.setJointMotorControlArray(robot, FINGER_JOINTS, c.POSITION_CONTROL,
                                        targetPositions=[fingers] * 2,
                                        forces=[FINGER_MAX_FORCE] * 2)
    exec_pos = np.empty((n, 3))
    exec_orn = np.empty((n, 4))
    joints = np.empty((n, 7))
    clearance = np.empty(n)
    ik_err = np.empty(n)
    contacts = []
    stopped = None
    k = 0
    plan_q, plan_err = solve_path_ik(scene, positions, orientations)
    for k in range(n):
        q = plan_q[k]
        if mode == "kinematic":
            for j, qj in zip(ARM_JOINTS, q):
                c.resetJointState(robot, j, qj)
            if offset is not None:
                g_pos, g_orn = scene.grasp_pose()
                b_pos, b_orn = c.multiplyTransforms(tuple(g_pos), tuple(g_orn), *offset)
                c.resetBasePositionAndOrientation(scene.bottle, b_pos, b_orn)
        else:
            c.setJointMotorControlArray(robot, ARM_JOINTS, c.POSITION_CONTROL,
                                        targetPositions=list(q), forces=list(_ARM_FORCES))
            for _ in range(substeps):
                c.stepSimulation()
        g_pos, g_orn = scene.grasp_pose()
        exec_pos[k], exec_orn[k] = g_pos, g_orn
        joints[k] = scene.arm_positions() if mode == "physics" else q
        ik_err[k] = plan_err[k]
        contact, clearance[k] = _contacts_and_clearance(
            scene, k, carry, clearance_margin, ignore_fingers_bottle, safety_margin)
        if contact is not None:
            contacts.append(contact)
            if stop_on_contact:
                stopped = k
                break
    m = k + 1 if n else 0
    return PlaybackResult(exec_pos[:m], exec_orn[:m], joints[:m], contacts, clearance[:m],
                          ik_err[:m], stopped, time.perf_counter() - t0)


def play_joints(scene, joints, *, clearance_margin=0.05):
    """Play an arm joint path kinematically and record contacts per waypoint.

    What a joint trajectory controller executes, checked the way :func:`play_path` checks a
    Cartesian path: each waypoint's joints are set, then its deepest contact and clearance
    are read. No IK: the joints are the command.

    Parameters
    ----------
    scene : GraspScene
    joints : ndarray of shape (n_steps, 7)
        Arm joint positions, rad, in ``ARM_JOINTS`` order.
    clearance_margin : float, default=0.05
        Clearances are computed up to this distance (m).

    Returns
    -------
    PlaybackResult
        ``executed_path`` is the grasp target's positions (n_steps, 3), m; ``ik_error`` zeros.
    """
    c, robot = scene.client, scene.robot
    joints = np.asarray(joints, float)
    if joints.ndim != 2 or joints.shape[1] != len(ARM_JOINTS):
        raise ValueError(f"joints must have shape (n_steps, {len(ARM_JOINTS)}), got "
                         f"{joints.shape}.")
    n = joints.shape[0]
    t0 = time.perf_counter()
    exec_pos = np.empty((n, 3))
    exec_orn = np.empty((n, 4))
    clearance = np.empty(n)
    contacts = []
    for k in range(n):
        for j, qj in zip(ARM_JOINTS, joints[k]):
            c.resetJointState(robot, j, qj)
        exec_pos[k], exec_orn[k] = scene.grasp_pose()
        contact, clearance[k] = _contacts_and_clearance(scene, k, False, clearance_margin,
                                                        False)
        if contact is not None:
            contacts.append(contact)
    return PlaybackResult(exec_pos, exec_orn, joints.copy(), contacts, clearance, np.zeros(n),
                          None, time.perf_counter() - t0)
