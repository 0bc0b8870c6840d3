"""The PyBullet grasp scene: Panda, table, open 3x3 grid box, bottle, overhead camera.

World frame: z up, the table top at z = 0, the Panda base at the origin facing +x. The grid
box stands on the table with its centre at ``SceneConfig.box_center``; its cells are numbered
0..8 row by row (``cell = 3 * row + col``, row along +x, col along +y). The bottle stands on the
table inside one cell; its red cap is on top and its red sticker lies flat on the bottle's top
face (the shoulder around the cap) in the direction of the bottle's yaw, so that an overhead
camera sees it unless something covers it.

The scene is rebuilt from scratch for every reproducible run (docs/ARCHITECTURE.md:
``saveState`` / ``restoreState`` is not bit-exact); the same seed gives bit-identical contacts
and poses.
"""
from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import logging
import math
import os
import sys
import tempfile

import numpy as np

from pndmp_core.validation import check_random_state

__all__ = ["SceneConfig", "GraspScene", "cell_center", "DOWN_EULER"]

logger = logging.getLogger(__name__)

#: Euler angles (roll, pitch, yaw) of the grasp-target frame pointing straight down (yaw 0).
DOWN_EULER = (math.pi, 0.0, 0.0)

#: Panda arm home configuration: hand down, out of the camera's view of the box (never start
#: IK from all zeros: joint 4 sits at its limit there).
REST_POSE = (0.0, -0.828, 0.0, -2.4712, 0.0, 1.6432, math.pi / 4)   # grasp target (0.3, 0, 0.45)

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
GRASP_LINK = 11            # panda_grasptarget, 0.105 m below the hand
FINGER_OPEN = 0.04         # m per finger
FINGER_MAX_FORCE = 20.0    # N per finger


@dataclasses.dataclass(frozen=True)
class SceneConfig:
    """Geometry of the grasp scene, in metres and radians.

    The defaults make the Panda's open hand (about 0.21 m wide; open fingers span about 0.14 m)
    too large for a 0.12 m cell, so the gripper grasps the bottle above the walls and the carried
    bottle (0.163 m tall) must be lifted over the 0.12 m walls: transfers that cut corners hit
    the walls.
    """

    box_center: tuple = (0.55, 0.0)
    cell_size: float = 0.12
    wall_height: float = 0.12
    wall_thickness: float = 0.008
    bottle_radius: float = 0.03
    bottle_height: float = 0.155     # body, without the cap
    bottle_mass: float = 0.2         # kg
    cap_radius: float = 0.015
    cap_height: float = 0.008
    sticker_radial: tuple = (0.021, 0.0295)  # inner, outer distance from the axis
    sticker_width: float = 0.014             # tangential
    sticker_thickness: float = 0.001
    grasp_depth: float = 0.015       # grasp target this far below the body top
    camera_position: tuple = (0.55, 0.0, 0.85)
    camera_fov_deg: float = 40.0     # vertical field of view
    camera_near: float = 0.1
    camera_far: float = 2.0
    image_size: tuple = (640, 480)   # width, height
    bottle_margin: float = 0.012     # bottle surface kept this far from the cell walls
    friction: float = 1.0
    timestep: float = 1.0 / 240.0

    @property
    def bottle_top(self):
        """Height of the cap's top face above the table (m)."""
        return self.bottle_height + self.cap_height

    @property
    def grasp_height(self):
        """Height of the grasp target when holding the standing bottle (m)."""
        return self.bottle_height - self.grasp_depth

    def cell_center(self, cell):
        """World (x, y) of cell ``cell`` in 0..8."""
        return cell_center(cell, self.box_center, self.cell_size)


def cell_center(cell, box_center=(0.55, 0.0), cell_size=0.12):
    """World (x, y) of the centre of grid cell ``cell`` (0..8, ``cell = 3 * row + col``)."""
    cell = int(cell)
    if not 0 <= cell <= 8:
        raise ValueError(f"cell must be in 0..8, got {cell}.")
    row, col = divmod(cell, 3)
    return np.array([box_center[0] + (row - 1) * cell_size,
                     box_center[1] + (col - 1) * cell_size])


@contextlib.contextmanager
def _quiet_c_output():
    """Send what C code writes to file descriptors 1 and 2 to a temporary file meanwhile.

    PyBullet prints its build time on import and ``argv[0]=`` on connecting, from C, past
    ``sys.stdout``. If the body raises, the captured text is written to stderr so that no
    diagnostic is lost.
    """
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(1), os.dup(2)]
    failed = False
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield
        except BaseException:
            failed = True
            raise
        finally:
            _flush_c_stdio()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            if failed:
                sink.seek(0)
                sys.stderr.write(sink.read().decode(errors="replace"))


def _flush_c_stdio():
    """``fflush(NULL)``: empty the C library's stdio buffers into the redirected descriptors."""
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library handle (not Linux/macOS)
        pass


def _box_parts(cfg):
    """Half extents and centres of the grid box walls (outer walls and dividers)."""
    n = 3
    side = n * cfg.cell_size
    h = cfg.wall_height
    t = cfg.wall_thickness
    cx, cy = cfg.box_center
    parts = []
    for i in range(n + 1):          # walls at constant x (span y), then constant y (span x)
        off = -side / 2 + i * cfg.cell_size
        parts.append(((t / 2, side / 2 + t / 2, h / 2), (cx + off, cy, h / 2)))
        parts.append(((side / 2 + t / 2, t / 2, h / 2), (cx, cy + off, h / 2)))
    return parts


class GraspScene:
    """A fresh PyBullet world holding the grasp scene.

    Parameters
    ----------
    seed : int, default=0
        Seeds the bottle's pose (cell, offset inside the cell, yaw) unless given explicitly.
    gui : bool, default=False
        Open the PyBullet GUI instead of the headless DIRECT mode.
    config : SceneConfig, optional
        Geometry; the defaults when omitted.
    bottle_cell : int or None, default=None
        Cell 0..8 of the bottle; drawn from ``seed`` when None.
    bottle_xy : array-like of shape (2,), optional
        Explicit bottle position (m); overrides ``bottle_cell``.
    bottle_yaw : float, optional
        Explicit bottle yaw (rad); drawn from ``seed`` when None.
    with_bottle : bool, default=True
        False leaves the box empty.
    with_sticker : bool, default=True
        False builds the bottle without its sticker (the "yaw unknown" case).
    obstacles : sequence of (half_extents (3,), center (3,)), default=()
        Extra static boxes (unmodelled obstacles).

    Attributes
    ----------
    client : pybullet_utils.bullet_client.BulletClient
    robot, table, box, bottle : int
        Body unique ids (``bottle`` is None without a bottle).
    obstacle_ids : list of int
    bottle_pose : (position (3,), yaw) of the bottle's base centre, or None.
    """

    def __init__(self, seed=0, gui=False, *, config=None, bottle_cell=None, bottle_xy=None,
                 bottle_yaw=None, with_bottle=True, with_sticker=True, obstacles=()):
        self.config = cfg = config if config is not None else SceneConfig()
        self.seed = seed
        rng = check_random_state(seed)
        with _quiet_c_output():   # pybullet's build time (import) and argv[0]= (connect)
            import pybullet as p
            import pybullet_data
            from pybullet_utils import bullet_client

            self.client = c = bullet_client.BulletClient(
                connection_mode=p.GUI if gui else p.DIRECT)
        c.setAdditionalSearchPath(pybullet_data.getDataPath())
        c.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(cfg.timestep)
        self._p = p

        # Table: a static slab whose top face is z = 0.
        half = (0.6, 0.7, 0.025)
        self.table = c.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=c.createCollisionShape(p.GEOM_BOX, halfExtents=half),
            baseVisualShapeIndex=c.createVisualShape(p.GEOM_BOX, halfExtents=half,
                                                     rgbaColor=(0.55, 0.45, 0.35, 1)),
            basePosition=(0.35, 0.0, -half[2]))

        # Grid box: one static body made of the wall boxes.
        parts = _box_parts(cfg)
        col = c.createCollisionShapeArray(
            [p.GEOM_BOX] * len(parts), halfExtents=[h for h, _ in parts],
            collisionFramePositions=[q for _, q in parts])
        vis = c.createVisualShapeArray(
            [p.GEOM_BOX] * len(parts), halfExtents=[h for h, _ in parts],
            visualFramePositions=[q for _, q in parts],
            rgbaColors=[(0.75, 0.75, 0.72, 1)] * len(parts))
        self.box = c.createMultiBody(baseMass=0, baseCollisionShapeIndex=col,
                                     baseVisualShapeIndex=vis)

        self.obstacle_ids = []
        self.set_obstacles(obstacles)

        # Robot.
        self.robot = c.loadURDF("franka_panda/panda.urdf", basePosition=(0, 0, 0),
                                useFixedBase=True,
                                flags=p.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS)
        info = [c.getJointInfo(self.robot, j) for j in ARM_JOINTS]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        self.joint_names = [c.getJointInfo(self.robot, j)[1].decode()
                            for j in range(c.getNumJoints(self.robot))]
        self.link_names = [c.getJointInfo(self.robot, j)[12].decode()
                           for j in range(c.getNumJoints(self.robot))]
        # pybullet ignores <mimic>: couple the fingers with a gear constraint (ARCHITECTURE.md).
        gear = c.createConstraint(self.robot, FINGER_JOINTS[0], self.robot, FINGER_JOINTS[1],
                                  jointType=p.JOINT_GEAR, jointAxis=(1, 0, 0),
                                  parentFramePosition=(0, 0, 0), childFramePosition=(0, 0, 0))
        c.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=50)
        for j in FINGER_JOINTS:
            c.changeDynamics(self.robot, j, lateralFriction=cfg.friction)
        self.reset_robot()

        # Bottle.
        self.bottle = None
        self.bottle_pose = None
        self.with_sticker = with_sticker
        if with_bottle:
            if bottle_xy is None:
                cell = int(rng.integers(9)) if bottle_cell is None else int(bottle_cell)
                reach = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius \
                    - cfg.bottle_margin
                bottle_xy = cfg.cell_center(cell) + rng.uniform(-reach, reach, size=2)
            if bottle_yaw is None:
                bottle_yaw = float(rng.uniform(-math.pi, math.pi))
            self.bottle_cell_drawn = bottle_cell
            self._make_bottle(np.asarray(bottle_xy, float), float(bottle_yaw))

    # ----------------------------------------------------------------------------- bodies
    def _make_bottle(self, xy, yaw):
        p, c, cfg = self._p, self.client, self.config
        h, r = cfg.bottle_height, cfg.bottle_radius
        shapes = [(p.GEOM_CYLINDER, dict(radius=r, length=h), (0, 0, h / 2),
                   (0.15, 0.55, 0.3, 1)),
                  (p.GEOM_CYLINDER, dict(radius=cfg.cap_radius, length=cfg.cap_height),
                   (0, 0, h + cfg.cap_height / 2), (0.85, 0.05, 0.05, 1))]
        if self.with_sticker:
            r0, r1 = cfg.sticker_radial
            shapes.append((p.GEOM_BOX,
                           dict(halfExtents=((r1 - r0) / 2, cfg.sticker_width / 2,
                                             cfg.sticker_thickness / 2)),
                           ((r0 + r1) / 2, 0, h + cfg.sticker_thickness / 2),
                           (0.85, 0.05, 0.05, 1)))
        # Collision: the body cylinder and the cap (the sticker is 1 mm thin paper).
        col = c.createCollisionShapeArray(
            [s[0] for s in shapes[:2]], radii=[r, cfg.cap_radius],
            lengths=[h, cfg.cap_height], collisionFramePositions=[s[2] for s in shapes[:2]])
        vis_ids = []
        # createVisualShapeArray mixes argument lists badly across types; one visual per link.
        base_vis = c.createVisualShape(shapes[0][0], **shapes[0][1],
                                       visualFramePosition=shapes[0][2], rgbaColor=shapes[0][3])
        for kind, kw, pos, rgba in shapes[1:]:
            vis_ids.append(c.createVisualShape(kind, **kw, rgbaColor=rgba))
        n = len(vis_ids)
        self.bottle = c.createMultiBody(
            baseMass=cfg.bottle_mass, baseCollisionShapeIndex=col,
            baseVisualShapeIndex=base_vis,
            basePosition=(xy[0], xy[1], 0.0),   # the geometric frame (get/reset: inertial)
            baseOrientation=c.getQuaternionFromEuler((0, 0, yaw)),
            baseInertialFramePosition=(0, 0, h / 2),
            linkMasses=[0.0] * n, linkCollisionShapeIndices=[-1] * n,
            linkVisualShapeIndices=vis_ids, linkPositions=[s[2] for s in shapes[1:]],
            linkOrientations=[(0, 0, 0, 1)] * n, linkInertialFramePositions=[(0, 0, 0)] * n,
            linkInertialFrameOrientations=[(0, 0, 0, 1)] * n, linkParentIndices=[0] * n,
            linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[(0, 0, 1)] * n)
        c.changeDynamics(self.bottle, -1, lateralFriction=cfg.friction)
        self.bottle_pose = (np.array([xy[0], xy[1], 0.0]), yaw)

    # ----------------------------------------------------------------------------- state
    def urdf_text(self):
        """Return the text of the robot's URDF (pybullet_data's ``franka_panda/panda.urdf``).

        What ``robot_state_publisher`` would publish on ``robot_description`` for this arm.
        """
        import pybullet_data

        path = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
        with open(path, encoding="utf-8") as fh:
            return fh.read()

    def set_obstacles(self, obstacles):
        """Replace the unmodelled obstacles by static boxes ``(half_extents, center)`` (m).

        Parameters
        ----------
        obstacles : sequence of (half_extents (3,), center (3,))
            Half extents must be positive; an empty sequence removes every obstacle.

        Returns
        -------
        list of int
            The new bodies' ids (also :attr:`obstacle_ids`).
        """
        boxes = []
        for k, (half_ext, center) in enumerate(obstacles):
            half_ext = np.asarray(half_ext, dtype=float)
            center = np.asarray(center, dtype=float)
            if half_ext.shape != (3,) or center.shape != (3,):
                raise ValueError(f"obstacle {k}: half extents and centre must have shape (3,), "
                                 f"got {half_ext.shape} and {center.shape}.")
            if not (np.all(half_ext > 0) and np.all(np.isfinite(half_ext))
                    and np.all(np.isfinite(center))):
                raise ValueError(f"obstacle {k}: half extents must be positive and finite, "
                                 f"the centre finite, got {half_ext} and {center}.")
            boxes.append((half_ext, center))
        c, p = self.client, self._p
        for body in self.obstacle_ids:
            c.removeBody(body)
        self.obstacle_ids = [c.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=c.createCollisionShape(p.GEOM_BOX,
                                                           halfExtents=tuple(half_ext)),
            baseVisualShapeIndex=c.createVisualShape(p.GEOM_BOX, halfExtents=tuple(half_ext),
                                                     rgbaColor=(0.3, 0.3, 0.8, 1)),
            basePosition=tuple(center)) for half_ext, center in boxes]
        return self.obstacle_ids

    def reset_robot(self, arm=REST_POSE, fingers=FINGER_OPEN):
        """Put the arm at ``arm`` (7 joint angles, rad) and the fingers at ``fingers`` (m)."""
        c = self.client
        for j, q in zip(ARM_JOINTS, arm):
            c.resetJointState(self.robot, j, q)
        for j in FINGER_JOINTS:
            c.resetJointState(self.robot, j, fingers)

    def arm_positions(self):
        """Current arm joint angles (7,), in rad."""
        return np.array([s[0] for s in self.client.getJointStates(self.robot, ARM_JOINTS)])

    def grasp_pose(self):
        """World position (3,) and quaternion (4,) (x, y, z, w) of the grasp target."""
        ls = self.client.getLinkState(self.robot, GRASP_LINK, computeForwardKinematics=True)
        return np.array(ls[4]), np.array(ls[5])

    def bottle_frame(self):
        """World position (3,) of the bottle's base centre and its quaternion (4,).

        PyBullet reports a base's inertial frame (the centre of mass, ``bottle_height / 2``
        above the base centre along the bottle's axis); this returns the geometric frame.
        """
        c = self.client
        pos, orn = c.getBasePositionAndOrientation(self.bottle)
        R = np.array(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.array(pos) - R[:, 2] * (self.config.bottle_height / 2), np.array(orn)

    def bottle_state(self):
        """World position (3,) of the bottle's base centre and its yaw (rad), or None."""
        if self.bottle is None:
            return None
        pos, orn = self.bottle_frame()
        return pos, float(self.client.getEulerFromQuaternion(orn)[2])

    def set_bottle(self, position, yaw):
        """Stand the bottle's base centre at ``position`` (3,) with ``yaw`` (rad), at rest."""
        c = self.client
        com = np.asarray(position, float) + np.array([0.0, 0.0, self.config.bottle_height / 2])
        c.resetBasePositionAndOrientation(self.bottle, tuple(com),
                                          c.getQuaternionFromEuler((0, 0, yaw)))
        c.resetBaseVelocity(self.bottle, (0, 0, 0), (0, 0, 0))

    def cap_top_center(self):
        """World position (3,) of the centre of the cap's top face (what the camera sees)."""
        pos, orn = self.bottle_frame()
        R = np.array(self.client.getMatrixFromQuaternion(tuple(orn))).reshape(3, 3)
        return pos + R[:, 2] * self.config.bottle_top

    def cell_of(self, xy):
        """Index 0..8 of the cell containing world point ``xy``, or -1 outside the box."""
        cfg = self.config
        rel = (np.asarray(xy, float)[:2] - np.asarray(cfg.box_center)) / cfg.cell_size + 1.5
        row, col = np.floor(rel).astype(int)
        if not (0 <= row < 3 and 0 <= col < 3):
            return -1
        return int(3 * row + col)

    def close(self):
        """Disconnect the physics client."""
        try:
            self.client.disconnect()
        except Exception:  # already disconnected  # noqa: BLE001
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
