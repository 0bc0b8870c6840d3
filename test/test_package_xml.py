"""package.xml passes catkin_pkg's validation; setup.py installs what ament and ros2 need.

If package.xml does not validate (a malformed maintainer email is enough), colcon silently
builds the package as a plain Python package without the ament index entry, and
``ros2 run`` / ``ros2 launch`` then say the package does not exist.
"""
import ast
import configparser
import glob
import importlib
import os
import re

from catkin_pkg.package import parse_package

ROOT = os.path.join(os.path.dirname(__file__), "..")
NODES = ("trajectory_server", "demo_collector", "sim_bridge", "bottle_detector", "arm_executor")


def _setup_call():
    with open(os.path.join(ROOT, "setup.py"), encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    (call,) = [n for n in ast.walk(tree) if isinstance(n, ast.Call)
               and getattr(n.func, "id", "") == "setup"]
    return {kw.arg: kw.value for kw in call.keywords}


def _strings(node):
    return [n.value for n in ast.walk(node) if isinstance(n, ast.Constant)
            and isinstance(n.value, str)]


def test_package_xml_validates_with_catkin_pkg():
    pkg = parse_package(os.path.join(ROOT, "package.xml"))
    pkg.validate()
    assert pkg.name == "pndmp"
    assert pkg.package_format == 3
    assert [(e.tagname, e.content) for e in pkg.exports] == [("build_type", "ament_python")]
    for m in pkg.maintainers:
        assert re.fullmatch(r"[^@\s]+@[^@\s]+\.[a-z]+", m.email), m.email


def test_package_xml_version_matches_setup_py():
    pkg = parse_package(os.path.join(ROOT, "package.xml"))
    kw = _setup_call()
    assert ast.literal_eval(kw["version"]) == pkg.version


def test_exec_depends_cover_the_ros_packages_the_nodes_use():
    from pndmp_ros._logic.wiring import ENDPOINTS

    pkg = parse_package(os.path.join(ROOT, "package.xml"))
    exec_deps = {d.name for d in pkg.exec_depends}
    interfaces = {e.type.split("/")[0] for es in ENDPOINTS.values() for e in es}
    assert interfaces <= exec_deps, interfaces - exec_deps
    assert {"rclpy", "launch", "launch_ros"} <= exec_deps
    test_deps = {d.name for d in pkg.test_depends}
    assert {"ament_flake8", "ament_pep257", "launch_testing", "launch_testing_ros"} <= test_deps


def test_setup_py_installs_the_ament_marker_package_xml_launch_and_config():
    kw = _setup_call()
    text = _strings(kw["data_files"])
    assert "share/ament_index/resource_index/packages" in text
    assert os.path.isfile(os.path.join(ROOT, "resource", "pndmp"))
    assert "package.xml" in text
    data = ast.unparse(kw["data_files"])
    assert 'glob("launch/*.launch.py")' in data.replace("'", '"')
    assert 'glob("config/*.yaml")' in data.replace("'", '"')
    launch = sorted(os.path.basename(p) for p in glob.glob(os.path.join(ROOT, "launch",
                                                                        "*.launch.py")))
    assert launch == ["pndmp.launch.py", "sim.launch.py"]
    assert os.path.isfile(os.path.join(ROOT, "config", "pndmp.yaml"))


def test_console_scripts_point_at_the_node_mains():
    kw = _setup_call()
    scripts = ast.literal_eval(kw["entry_points"])["console_scripts"]
    entries = dict(s.replace(" ", "").split("=") for s in scripts)
    for node in NODES:
        assert entries[node] == f"pndmp_ros.{node}:main"
        # the module exists (its import needs rclpy, so check the file, not the import)
        assert os.path.isfile(os.path.join(ROOT, "pndmp_ros", f"{node}.py"))
    assert entries["pndmp"] == "pndmp_cli:main"
    importlib.import_module("pndmp_cli").main  # noqa: B018


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    cfg = configparser.ConfigParser()
    cfg.read(os.path.join(ROOT, "setup.cfg"))
    assert cfg["develop"]["script_dir"] == "$base/lib/pndmp"
    assert cfg["install"]["install_scripts"] == "$base/lib/pndmp"
