"""The four nodes as processes, and a client that drives them as a user does, over DDS.

:class:`NodeProcess` starts one node through its console script (``trajectory_server
--ros-args -r __ns:=/pndmp -p name:=value ...``) in a session of its own, its output in a log
file; :class:`NodeSystem` starts the four of one namespace; :class:`UserClient` is an rclpy
node (a context of its own, spun on a background thread) with one method per thing an
operator does: publish a demonstration, label it, retrain, call ``plan``, publish ``execute``
and wait for the rollout, set a parameter. ``pndmp demo ros`` and ``test/ros`` are built on
them. DDS is confined to loopback by the caller (:func:`pndmp_ros.dds.use_loopback` before
``rclpy.init``; the processes inherit the environment).
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path


from . import conversions as cv
from ._logic.wiring import ENDPOINTS
from .qos import PROFILES

__all__ = ["NODES", "NodeProcess", "NodeSystem", "Rollout", "UserClient", "console_script",
           "topic_qos"]

NODES = ("trajectory_server", "demo_collector", "sim_bridge", "bottle_detector")


def topic_qos(topic, kind):
    """Return the QoS the nodes use on ``topic`` for ``kind`` "pub" or "sub" (wiring table)."""
    for endpoints in ENDPOINTS.values():
        for e in endpoints:
            if e.name == topic and e.kind == kind:
                return PROFILES[e.qos]
    raise KeyError(f"no node has a {kind} endpoint {topic!r}")


def console_script(name):
    """Return the path of the console script ``name`` (beside this Python, else on PATH)."""
    beside = Path(sys.executable).parent / name
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"the console script {name!r} is neither beside "
                                f"{sys.executable} nor on PATH: install pndmp (pip install -e .)")
    return found


def _param_text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if value else "''"
    return repr(value)


class NodeProcess:
    """One node run through its console script, in its own session, output to ``log_path``.

    Parameters
    ----------
    node : str
        One of :data:`NODES`.
    namespace : str
        ROS namespace, without the leading slash.
    parameters : dict
        ``-p name:=value`` arguments.
    log_path : path-like
        File that receives the process's stdout and stderr.
    env : dict, optional
        The environment (default ``os.environ``).
    """

    def __init__(self, node, namespace, parameters, log_path, env=None):
        self.node = node
        self.namespace = namespace
        args = ["--ros-args", "-r", f"__ns:=/{namespace}"]
        for name, value in parameters.items():
            args += ["-p", f"{name}:={_param_text(value)}"]
        self.command = [console_script(node)] + args
        self.log_path = Path(log_path)
        self._log = open(self.log_path, "w", encoding="utf-8")
        env = dict(os.environ if env is None else env, PYTHONUNBUFFERED="1",
                   RCUTILS_COLORIZED_OUTPUT="0")
        self.proc = subprocess.Popen(self.command, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, start_new_session=True)

    @property
    def output(self):
        """Everything the process printed so far."""
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def wait_for(self, pattern, timeout=60.0):
        """Wait until the output matches ``pattern`` (regex); False on timeout or exit."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if regex.search(self.output):
                return True
            if self.proc.poll() is not None:
                return bool(regex.search(self.output))
            time.sleep(0.05)
        return False

    def wait_ready(self, timeout=60.0):
        """Wait for the node's ``ready:`` log line."""
        return self.wait_for(rf"\b{self.node}\]: ready:", timeout)

    def interrupt(self, times=1, gap=0.1):
        """Send SIGINT ``times`` times, ``gap`` s apart (Ctrl-C, twice for an impatient user)."""
        for k in range(times):
            if k:
                time.sleep(gap)
            if self.proc.poll() is None:
                self.proc.send_signal(signal.SIGINT)

    def kill(self):
        """SIGKILL the process (``kill -9``) and wait for it."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        self._log.close()

    def wait(self, timeout=30.0):
        """Wait for the exit; returns the exit code (SIGKILL and ``None`` on timeout)."""
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            return None
        self._log.close()
        return rc


class NodeSystem:
    """The four nodes of one namespace, as processes sharing one data folder.

    Parameters
    ----------
    namespace : str
    data_dir : path-like
        The collector's store and the model file; node logs go to ``data_dir/logs``.
    parameters : dict, optional
        ``{node: {name: value}}`` added to the defaults below.
    nodes : sequence of str, default=NODES
    env : dict, optional
    """

    def __init__(self, namespace, data_dir, parameters=None, nodes=NODES, env=None):
        self.namespace = namespace
        self.data_dir = Path(data_dir)
        self.log_dir = self.data_dir / "logs"
        self.log_dir.mkdir(parents=True, exist_ok=True)
        model_path = str(self.data_dir / "model.json")
        self.parameters = {
            "trajectory_server": {"model_path": model_path},
            "demo_collector": {"data_dir": str(self.data_dir), "model_path": model_path},
            "sim_bridge": {},
            "bottle_detector": {},
            "arm_executor": {},
        }
        for node, extra in (parameters or {}).items():
            self.parameters.setdefault(node, {}).update(extra)
        self.env = env
        self.processes = {}
        try:
            for node in nodes:
                self.start(node)
        except BaseException:
            self.kill()             # no node outlives a failed start
            raise

    def start(self, node):
        """(Re)start ``node``; returns its :class:`NodeProcess`."""
        runs = sum(1 for p in self.log_dir.glob(f"{node}*.log"))
        log = self.log_dir / (f"{node}.log" if runs == 0 else f"{node}.{runs}.log")
        self.processes[node] = NodeProcess(node, self.namespace, self.parameters[node], log,
                                           self.env)
        return self.processes[node]

    def wait_ready(self, timeout=60.0):
        """Wait until every node logged ``ready:``; raises with the logs when one did not."""
        for node, process in self.processes.items():
            if not process.wait_ready(timeout):
                raise RuntimeError(f"{node} did not start within {timeout:g} s:\n"
                                   f"{process.output}")

    def stop(self, times=1, gap=0.1, timeout=30.0):
        """SIGINT every node ``times`` times; returns ``{node: exit code}``."""
        for process in self.processes.values():
            process.interrupt(times, gap)
        return {node: process.wait(timeout) for node, process in self.processes.items()}

    def kill(self):
        """SIGKILL whatever still runs (clean-up after a failure)."""
        for process in self.processes.values():
            if process.proc.poll() is None:
                process.kill()

    def outputs(self):
        """``{node: output}``."""
        return {node: process.output for node, process in self.processes.items()}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.kill()


@dataclass
class Rollout:
    """What the sim bridge reported for one ``execute``: the path played and its contacts."""

    collided: bool
    path: object            # PathArrays of the executed path
    contacts: list          # [(point (3,), normal (3,), depth m)]

    @property
    def depth(self):
        """Deepest contact, m (0 without contact)."""
        return max((c[2] for c in self.contacts), default=0.0)


class UserClient:
    """An rclpy node in a context of its own that talks to one namespace as a user does.

    Parameters
    ----------
    namespace : str
        The nodes' namespace, without the leading slash.
    name : str, default="pndmp_user"
    """

    def __init__(self, namespace, name="pndmp_user"):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Path as PathMsg
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Bool, Empty
        from sensor_msgs.msg import JointState
        from visualization_msgs.msg import MarkerArray

        from ._node import rclpy_factory

        self.rclpy = rclpy
        self.ns = "/" + namespace.strip("/")
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.factory = rclpy_factory()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._lock = threading.Lock()
        self.received = {"rollouts": [], "rollout_collided": [], "rollout_contacts": [],
                         "mark_negative": [], "bottle_pose": [], "demonstrations_markers": [],
                         "joint_states": []}
        for topic, msg_type in (("rollouts", PathMsg), ("rollout_collided", Bool),
                                ("rollout_contacts", PathMsg), ("mark_negative", Empty),
                                ("bottle_pose", PoseStamped),
                                ("demonstrations_markers", MarkerArray),
                                ("joint_states", JointState)):
            self.node.create_subscription(msg_type, f"{self.ns}/{topic}",
                                          self._keeper(topic), topic_qos(topic, "pub"))
        self._demonstrations = self.node.create_publisher(
            PathMsg, f"{self.ns}/demonstrations", topic_qos("demonstrations", "sub"))
        self._execute = self.node.create_publisher(PathMsg, f"{self.ns}/execute",
                                                   topic_qos("execute", "sub"))
        self._clients = {}
        self._publishers = {}
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _keeper(self, topic):
        def keep(msg):
            with self._lock:
                self.received[topic].append(msg)
        return keep

    def count(self, topic):
        """How many messages of ``topic`` arrived so far."""
        with self._lock:
            return len(self.received[topic])

    def last(self, topic):
        """Return the newest message of ``topic`` (None before the first)."""
        with self._lock:
            return self.received[topic][-1] if self.received[topic] else None

    @staticmethod
    def wait(predicate, timeout, what):
        """Poll ``predicate`` until true; raises ``TimeoutError`` naming ``what``."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:g} s waiting for {what}")
            time.sleep(0.02)

    def call(self, srv_type, name, request, timeout=60.0):
        """Call the service ``name`` (relative to the namespace) and return its response."""
        full = name if name.startswith("/") else f"{self.ns}/{name}"
        if full not in self._clients:
            self._clients[full] = self.node.create_client(srv_type, full)
        client = self._clients[full]
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {full} is not available after {timeout:g} s")
        future = client.call_async(request)
        self.wait(future.done, timeout, f"the answer of {full}")
        return future.result()

    # ------------------------------------------------------------------ what a user does
    def publish_demonstration(self, times, positions, stamp, timeout=30.0):
        """Publish one demonstration (times (n,) s, positions (n, 3) m) on ``demonstrations``."""
        self.wait(lambda: self._demonstrations.get_subscription_count() >= 1, timeout,
                  f"the collector's subscription to {self.ns}/demonstrations")
        self._demonstrations.publish(cv.arrays_to_path(self.factory, times, positions,
                                                       frame_id="world", stamp=stamp))

    def label(self, positive=True, timeout=30.0):
        """``label_demonstration`` the newest one, retrying until it has arrived; the answer."""
        from std_srvs.srv import SetBool

        deadline = time.monotonic() + timeout
        while True:
            answer = self.call(SetBool, "label_demonstration", SetBool.Request(data=positive))
            if answer.success or time.monotonic() > deadline:
                return answer
            time.sleep(0.05)

    def call_set_bool(self, service, data, timeout=30.0):
        """Call a std_srvs/SetBool ``service`` (relative) with ``data``; the answer."""
        from std_srvs.srv import SetBool

        return self.call(SetBool, service, SetBool.Request(data=bool(data)), timeout)

    def retrain(self, timeout=120.0):
        """Call ``retrain``; returns the answer."""
        from std_srvs.srv import Trigger

        return self.call(Trigger, "retrain", Trigger.Request(), timeout=timeout)

    def plan(self, start, goal, timeout=30.0, goal_orientation=(0.0, 0.0, 0.0, 1.0)):
        """Call ``plan`` from ``start`` to ``goal`` (3,) m; returns the plan's PathArrays.

        ``goal_orientation`` (x, y, z, w) is the orientation the plan keeps.
        """
        from nav_msgs.srv import GetPlan

        request = GetPlan.Request()
        p, g = request.start.pose.position, request.goal.pose.position
        p.x, p.y, p.z = (float(v) for v in start)
        g.x, g.y, g.z = (float(v) for v in goal)
        q = request.goal.pose.orientation
        q.x, q.y, q.z, q.w = (float(v) for v in goal_orientation)
        request.start.header.frame_id = request.goal.header.frame_id = "world"
        return cv.path_to_arrays(self.call(GetPlan, "plan", request, timeout).plan)

    def execute(self, plan, stamp, timeout=60.0, subscribers=2):
        """Publish ``plan`` on ``execute`` stamped ``stamp``; wait for and return the Rollout.

        ``subscribers``: the executors (sim bridge or arm executor) and the collector.
        """
        self.wait(lambda: self._execute.get_subscription_count() >= subscribers, timeout,
                  f"{subscribers} subscribers (executor, collector) of {self.ns}/execute")
        before = {t: self.count(t) for t in ("rollouts", "rollout_collided",
                                             "rollout_contacts")}
        rel = plan.stamps - plan.stamps[0]
        self._execute.publish(cv.arrays_to_path(self.factory, rel, plan.positions,
                                                frame_id="world", stamp=stamp,
                                                orientations=plan.orientations))
        self.wait(lambda: all(self.count(t) > n for t, n in before.items()), timeout,
                  "the rollout of the sim bridge")
        with self._lock:
            collided = self.received["rollout_collided"][before["rollout_collided"]].data
            contacts_msg = self.received["rollout_contacts"][before["rollout_contacts"]]
            path = cv.path_to_arrays(self.received["rollouts"][before["rollouts"]])
        contacts = [(c["point"], c["normal"], c["depth"])
                    for c in cv.contacts_from_message(contacts_msg)]
        return Rollout(bool(collided), path, contacts)

    def stored_labels(self):
        """``{demonstration id: "positive" | "negative" | None}`` from the newest markers.

        The collector republishes ``demonstrations_markers`` (latched) after every change of
        its store; a strip's colour is its label (:data:`markers.LABEL_COLOURS`), as RViz
        shows it. Empty before the first markers message.
        """
        from ._logic.markers import LABEL_COLOURS, NS_DEMONSTRATIONS

        msg = self.last("demonstrations_markers")
        if msg is None:
            return {}
        by_colour = {tuple(round(v, 3) for v in c[:3]): label
                     for label, c in LABEL_COLOURS.items()}
        return {m.id: by_colour.get((round(m.color.r, 3), round(m.color.g, 3),
                                     round(m.color.b, 3)), None)
                for m in msg.markers if m.ns == NS_DEMONSTRATIONS and m.action == 0}

    def wait_negatives(self, count, timeout=30.0):
        """Wait until the collector's markers show ``count`` negatives; returns the labels."""
        self.wait(lambda: sum(v == "negative" for v in self.stored_labels().values()) >= count,
                  timeout, f"{count} negative(s) in the collector's store")
        return self.stored_labels()

    def bottle_position(self, timeout=30.0):
        """Wait for ``bottle_pose`` (the detector's) and return its position (3,), m."""
        self.wait(lambda: self.count("bottle_pose") > 0, timeout, "bottle_pose")
        position, _, _, _ = cv.pose_stamped_to_arrays(self.last("bottle_pose"))
        return position

    def set_parameter(self, node, name, value, timeout=30.0):
        """Set ``node``'s parameter ``name`` (its ``set_parameters`` service); the result."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()])
        answer = self.call(SetParameters, f"{node}/set_parameters", request, timeout)
        return answer.results[0]

    def publish(self, topic, msg, timeout=30.0, subscribers=1):
        """Publish ``msg`` on ``topic`` (relative to the namespace) once it has subscribers.

        The QoS is the one the nodes subscribe with (the wiring table).
        """
        full = f"{self.ns}/{topic}"
        if full not in self._publishers:
            self._publishers[full] = self.node.create_publisher(type(msg), full,
                                                                topic_qos(topic, "sub"))
        publisher = self._publishers[full]
        self.wait(lambda: publisher.get_subscription_count() >= subscribers, timeout,
                  f"{subscribers} subscriber(s) of {full}")
        publisher.publish(msg)

    def latest_joint_state(self, timeout=30.0):
        """Return ``(names, positions)`` of the newest ``joint_states`` message."""
        self.wait(lambda: self.count("joint_states") > 0, timeout, "joint_states")
        msg = self.last("joint_states")
        return list(msg.name), list(msg.position)

    def topic_names(self):
        """Every topic name this client's participant has discovered."""
        return {n for n, _ in self.node.get_topic_names_and_types()}

    def close(self):
        """Shut the client down (its context only): the spin thread ends before the node goes."""
        self.executor.shutdown()
        self.thread.join(timeout=5)
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)
