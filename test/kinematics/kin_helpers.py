"""Helpers of the kinematics tests: PyBullet as the reference, URDF strings made for tests."""
import math

import numpy as np

#: The sim bridge's home configuration (pndmp_sim_bridge._scene.REST_POSE).
REST = np.array((0.0, -0.828, 0.0, -2.4712, 0.0, 1.6432, math.pi / 4))


class PyBulletReference:
    """Link poses from PyBullet (DIRECT mode) for joint vectors of a URDF file."""

    def __init__(self, path):
        import pybullet

        self.p = pybullet
        self.client = pybullet.connect(pybullet.DIRECT)
        self.body = pybullet.loadURDF(path, useFixedBase=True, physicsClientId=self.client)
        n = pybullet.getNumJoints(self.body, physicsClientId=self.client)
        info = [pybullet.getJointInfo(self.body, j, physicsClientId=self.client)
                for j in range(n)]
        self.joint_index = {i[1].decode(): i[0] for i in info}
        self.link_index = {i[12].decode(): i[0] for i in info}

    def pose(self, joint_names, q, link, base=None):
        """(position (3,), quaternion (4,)) of ``link`` in ``base`` (default: the world)."""
        p, c = self.p, self.client
        for name, value in zip(joint_names, q):
            p.resetJointState(self.body, self.joint_index[name], float(value),
                              physicsClientId=c)
        pos, orn = self._world(link)
        if base is None:
            return pos, orn
        b_pos, b_orn = self._world(base)
        inv = p.invertTransform(b_pos, b_orn)
        pos, orn = p.multiplyTransforms(inv[0], inv[1], pos, orn)
        return np.array(pos), np.array(orn)

    def _world(self, link):
        if link not in self.link_index:     # the root link: loadURDF put its frame at 0
            return np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
        ls = self.p.getLinkState(self.body, self.link_index[link],
                                 computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(ls[4]), np.array(ls[5])

    def close(self):
        self.p.disconnect(physicsClientId=self.client)


def urdf_text(joints, name="test_robot", extra_links=()):
    """A URDF string: ``joints`` is a list of dicts (name, type, parent, child, xyz, rpy,
    axis, lower, upper); every link they name is declared, with a small inertial so that
    PyBullet loads it."""
    links = []
    for j in joints:
        for key in ("parent", "child"):
            if j[key] not in links:
                links.append(j[key])
    links += [link for link in extra_links if link not in links]
    inertial = ('<inertial><mass value="0.1"/><inertia ixx="1e-3" ixy="0" ixz="0" '
                'iyy="1e-3" iyz="0" izz="1e-3"/></inertial>')
    parts = [f'<robot name="{name}">']
    parts += [f'  <link name="{link}">{inertial}</link>' for link in links]
    for j in joints:
        body = [f'<parent link="{j["parent"]}"/>', f'<child link="{j["child"]}"/>']
        if "xyz" in j or "rpy" in j:
            xyz = " ".join(str(v) for v in j.get("xyz", (0, 0, 0)))
            rpy = " ".join(str(v) for v in j.get("rpy", (0, 0, 0)))
            body.append(f'<origin xyz="{xyz}" rpy="{rpy}"/>')
        if "axis" in j:
            body.append(f'<axis xyz="{" ".join(str(v) for v in j["axis"])}"/>')
        if j["type"] in ("revolute", "prismatic"):
            body.append(f'<limit lower="{j.get("lower", -1.0)}" upper="{j.get("upper", 1.0)}" '
                        'effort="10" velocity="1"/>')
        parts.append(f'  <joint name="{j["name"]}" type="{j["type"]}">' + "".join(body)
                     + "</joint>")
    parts.append("</robot>")
    return "\n".join(parts)


def _unit(*v):
    v = np.array(v, float)
    return tuple(v / np.linalg.norm(v))


def mixed_joints():
    """A 6-joint chain with every joint kind and skewed axes and origins (and a side branch).

    The axes are unit vectors, as the URDF specification asks: PyBullet scales a prismatic
    joint's motion by the length of a longer axis (pinocchio and this package normalise it).
    """
    return [
        dict(name="j_fixed0", type="fixed", parent="base", child="plate",
             xyz=(0.1, -0.05, 0.2), rpy=(0.3, -0.2, 0.5)),
        dict(name="j1", type="revolute", parent="plate", child="l1", xyz=(0, 0, 0.1),
             rpy=(0, 0, 0.4), axis=(0, 0, 1), lower=-2.5, upper=2.5),
        dict(name="j2", type="revolute", parent="l1", child="l2", xyz=(0.05, 0.0, 0.3),
             rpy=(1.2, 0.1, -0.3), axis=(0, 1, 0), lower=-1.5, upper=1.5),
        dict(name="j3", type="prismatic", parent="l2", child="l3", xyz=(0.0, 0.2, 0.0),
             rpy=(0.0, 0.5, 0.0), axis=_unit(1, 1, 0), lower=-0.1, upper=0.3),
        dict(name="j4", type="continuous", parent="l3", child="l4", xyz=(0.1, 0.0, 0.05),
             rpy=(0.0, 0.0, 0.0), axis=_unit(0.3, -0.5, 0.8)),
        dict(name="j_fixed1", type="fixed", parent="l4", child="l5", xyz=(0.0, 0.0, 0.12),
             rpy=(3.0, 0.0, 1.0)),
        dict(name="j5", type="revolute", parent="l5", child="l6", xyz=(0.02, 0.03, 0.04),
             rpy=(0.0, 0.0, 0.0), axis=(0, 0, -1), lower=-3.0, upper=3.0),
        dict(name="j6", type="revolute", parent="l6", child="tool", xyz=(0.0, 0.0, 0.1),
             axis=(-1, 0, 0), lower=-2.0, upper=2.0),
        dict(name="j_side", type="revolute", parent="l2", child="side", xyz=(0.0, 0.0, 0.1),
             axis=(1, 0, 0), lower=-1.0, upper=1.0),
    ]
