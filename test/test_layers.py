"""The package layering, enforced: every import in the source obeys the table below.

| package           | may import (besides the standard library and itself)            |
|-------------------|-----------------------------------------------------------------|
| pndmp_core        | numpy, scipy                                                    |
| pndmp_perception  | pndmp_core, numpy, scipy, cv2                                   |
| pndmp_sim_bridge  | pndmp_core, pndmp_perception, numpy, scipy, pybullet,           |
|                   | matplotlib, cv2                                                 |
| pndmp_kinematics  | pndmp_core, numpy, scipy                                        |
| pndmp_ros         | pndmp_core, pndmp_perception, pndmp_kinematics, numpy, scipy;   |
|                   | node modules also rclpy, ROS message packages, pndmp_sim_bridge |
| pndmp_experiments | pndmp_core, pndmp_sim_bridge, pndmp_perception, numpy, scipy,   |
|                   | matplotlib, tqdm, movement_primitives (optional, lazily)        |
| pndmp_cli         | all of the above (and rosbags, tqdm)                            |

ROS-free modules of pndmp_ros: ``_logic/``, ``conversions.py``, ``store.py``, ``validation.py``.
No module imports another package's ``_private`` module (a path segment starting with ``_``).
"""
import ast
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OURS = ("pndmp_core", "pndmp_perception", "pndmp_sim_bridge", "pndmp_kinematics", "pndmp_ros",
        "pndmp_experiments", "pndmp_cli")
ROS = {"rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "std_srvs", "nav_msgs",
       "geometry_msgs", "sensor_msgs", "visualization_msgs", "launch", "launch_ros",
       "launch_testing", "launch_testing_ros", "ament_index_python"}
NUMERIC = {"numpy", "scipy"}
ALLOWED = {
    "pndmp_core": NUMERIC,
    "pndmp_perception": NUMERIC | {"pndmp_core", "cv2"},
    "pndmp_sim_bridge": NUMERIC | {"pndmp_core", "pndmp_perception", "pybullet",
                                   "pybullet_data", "pybullet_utils", "matplotlib", "cv2"},
    "pndmp_kinematics": NUMERIC | {"pndmp_core"},
    "pndmp_ros": NUMERIC | {"pndmp_core", "pndmp_perception", "pndmp_kinematics"},
    "pndmp_experiments": NUMERIC | {"pndmp_core", "pndmp_sim_bridge", "pndmp_perception",
                                    "matplotlib", "tqdm", "movement_primitives"},
    "pndmp_cli": NUMERIC | set(OURS) | {"rosbags", "tqdm", "matplotlib"},
}
ROS_FREE = ("pndmp_ros/_logic/", "pndmp_ros/conversions.py", "pndmp_ros/store.py",
            "pndmp_ros/validation.py")
NODE_EXTRA = ROS | {"pndmp_sim_bridge"}


def _sources():
    for package in OURS:
        for folder, _, files in os.walk(os.path.join(ROOT, package)):
            for name in sorted(files):
                if name.endswith(".py"):
                    path = os.path.join(folder, name)
                    yield package, os.path.relpath(path, ROOT).replace(os.sep, "/")


def _module_of(relpath):
    parts = relpath[:-3].split("/")
    return parts[:-1] if parts[-1] == "__init__" else parts


def imports(relpath):
    """Absolute dotted names imported by a source file (relative imports resolved).

    ``from a.b import c`` gives ``a.b`` and ``a.b.c``; ``import a.b`` gives ``a.b``.
    """
    with open(os.path.join(ROOT, relpath), encoding="utf-8") as fh:
        tree = ast.parse(fh.read(), relpath)
    here = _module_of(relpath)
    package = here if relpath.endswith("__init__.py") else here[:-1]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            names.append(mod)
            names += [f"{mod}.{alias.name}" for alias in node.names]
    return names


def _private(name):
    return any(part.startswith("_") and not part.startswith("__")
               for part in name.split(".")[1:])


def violations(package, relpath):
    """What ``relpath`` (in ``package``) imports against the table; empty when it obeys."""
    allowed = set(ALLOWED[package]) | {package}
    if package == "pndmp_ros" and not relpath.startswith(ROS_FREE):
        allowed |= NODE_EXTRA
    bad = []
    for name in imports(relpath):
        top = name.split(".")[0]
        if top in sys.stdlib_module_names or top == "__future__":
            continue
        if top not in allowed:
            found = name if top in OURS else top
        elif top in OURS and top != package and _private(name):
            found = f"{name} (another package's private module)"
        else:
            continue
        if not any(found.startswith(b.split(" ")[0]) for b in bad):
            bad.append(found)
    return bad


def test_the_walk_sees_every_package():
    seen = {package for package, _ in _sources()}
    assert seen == set(OURS)


@pytest.mark.parametrize("package,relpath", list(_sources()), ids=lambda v: str(v))
def test_imports_follow_the_layer_table(package, relpath):
    assert violations(package, relpath) == []


def test_a_violation_is_caught(tmp_path, monkeypatch):
    """The checker itself fails on what the table forbids."""
    fake = tmp_path / "pndmp_core"
    fake.mkdir()
    (fake / "bad.py").write_text("import rclpy\nfrom pndmp_sim_bridge._scene import X\n"
                                 "import cv2\nimport numpy\nfrom . import dmp\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", str(tmp_path))
    assert violations("pndmp_core", "pndmp_core/bad.py") == [
        "rclpy", "pndmp_sim_bridge._scene", "cv2"]
    (fake / "bad.py").write_text("from pndmp_core.dmp._rollout import rollout\n")
    assert violations("pndmp_ros", "pndmp_core/bad.py") == [
        "pndmp_core.dmp._rollout (another package's private module)"]


def test_rclpy_only_in_node_modules():
    """rclpy and message packages: pndmp_ros node modules, launch/ and test/ros only."""
    offenders = []
    for package, relpath in _sources():
        node_module = package == "pndmp_ros" and not relpath.startswith(ROS_FREE)
        if node_module:
            continue
        offenders += [f"{relpath}: {n}" for n in imports(relpath) if n.split(".")[0] in ROS]
    for folder in ("test", "bench"):
        for base, _, files in os.walk(os.path.join(ROOT, folder)):
            for name in files:
                rel = os.path.relpath(os.path.join(base, name), ROOT).replace(os.sep, "/")
                if name.endswith(".py") and not rel.startswith("test/ros/"):
                    offenders += [f"{rel}: {n}" for n in imports(rel)
                                  if n.split(".")[0] == "rclpy"]
    assert offenders == []
