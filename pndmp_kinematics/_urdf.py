"""A small URDF reader: links, joints, the tree, and the chain between two links.

Reads what kinematics needs and nothing else (no geometry, no inertia, no transmissions):
every ``<joint>``'s type, parent and child links, ``<origin xyz rpy>``, ``<axis xyz>``,
``<limit lower upper velocity effort>`` and ``<mimic>``, with the URDF specification's
defaults (origin identity, axis ``1 0 0``). Lengths in metres, angles in radians.
"""
from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET

import numpy as np

__all__ = ["URDFError", "Joint", "RobotTree", "parse_urdf", "JOINT_TYPES"]

#: Joint types a URDF may declare; only the first four can be part of a chain.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
CHAIN_TYPES = JOINT_TYPES[:4]


class URDFError(ValueError):
    """A URDF string that cannot be read, or a frame or joint it does not have."""


@dataclasses.dataclass(frozen=True)
class Joint:
    """One URDF joint.

    Attributes
    ----------
    name : str
    type : {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}
    parent, child : str
        Link names.
    origin : ndarray of shape (4, 4)
        Pose of the joint frame in the parent link's frame (homogeneous, m).
    axis : ndarray of shape (3,)
        Unit joint axis in the joint frame.
    lower, upper : float
        Position limits (rad or m); ``-inf``/``inf`` for continuous joints and where the URDF
        gives none.
    velocity, effort : float
        Velocity (rad/s or m/s) and effort (N m or N) limits; ``inf`` where absent.
    mimic : tuple (joint, multiplier, offset) or None
    """

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf
    mimic: tuple | None = None

    @property
    def movable(self):
        return self.type != "fixed"


def rpy_matrix(roll, pitch, yaw):
    """URDF ``rpy``: fixed-axis roll about x, then pitch about y, then yaw about z (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _floats(element, attribute, default, where):
    text = element.get(attribute) if element is not None else None
    if text is None:
        return np.array(default, float)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        raise URDFError(f"{where}: {attribute}=\"{text}\" must be {len(default)} numbers.") \
            from None
    if values.shape != (len(default),) or not np.all(np.isfinite(values)):
        raise URDFError(
            f"{where}: {attribute}=\"{text}\" must be {len(default)} finite numbers.")
    return values


def _limit(element, attribute, default, where):
    text = element.get(attribute) if element is not None else None
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise URDFError(f"{where}: limit {attribute}=\"{text}\" must be a number.") from None


def _joint(element):
    name = element.get("name")
    if not name:
        raise URDFError("every <joint> must have a name attribute; one has none.")
    where = f"joint '{name}'"
    jtype = element.get("type")
    if jtype not in JOINT_TYPES:
        raise URDFError(f"{where}: type must be one of {', '.join(JOINT_TYPES)}, got {jtype!r}.")
    links = []
    for tag in ("parent", "child"):
        node = element.find(tag)
        if node is None or not node.get("link"):
            raise URDFError(f"{where} must have a <{tag} link=\"...\"/> element.")
        links.append(node.get("link"))
    origin_el = element.find("origin")
    xyz = _floats(origin_el, "xyz", (0.0, 0.0, 0.0), where)
    rpy = _floats(origin_el, "rpy", (0.0, 0.0, 0.0), where)
    origin = np.eye(4)
    origin[:3, :3] = rpy_matrix(*rpy)
    origin[:3, 3] = xyz
    axis = _floats(element.find("axis"), "xyz", (1.0, 0.0, 0.0), where)
    norm = float(np.linalg.norm(axis))
    if jtype != "fixed":
        if norm < 1e-12:
            raise URDFError(f"{where}: a {jtype} joint's axis must be non-zero, got {axis}.")
        axis = axis / norm
    limit_el = element.find("limit")
    lower, upper = -math.inf, math.inf
    if jtype in ("revolute", "prismatic"):
        if limit_el is None:
            raise URDFError(f"{where}: a {jtype} joint must have a <limit> element "
                            "(URDF specification); use type=\"continuous\" for none.")
        lower = _limit(limit_el, "lower", 0.0, where)
        upper = _limit(limit_el, "upper", 0.0, where)
        if lower > upper:
            raise URDFError(f"{where}: limit lower must be <= upper, got {lower} > {upper}.")
    velocity = _limit(limit_el, "velocity", math.inf, where)
    effort = _limit(limit_el, "effort", math.inf, where)
    mimic_el = element.find("mimic")
    mimic = None
    if mimic_el is not None:
        mimic = (mimic_el.get("joint"), _limit(mimic_el, "multiplier", 1.0, where),
                 _limit(mimic_el, "offset", 0.0, where))
    return Joint(name, jtype, links[0], links[1], origin, axis, lower, upper, velocity,
                 effort, mimic)


@dataclasses.dataclass(frozen=True)
class RobotTree:
    """The kinematic tree of a URDF.

    Attributes
    ----------
    name : str
        The ``<robot name>``.
    links : tuple of str
        Link names in document order.
    joints : dict of str to Joint
    parent_joint : dict of str to str
        Child link name to the name of the joint above it (the root has none).
    root : str
        The one link without a parent joint.
    """

    name: str
    links: tuple
    joints: dict
    parent_joint: dict
    root: str

    def leaves(self):
        """Links without a child joint, in document order."""
        parents = {j.parent for j in self.joints.values()}
        return [link for link in self.links if link not in parents]

    def _walk_up(self, link):
        yield link
        while link in self.parent_joint:
            link = self.joints[self.parent_joint[link]].parent
            yield link

    def ancestors(self, link):
        """``link`` and the links above it, up to the root, nearest first."""
        out = [link]
        while out[-1] in self.parent_joint:
            out.append(self.joints[self.parent_joint[out[-1]]].parent)
        return out

    def check_link(self, link, name):
        """Raise URDFError unless ``link`` is a link of this tree (the message lists them)."""
        if not isinstance(link, str) or link not in self.links:
            shown = ", ".join(repr(x) for x in self.links[:40])
            more = f" (and {len(self.links) - 40} more)" if len(self.links) > 40 else ""
            raise URDFError(f"{name} must be a link of robot '{self.name}': one of {shown}"
                            f"{more}; got {link!r}.")
        return link

    def chain(self, base, tip):
        """The joints from ``base`` down to ``tip``, in order from the base.

        Raises URDFError when ``base`` is not ``tip`` or one of its ancestors.
        """
        self.check_link(base, "base_link")
        self.check_link(tip, "tip_link")
        above = self.ancestors(tip)
        if base not in above:
            raise URDFError(
                f"base_link must be tip_link '{tip}' or one of its ancestors: one of "
                f"{', '.join(repr(x) for x in above)}; got {base!r}.")
        joints = []
        link = tip
        while link != base:
            joint = self.joints[self.parent_joint[link]]
            joints.append(joint)
            link = joint.parent
        return joints[::-1]


def parse_urdf(urdf):
    """Read a URDF document (the text itself, as ``robot_description`` carries it).

    Parameters
    ----------
    urdf : str or bytes
        The XML text of a URDF with a ``<robot>`` root element.

    Returns
    -------
    RobotTree

    Raises
    ------
    URDFError
        Not XML, not a ``<robot>``, a joint without a required element, a link with two
        parents, a joint naming an undeclared link, or not exactly one root link.
    """
    if isinstance(urdf, bytes):
        urdf = urdf.decode("utf-8")
    if not isinstance(urdf, str):
        raise TypeError(f"urdf must be the URDF text (str or bytes), got {type(urdf).__name__}.")
    text = urdf.strip()
    if not text.startswith("<"):
        shown = text[:60] + ("..." if len(text) > 60 else "")
        raise URDFError("urdf must be the URDF text (an XML document starting with '<', as "
                        f"robot_description carries it), got {shown!r}; to read a file use "
                        "KinematicChain.from_urdf_file.")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(f"urdf is not well-formed XML: {exc}.") from None
    if root.tag != "robot":
        raise URDFError(f"urdf must have a <robot> root element, got <{root.tag}>.")
    links = []
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            raise URDFError("every <link> must have a name attribute; one has none.")
        if name in links:
            raise URDFError(f"link names must be unique, got '{name}' twice.")
        links.append(name)
    if not links:
        raise URDFError("urdf must declare at least one <link>, got none.")
    joints, parent_joint = {}, {}
    declared = set(links)
    for element in root.findall("joint"):
        joint = _joint(element)
        if joint.name in joints:
            raise URDFError(f"joint names must be unique, got '{joint.name}' twice.")
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in declared:
                raise URDFError(f"joint '{joint.name}': {role} link '{link}' is not a declared "
                                "<link>.")
        if joint.child in parent_joint:
            raise URDFError(f"link '{joint.child}' has two parent joints: "
                            f"'{parent_joint[joint.child]}' and '{joint.name}'.")
        joints[joint.name] = joint
        parent_joint[joint.child] = joint.name
    roots = [link for link in links if link not in parent_joint]
    if len(roots) != 1:
        raise URDFError(f"urdf must have exactly one root link (a link no joint has as child), "
                        f"got {len(roots)}: {roots}.")
    tree = RobotTree(root.get("name", ""), tuple(links), joints, parent_joint, roots[0])
    for link in links:      # a loop leaves a link whose ancestors never reach the root
        seen = set()
        for up in tree._walk_up(link):
            if up in seen:
                raise URDFError(f"urdf joints must form a tree, got a loop through '{up}'.")
            seen.add(up)
    return tree
