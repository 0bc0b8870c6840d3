"""Every parameter of every node: name, default, unit, range, description.

The table is plain data (importable without ROS, checked against ``config/pndmp.yaml`` by
the tests; the collector's ``target_*`` entries are generated from the fields of
``pndmp_core.dagger.TargetLoopSettings``, one parameter per field, and
:func:`target_settings` maps them back); :func:`declare_parameters` declares a node's
parameters from it with a ``ParameterDescriptor`` each (description with the unit,
``floating_point_range`` / ``integer_range`` when bounded, ``read_only`` unless the value may
change at run time), so ``ros2 param describe`` shows them all.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

__all__ = ["ParamSpec", "PARAMETERS", "TARGET_PARAMETERS", "collector_model_params",
           "declare_parameters", "describe", "target_settings", "SIM_CAMERA_POSE"]

# world_from_camera of the simulated overhead camera's optical frame (x right, y down,
# z forward): 0.85 m above the box centre (0.55, 0), looking down, image up = world +x.
SIM_CAMERA_POSE = (0.0, -1.0, 0.0, 0.55,
                   -1.0, 0.0, 0.0, 0.0,
                   0.0, 0.0, -1.0, 0.85,
                   0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter.

    ``low``/``high`` bound a number (inclusive); ``read_only`` is False only for parameters
    that a node applies at run time.
    """

    name: str
    default: Any
    description: str
    unit: str = ""
    low: Optional[float] = None
    high: Optional[float] = None
    read_only: bool = True

    def text(self):
        """Return the descriptor's description: the text, then the unit in brackets."""
        return f"{self.description} [{self.unit}]" if self.unit else self.description


def _target_parameters():
    """One ``target_<field>`` parameter per field of ``TargetLoopSettings``, in its order.

    Generated from the fields' metadata (description, unit, range, the ROS default: the
    collector's 3 mm margin, 0 for "no trust region", the grid as a list), so that the
    collector's parameters and the loop's settings cannot drift apart.
    """
    from pndmp_core.dagger import settings_fields

    specs = []
    for name, _, default, meta in settings_fields():
        number = isinstance(default, (int, float)) and not isinstance(default, bool)
        text = f"target loop: {meta['doc']}"
        specs.append(ParamSpec(f"target_{name}", default, text,
                               meta["ros_unit"] if (number or isinstance(default, (bool, list)))
                               else "",
                               meta["low"] if number else None,
                               meta["high"] if number else None))
    return tuple(specs)


TARGET_PARAMETERS = _target_parameters()
"""The collector's ``target_*`` parameters (:func:`_target_parameters`)."""


def target_settings(values=None):
    """Return the ``TargetLoopSettings`` of a node's parameter values (``target_*``).

    Parameters missing from ``values`` take their defaults; ``target_trust_region`` 0 means
    no trust region, ``target_shape_window`` 0 the automatic window; a value out of its
    field's range raises ``ValueError`` naming the field.
    """
    from pndmp_core.dagger import TargetLoopSettings

    values = dict(values or {})
    return TargetLoopSettings(**{spec.name[len("target_"):]: values.get(spec.name, spec.default)
                                 for spec in TARGET_PARAMETERS})


def collector_model_params(values=None):
    """Return the PNDMP keyword arguments of the collector's fresh fit from its parameters.

    ``n_components``, ``train_negative_weight`` and ``random_seed``; every other setting is
    PNDMP's default (the target loop's own model settings are applied on top by the
    collector, as ``dagger`` does: ``TargetLoopSettings.model_params()``).
    """
    spec = describe("demo_collector")
    values = dict(values or {})

    def get(name):
        return values.get(name, spec[name].default)

    return {"n_components": get("n_components"), "negative_weight": get("train_negative_weight"),
            "random_state": get("random_seed")}


_FRAME = ParamSpec("frame_id", "world", "frame of every path and pose")
_MAX_POSES = ParamSpec("max_poses", 10000, "paths with more poses are refused", "poses",
                       2, 10_000_000)

PARAMETERS = {
    "trajectory_server": (
        ParamSpec("negative_weight", 0.5,
                  "lambda at request time (docs/method.md, section 6): how strongly plans "
                  "avoid the negatives; applied through the lambda path, no retraining; "
                  "changeable at run time",
                  "dimensionless", 0.0, 2.0, read_only=False),
        ParamSpec("duration", 0.0, "plan duration; 0 means the model's (mean of its "
                                   "positives)", "s", 0.0, 3600.0),
        ParamSpec("n_points", 0, "poses per plan; 0 means the model's", "poses", 0, 1_000_000),
        _FRAME,
        ParamSpec("model_path", "~/.ros/pndmp/model.json",
                  "model file loaded at start if present (the collector saves here)", "path"),
        ParamSpec("plan_mode", "guarded", "guarded: the DAgger loop's guard per request (the "
                                          "smallest lambda that clears the stored contacts "
                                          "near the plan, within the shape bound; lambda = 0 "
                                          "where none is near); fixed: every plan at "
                                          "negative_weight"),
        ParamSpec("constraint_radius", 0.05, "guarded: stored contacts farther than this from "
                                             "a request's lambda = 0 plan are ignored", "m",
                  0.0, 10.0),
    ),
    "demo_collector": (
        ParamSpec("data_dir", "~/.ros/pndmp",
                  "folder of the demonstration store (pndmp.db, SQLite WAL)", "path"),
        ParamSpec("model_path", "", "where the trained model is saved; empty means "
                                    "data_dir/model.json", "path"),
        _FRAME,
        _MAX_POSES,
        ParamSpec("retrain_on_negative", False, "retrain in the background after every new "
                                                "negative", "bool"),
        ParamSpec("n_components", 4, "Gaussian components of a freshly fitted model",
                  "components", 1, 64),
        ParamSpec("train_negative_weight", 0.5, "lambda used in training (top of the lambda "
                                                "path)", "dimensionless", 0.0, 0.99),
        ParamSpec("random_seed", 0, "seed of the k-means++ initialisation", "seed", 0,
                  2**31 - 1),
        ParamSpec("negative_push", 0.5, "informative negative: displacement into the obstacle "
                                        "as a fraction of the contact depth", "fraction",
                  0.0, 100.0),
        ParamSpec("negative_window", 30, "informative negative: half-width of the smooth "
                                         "window around a contact", "samples", 1, 100000),
        ParamSpec("negative_mode", "target", "how a failed rollout becomes a training "
                                             "negative: target (the converging loop of "
                                             "docs/method.md, section 7; the default) or "
                                             "informative (the rollout pushed into the "
                                             "obstacle)"),
        *TARGET_PARAMETERS,
        ParamSpec("mark_timeout", 5.0, "a mark_negative with no unmarked rollout waits this "
                                       "long for the next rollout", "s", 0.0, 3600.0),
        ParamSpec("min_extent", 0.001, "demonstrations that move less (largest per-axis "
                                       "range) are refused", "m", 0.0, 10.0),
        ParamSpec("min_relative_extent", 0.05, "demonstrations that move less than this "
                                               "fraction of the stored positives' median "
                                               "start-goal distance are refused",
                  "fraction", 0.0, 1.0),
        ParamSpec("base_frame", "panda_link0", "record_demonstration: base link of the "
                                               "kinematic chain (the frame of the stored "
                                               "path, frame_id)"),
        ParamSpec("tip_frame", "panda_grasptarget", "record_demonstration: the link whose "
                                                    "poses are recorded"),
        ParamSpec("joint_names", "", "record_demonstration: the chain's joints, separated by "
                                     "spaces or commas; empty means the URDF chain's"),
        ParamSpec("urdf_file", "", "record_demonstration: URDF file of the arm; empty means "
                                   "the robot_description topic", "path"),
    ),
    "sim_bridge": (
        _FRAME,
        ParamSpec("camera_frame", "camera_optical_frame", "frame of the camera images"),
        ParamSpec("camera_rate", 2.0, "rate of camera frames", "Hz", 0.1, 60.0),
        ParamSpec("joint_state_rate", 50.0, "rate of joint_states, and of the steps of a "
                                            "joint trajectory being played", "Hz", 1.0,
                  1000.0),
        ParamSpec("auto_mark_collisions", False, "publish mark_negative when a rollout "
                                                 "collides (closes the DAgger loop)", "bool"),
        ParamSpec("mode", "kinematic", "playback: kinematic (IK, exact contacts) or physics "
                                       "(position control at 240 Hz)"),
        ParamSpec("seed", 0, "scene seed (bottle placement)", "seed", 0, 2**31 - 1),
        ParamSpec("bottle_cell", -1, "grid cell 0-8 of the bottle; -1 means the seed's",
                  "cell", -1, 8),
        _MAX_POSES,
        ParamSpec("execute_paths", True, "play execute Paths (Cartesian, by PyBullet's IK); "
                                         "false when an arm_executor sends joint trajectories",
                  "bool"),
        ParamSpec("obstacles", "", "unmodelled static boxes, 'hx hy hz x y z' per box (half "
                                   "extents, centre in the world frame), boxes separated by "
                                   "';'; empty means none; changeable at run time", "m",
                  read_only=False),
    ),
    "arm_executor": (
        _FRAME,
        ParamSpec("base_frame", "panda_link0", "base link of the kinematic chain: the frame of "
                                               "execute paths and rollouts (frame_id)"),
        ParamSpec("tip_frame", "panda_grasptarget", "link whose pose the plans give (the "
                                                    "grasp target of the Panda's hand)"),
        ParamSpec("joint_names", "", "the controller's joints, separated by spaces or commas; "
                                     "empty means the URDF chain's joints from the base"),
        ParamSpec("urdf_file", "", "URDF file of the arm; empty means the robot_description "
                                   "topic", "path"),
        ParamSpec("settle_time", 0.5, "the rollout keeps recording joint_states this long "
                                      "after the trajectory's end", "s", 0.0, 60.0),
        ParamSpec("rollout_check_rate", 20.0, "how often the end of a rollout is checked",
                  "Hz", 1.0, 1000.0),
        _MAX_POSES,
    ),
    "bottle_detector": (
        ParamSpec("world_frame", "world", "frame of bottle_pose"),
        ParamSpec("camera_pose", list(SIM_CAMERA_POSE),
                  "world_from_camera of the camera optical frame, 16 values row-major "
                  "(the simulated overhead camera by default)", "m"),
        ParamSpec("max_skew", 0.02, "largest stamp difference of a paired image and depth "
                                    "frame", "s", 0.0, 10.0),
    ),
}


def describe(node_name):
    """``{name: spec}`` of a node's parameters."""
    return {s.name: s for s in PARAMETERS[node_name]}


def declare_parameters(node, node_name):
    """Declare ``node_name``'s parameters on an rclpy ``node``; returns ``{name: value}``.

    Values come from the launch/params file when given, else the defaults above.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    values = {}
    for spec in PARAMETERS[node_name]:
        descriptor = ParameterDescriptor(description=spec.text(), read_only=spec.read_only)
        is_number = isinstance(spec.default, (int, float)) and not isinstance(spec.default,
                                                                              bool)
        if is_number and (spec.low is not None or spec.high is not None):
            if isinstance(spec.default, float):
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
            else:
                descriptor.integer_range = [IntegerRange(
                    from_value=int(spec.low), to_value=int(spec.high), step=0)]
        values[spec.name] = node.declare_parameter(spec.name, spec.default, descriptor).value
    return values
