"""The parameter table, config/pndmp.yaml and the wiring table agree (no ROS needed)."""
import ast
import os
import re
import sys
import types

import pytest
from ruamel.yaml import YAML

from pndmp_ros import _logic
from pndmp_ros._logic.arm import ArmExecutorCore
from pndmp_ros._logic.wiring import ENDPOINTS, TIMERS
from pndmp_ros.parameters import PARAMETERS, SIM_CAMERA_POSE, declare_parameters, describe

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
CORES = {"trajectory_server": _logic.TrajectoryServerCore,
         "demo_collector": _logic.DemoCollectorCore,
         "sim_bridge": _logic.SimBridgeNodeCore,
         "bottle_detector": _logic.BottleDetectorCore,
         "arm_executor": ArmExecutorCore}


def _yaml():
    with open(os.path.join(ROOT, "config", "pndmp.yaml"), encoding="utf-8") as fh:
        return YAML(typ="safe").load(fh)


def test_config_file_has_every_parameter_with_the_declared_default():
    data = _yaml()
    assert set(data) == {f"/**/{node}" for node in PARAMETERS}
    for node, specs in PARAMETERS.items():
        values = data[f"/**/{node}"]["ros__parameters"]
        assert set(values) == {s.name for s in specs}, node
        for s in specs:
            assert values[s.name] == s.default, (node, s.name)
            # the YAML type is the declared type (an int where a float is declared would
            # make the ROS declaration fail with a type mismatch)
            assert type(values[s.name]) is type(s.default), (node, s.name)
            if isinstance(s.default, list):
                assert all(type(v) is type(s.default[0]) for v in values[s.name])


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def test_defaults_are_inside_their_ranges_and_numbers_have_units():
    for node, specs in PARAMETERS.items():
        for s in specs:
            if s.low is not None:
                assert s.low <= s.default <= s.high, (node, s.name)
            assert s.description, (node, s.name)
            if _is_number(s.default):
                assert s.unit, (node, s.name)
    assert describe("trajectory_server")["negative_weight"].read_only is False
    assert describe("sim_bridge")["obstacles"].read_only is False
    assert all(s.read_only for n, specs in PARAMETERS.items() for s in specs
               if s.name not in ("negative_weight", "obstacles"))


class _Msg:
    """Stand-in for an rcl_interfaces message class (keyword fields, like rclpy's)."""

    def __init__(self, **fields):
        self.floating_point_range, self.integer_range = [], []
        self.__dict__.update(fields)


class _RecordingNode:
    """Stand-in for ``rclpy.node.Node``: records each declaration and answers it like a node
    started with a params file holding ``overrides``."""

    def __init__(self, overrides):
        self.overrides, self.declared = overrides, {}

    def declare_parameter(self, name, value, descriptor):
        assert name not in self.declared, f"{name} declared twice"
        self.declared[name] = (value, descriptor)
        return types.SimpleNamespace(value=self.overrides.get(name, value))


@pytest.fixture
def fake_rcl_interfaces(monkeypatch):
    """``rcl_interfaces.msg`` with the three classes declare_parameters uses (no ROS here)."""
    msg = types.ModuleType("rcl_interfaces.msg")
    msg.ParameterDescriptor = msg.FloatingPointRange = msg.IntegerRange = _Msg
    pkg = types.ModuleType("rcl_interfaces")
    pkg.msg = msg
    monkeypatch.setitem(sys.modules, "rcl_interfaces", pkg)
    monkeypatch.setitem(sys.modules, "rcl_interfaces.msg", msg)


@pytest.mark.parametrize("node_name", sorted(PARAMETERS))
def test_declare_parameters_gives_each_descriptor_its_unit_range_and_access(
        fake_rcl_interfaces, node_name):
    specs = describe(node_name)
    first = next(iter(specs))
    node = _RecordingNode({first: "from the params file"})
    values = declare_parameters(node, node_name)
    # every parameter declared once with its default; the node's value (params file) returned
    assert set(node.declared) == set(values) == set(specs)
    assert values[first] == "from the params file"
    for name, (default, d) in node.declared.items():
        s = specs[name]
        assert default == s.default and values.get(name) == node.overrides.get(name, s.default)
        assert d.read_only is s.read_only
        # what `ros2 param describe` shows: the description, then the unit in brackets
        assert d.description.startswith(s.description)
        if s.unit:
            assert d.description.endswith(f" [{s.unit}]"), name
        bounded = _is_number(s.default) and s.low is not None
        floats = [(r.from_value, r.to_value, r.step) for r in d.floating_point_range]
        ints = [(r.from_value, r.to_value, r.step) for r in d.integer_range]
        if bounded and isinstance(s.default, float):
            assert floats == [(s.low, s.high, 0.0)] and ints == [], name
        elif bounded:
            assert ints == [(s.low, s.high, 0)] and floats == [], name
            assert all(type(v) is int for v in ints[0]), name
        else:
            assert floats == ints == [], name


def test_camera_pose_is_a_rigid_transform_of_the_simulated_camera():
    from pndmp_ros._logic.bottle_detector import check_pose_matrix

    m = check_pose_matrix(SIM_CAMERA_POSE)
    # optical z (forward) points straight down from 0.85 m above the box centre
    assert list(m[:3, 2]) == [0.0, 0.0, -1.0] and list(m[:3, 3]) == [0.55, 0.0, 0.85]


def test_camera_pose_matches_the_simulated_camera():
    import numpy as np

    from pndmp_sim_bridge import GraspScene, SimBridgeCore

    with GraspScene(seed=0) as scene:
        model = SimBridgeCore(scene).camera.model
        np.testing.assert_allclose(model.world_from_camera,
                                   np.reshape(SIM_CAMERA_POSE, (4, 4)), atol=1e-6)


def test_every_handler_exists_and_every_qos_is_known():
    for node, endpoints in ENDPOINTS.items():
        core = CORES[node]
        for e in endpoints:
            assert e.kind in ("pub", "sub", "srv")
            if e.kind in ("sub", "srv"):
                assert callable(getattr(core, e.handler, None)), (node, e.handler)
            if e.kind in ("pub", "sub"):
                assert e.qos in ("PATH", "MODEL", "LATCHED", "EVENT", "SENSOR"), (node, e.name)
            assert e.type.count("/") == 2
        for t in TIMERS[node]:
            assert callable(getattr(core, t.handler, None))
            assert t.rate_parameter in describe(node)


def test_publishers_and_subscribers_match_across_nodes():
    """Every topic a node subscribes is published by some node with the same type and QoS,
    except the operator's topics (demonstrations, mark_negative from a person)."""
    pubs = {(e.name, e.type, e.qos) for es in ENDPOINTS.values() for e in es if e.kind == "pub"}
    external = {"demonstrations", "execute"}
    for node, endpoints in ENDPOINTS.items():
        for e in endpoints:
            if e.kind == "sub" and e.name not in external:
                assert (e.name, e.type, e.qos) in pubs, (node, e.name)


@pytest.mark.parametrize("name", ["pndmp.launch.py", "sim.launch.py"])
def test_launch_files_declare_the_issue_arguments(name):
    with open(os.path.join(ROOT, "launch", name), encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    declared = {node.args[0].value for node in ast.walk(tree)
                if isinstance(node, ast.Call) and getattr(node.func, "id", "")
                == "DeclareLaunchArgument"}
    assert {"namespace", "data_dir", "params_file"} <= declared
    executables = {kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
                   for kw in node.keywords if kw.arg == "executable"}
    expected = {"trajectory_server", "demo_collector", "arm_executor", "sim_bridge"} \
        if name == "pndmp.launch.py" else {"sim_bridge", "bottle_detector", "rviz2"}
    assert executables == expected


def test_every_endpoint_name_is_relative_to_the_namespace():
    # two robots in two namespaces on one ROS domain must not share a topic or a service
    for node, endpoints in ENDPOINTS.items():
        for e in endpoints:
            assert not e.name.startswith("/") and not e.name.startswith("~"), (node, e.name)


def test_sim_launch_starts_rviz_only_when_asked():
    """rviz:=true starts rviz2 with config/pndmp.rviz; the default false never looks it up."""
    with open(os.path.join(ROOT, "launch", "sim.launch.py"), encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    calls = [node for node in ast.walk(tree) if isinstance(node, ast.Call)]
    (arg,) = [c for c in calls if getattr(c.func, "id", "") == "DeclareLaunchArgument"
              and c.args[0].value == "rviz"]
    assert {kw.arg: kw.value.value for kw in arg.keywords
            if isinstance(kw.value, ast.Constant)}["default_value"] == "false"
    (rviz,) = [c for c in calls if any(kw.arg == "executable" and kw.value.value == "rviz2"
                                       for kw in c.keywords)]
    keywords = {kw.arg: kw.value for kw in rviz.keywords}
    condition = keywords["condition"]
    assert condition.func.id == "IfCondition"
    assert ast.unparse(condition.args[0]) == "LaunchConfiguration('rviz')"
    assert "pndmp.rviz" in ast.unparse(keywords["arguments"])
    assert ast.unparse(keywords["namespace"]) == "namespace"


def test_sim_launch_turns_auto_mark_collisions_on():
    with open(os.path.join(ROOT, "launch", "sim.launch.py"), encoding="utf-8") as fh:
        text = fh.read()
    assert '"auto_mark_collisions": True' in text
    assert "pndmp.launch.py" in text


# --------------------------------------------------------------------------- target loop

def test_every_target_loop_setting_is_one_collector_parameter_and_back():
    import dataclasses

    from pndmp_core.dagger import TargetLoopSettings
    from pndmp_ros.parameters import TARGET_PARAMETERS, target_settings

    fields = [f.name for f in dataclasses.fields(TargetLoopSettings)]
    declared = [s.name for s in describe("demo_collector").values()
                if s.name.startswith("target_")]
    assert declared == [f"target_{f}" for f in fields] == [s.name for s in TARGET_PARAMETERS]
    defaults = {s.name: s.default for s in describe("demo_collector").values()}
    # the node's defaults are the loop's, but for the margin the rollouts need (3 mm)
    assert target_settings(defaults) == TargetLoopSettings(margin=0.003) == target_settings()
    changed = target_settings({"target_push": 0.9, "target_trust_region": 2.5,
                               "target_lambda_grid": [0.0, 0.5, 1.0],
                               "target_widening": "fallback"})
    assert (changed.push, changed.trust_region, changed.lambda_grid, changed.widening) == (
        0.9, 2.5, (0.0, 0.5, 1.0), "fallback")
    assert target_settings({"target_trust_region": 0.0}).trust_region is None
    with pytest.raises(ValueError, match=re.escape("push must be in (0, 100], got 0.0.")):
        target_settings({"target_push": 0.0})
    assert TargetLoopSettings.from_dict(changed.to_dict()) == changed


def test_the_node_fits_and_runs_the_loop_the_obstacles_benchmark_measures(tmp_path):
    """The collector with the node's default parameters and the benchmark's pillar case (the
    collector's scenario run through the core loop) train the same PNDMP, and the loop
    settings differ only in the margin its rollouts need; ROS-free."""
    from pndmp_core.dagger import TargetLoopSettings
    from pndmp_core.pndmp import PNDMP
    from pndmp_experiments.obstacle_suite import PILLAR_MODEL
    from pndmp_experiments.obstacles import TARGET_MODEL_SETTINGS
    from pndmp_ros.parameters import collector_model_params, target_settings
    from pndmp_ros.store import DemoStore

    defaults = {s.name: s.default for s in describe("demo_collector").values()}
    store = DemoStore.open_dir(tmp_path)
    core = _logic.DemoCollectorCore(store, model_path=tmp_path / "model.json",
                                    model_params=collector_model_params(defaults),
                                    negative_mode=defaults["negative_mode"],
                                    settings=target_settings(defaults))
    try:
        node = PNDMP(**core.fit_params).get_params()
        # the benchmark: the pillar's model, no overrides, then what dagger() sets
        benchmark = PNDMP(negative_weight=defaults["train_negative_weight"],
                          **{**PILLAR_MODEL, **TARGET_MODEL_SETTINGS})
        benchmark.set_params(**TargetLoopSettings().model_params())
        assert node == benchmark.get_params()
        assert TARGET_MODEL_SETTINGS == {}
        assert core.settings == TargetLoopSettings().replace(margin=0.003)
    finally:
        core.shutdown()
        store.close()


def test_the_plan_service_guards_with_the_collectors_settings():
    """The collector sends its ``target_*`` settings with the stored contacts; the server's
    guard then runs with them (one loop, one set of settings)."""
    import json

    from pndmp_core.dagger import TargetLoopSettings
    from pndmp_ros.parameters import target_settings

    server = _logic.TrajectoryServerCore(plan_mode="guarded")
    assert server.settings == TargetLoopSettings()
    mine = target_settings({"target_shape_bound_fraction": 0.8, "target_max_widenings": 1})
    contacts = {"margin": 0.003, "tips": [[0.1, 0.0, 0.2]], "normals": [[0.0, 0.0, -1.0]],
                "depths": [0.004], "retrain": 3, "settings": mine.to_dict()}
    assert server.set_constraints_json(json.dumps(contacts)) == 1
    assert server.settings == mine
    contacts["settings"] = {"shape_bound_fraction": -1.0}
    with pytest.raises(ValueError, match="shape_bound_fraction must be in"):
        server.set_constraints_json(json.dumps(contacts))
    assert server.settings == mine and server.contacts_retrain == 3    # nothing half-applied
