"""What the four node modules share: the rclpy message factory, the endpoint wiring, ``main``.

:class:`CoreNode` creates a node's publishers, subscriptions, services and timers from
:mod:`pndmp_ros._logic.wiring` with the QoS of :mod:`pndmp_ros.qos`, one
``MutuallyExclusiveCallbackGroup`` per group named there, and routes every callback to the
core object's handler inside a guard: a handler that raises is logged as an error and the
node goes on (a service then answers ``success=False`` with the error, or an empty response).
While ROS is shutting down, an error of a callback (a publish on the shut-down context) is
dropped quietly. :func:`spin_node` is every node's ``main``.
"""
from __future__ import annotations

import gc
import importlib
import os
import signal
import traceback

import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from .conversions import MessageFactory
from ._logic.wiring import ENDPOINTS, TIMERS
from .parameters import declare_parameters
from .qos import PROFILES

__all__ = ["CoreNode", "RclpyMessageFactory", "rclpy_factory", "message_type", "spin_node"]

SPIN_POLL = 0.25    # s: the spin loop looks for a recorded signal at least this often


def message_type(name):
    """Return the rclpy class of ``"pkg/msg/Name"``, ``"pkg/srv/Name"`` or ``..._Request``.

    (What ``rosidl_runtime_py.utilities.get_message`` does: import ``pkg.msg``, take
    ``Name``.)
    """
    package, kind, type_name = name.split("/")
    part = None
    if kind == "srv":
        for suffix in ("_Request", "_Response"):
            if type_name.endswith(suffix):
                type_name, part = type_name[: -len(suffix)], suffix[1:]
    cls = getattr(importlib.import_module(f"{package}.{kind}"), type_name)
    return getattr(cls, part) if part else cls


class RclpyMessageFactory(MessageFactory):
    """A :class:`MessageFactory` over the rclpy message classes, with a fast Path builder.

    :meth:`build_path` makes each pose's six messages (``PoseStamped``, ``Header``, ``Time``,
    ``Pose``, ``Point``, ``Quaternion``) with ``object.__new__`` and fills the storage slots
    the generated classes keep behind their field properties (``_x`` behind ``x``), which skips
    the generated ``__init__`` (its imports, defaults and keyword look-ups) and the property
    calls: 483 poses build in about 0.7 ms instead of 6 ms (``bench/ros_plan.py``). The slots
    are an implementation detail of ``rosidl_generator_py``, so the factory checks them on
    first use: it builds two poses both ways and uses the slots only when the two are equal
    and the slot-built ones come back equal from the wire (serialised, then deserialised);
    otherwise (another generator version), and when
    ``ROS_PYTHON_CHECK_FIELDS=1`` asks for the generated field checks, it assigns the fields
    through the properties of default-constructed messages, as before. Both give equal
    messages (``test/ros/test_nodes_rclpy.py``).
    """

    def __init__(self):
        super().__init__(message_type, sequences="array")
        self._by_slots = None           # decided by the first build_path

    @property
    def builds_by_slots(self):
        """Whether :meth:`build_path` fills the slots (checked now if not yet)."""
        if self._by_slots is None:
            self._by_slots = self._slots_agree()
        return self._by_slots

    def build_path(self, frame_id, header_stamp, secs, nanosecs, positions, orientations):
        """Build a ``nav_msgs/Path`` (see :meth:`MessageFactory.build_path`), fields assigned."""
        build = self._poses_by_slots if self.builds_by_slots else self._poses_by_properties
        path = self.cls("nav_msgs/msg/Path")()
        path.header.frame_id = frame_id
        path.header.stamp.sec, path.header.stamp.nanosec = header_stamp
        path.poses = build(frame_id, secs, nanosecs, positions, orientations)
        return path

    def _slots_agree(self):
        """Whether slot-filled poses equal property-assigned ones, before and after the wire.

        Each slot-filled ``PoseStamped`` is serialised and read back, and must equal the
        property-assigned one: what the bytes mean is compared, not the bytes, since CDR's
        alignment padding is not initialised by every RMW (Fast DDS leaves it as it finds it).
        """
        if os.environ.get("ROS_PYTHON_CHECK_FIELDS", "") == "1":
            return False
        from rclpy.serialization import deserialize_message, serialize_message

        args = ("pndmp_check", [1, 2], [3, 999_999_999], [[0.1, -0.2, 0.3], [1e300, -0.0, 5e-324]],
                [[0.5, -0.5, 0.5, -0.5], [0.0, 0.0, 0.0, 1.0]])
        try:
            by_slots = self._poses_by_slots(*args)
            by_properties = self._poses_by_properties(*args)
            cls = self.cls("geometry_msgs/msg/PoseStamped")
            return by_slots == by_properties and all(
                deserialize_message(serialize_message(a), cls) == b
                for a, b in zip(by_slots, by_properties))
        except (AttributeError, TypeError):
            return False

    def _poses_by_slots(self, frame_id, secs, nanosecs, positions, orientations):
        new = object.__new__
        pose_stamped_cls = self.cls("geometry_msgs/msg/PoseStamped")
        header_cls = self.cls("std_msgs/msg/Header")
        time_cls = self.cls("builtin_interfaces/msg/Time")
        pose_cls = self.cls("geometry_msgs/msg/Pose")
        point_cls = self.cls("geometry_msgs/msg/Point")
        quaternion_cls = self.cls("geometry_msgs/msg/Quaternion")
        poses = []
        append = poses.append
        for s, ns, (x, y, z), (qx, qy, qz, qw) in zip(secs, nanosecs, positions, orientations):
            stamp = new(time_cls)
            stamp._sec, stamp._nanosec, stamp._check_fields = s, ns, False
            header = new(header_cls)
            header._stamp, header._frame_id, header._check_fields = stamp, frame_id, False
            point = new(point_cls)
            point._x, point._y, point._z, point._check_fields = x, y, z, False
            quaternion = new(quaternion_cls)
            quaternion._x, quaternion._y, quaternion._z, quaternion._w = qx, qy, qz, qw
            quaternion._check_fields = False
            pose = new(pose_cls)
            pose._position, pose._orientation, pose._check_fields = point, quaternion, False
            ps = new(pose_stamped_cls)
            ps._header, ps._pose, ps._check_fields = header, pose, False
            append(ps)
        return poses

    def _poses_by_properties(self, frame_id, secs, nanosecs, positions, orientations):
        pose_stamped = self.cls("geometry_msgs/msg/PoseStamped")
        poses = []
        append = poses.append
        for s, ns, (x, y, z), (qx, qy, qz, qw) in zip(secs, nanosecs, positions, orientations):
            ps = pose_stamped()
            header = ps.header
            header.frame_id = frame_id
            stamp = header.stamp
            stamp.sec = s
            stamp.nanosec = ns
            pose = ps.pose
            p = pose.position
            p.x = x
            p.y = y
            p.z = z
            q = pose.orientation
            q.x = qx
            q.y = qy
            q.z = qz
            q.w = qw
            append(ps)
        return poses


def rclpy_factory():
    """Make a :class:`MessageFactory` over the rclpy message classes (with the fast path)."""
    return RclpyMessageFactory()


class CoreNode(Node):
    """An rclpy node whose behaviour is a plain core object (see the module docstring)."""

    def __init__(self, node_name, **kwargs):
        super().__init__(node_name, **kwargs)
        self.factory = rclpy_factory()
        self._groups = {}
        self._publishers_by_name = {}
        self._endpoints = []

    # ------------------------------------------------------------------ set-up
    def declare_node_parameters(self, node_key):
        """Declare the node's parameters from :data:`pndmp_ros.parameters.PARAMETERS`."""
        return declare_parameters(self, node_key)

    def group(self, name):
        """Return the callback group ``name`` (created on first use)."""
        if name not in self._groups:
            self._groups[name] = MutuallyExclusiveCallbackGroup()
        return self._groups[name]

    def now_seconds(self):
        """Return the node clock's time, float seconds."""
        return self.get_clock().now().nanoseconds * 1e-9

    def publish(self, name, msg):
        """Publish ``msg`` on the endpoint ``name`` (thread-safe; used by the cores)."""
        self._publishers_by_name[name].publish(msg)

    def subscriber_count(self, name):
        """How many subscriptions the endpoint ``name``'s publisher has matched."""
        return self._publishers_by_name[name].get_subscription_count()

    def wire(self, node_key, core, parameters=None):
        """Create every endpoint and timer of ``node_key`` bound to ``core``'s handlers."""
        log = self.get_logger()
        for e in ENDPOINTS[node_key]:
            if e.kind == "pub":
                extra = {}
                if e.on_matched:
                    extra["event_callbacks"] = PublisherEventCallbacks(
                        matched=self._guard_matched(e, getattr(core, e.on_matched)))
                self._publishers_by_name[e.name] = self.create_publisher(
                    message_type(e.type), e.name, PROFILES[e.qos], **extra)
            elif e.kind == "sub":
                self._endpoints.append(self.create_subscription(
                    message_type(e.type), e.name, self._guard_topic(e, getattr(core, e.handler)),
                    PROFILES[e.qos], callback_group=self.group(e.group)))
            elif e.kind == "srv":
                self._endpoints.append(self.create_service(
                    message_type(e.type), e.name, self._guard_service(e, core),
                    callback_group=self.group(e.group)))
            log.debug(f"{e.kind} {e.name} ({e.type}, {e.qos or 'services default'} QoS)")
        for t in TIMERS[node_key]:
            rate = float((parameters or {})[t.rate_parameter])
            handler = getattr(core, t.handler)
            self._endpoints.append(self.create_timer(
                1.0 / rate, self._guard_timer(t.name, handler),
                callback_group=self.group(t.group)))
        qos = sorted({f"{e.name}: {e.qos}" for e in ENDPOINTS[node_key] if e.qos})
        log.info("QoS " + "; ".join(qos))

    # ------------------------------------------------------------------ guards
    def _guard_matched(self, endpoint, handler):
        def callback(info):
            if info.current_count_change <= 0:
                return          # a subscriber left
            try:
                handler()
            except Exception as exc:  # noqa: BLE001
                if self.context.ok():
                    self.get_logger().error(f"{endpoint.name} matched: {exc!r}\n"
                                            f"{traceback.format_exc()}")
        return callback

    def _guard_topic(self, endpoint, handler):
        def callback(msg):
            try:
                handler(msg)
            except Exception as exc:  # noqa: BLE001 - a callback must never kill the node
                if not self.context.ok():
                    return      # ROS is shutting down under the callback
                self.get_logger().error(f"{endpoint.name}: message dropped after an error: "
                                        f"{exc!r}\n{traceback.format_exc()}")
        return callback

    def _guard_service(self, endpoint, core):
        handler = getattr(core, endpoint.handler)
        needs_now = endpoint.handler == "handle_plan"

        def callback(request, response):
            try:
                return handler(request, self.now_seconds()) if needs_now else handler(request)
            except Exception as exc:  # noqa: BLE001 - a service must always answer
                if not self.context.ok():
                    return response
                self.get_logger().error(f"{endpoint.name}: request failed: {exc!r}\n"
                                        f"{traceback.format_exc()}")
                if hasattr(response, "success"):
                    response.success = False
                    response.message = f"internal error: {exc!r}"
                return response
        return callback

    def _guard_timer(self, name, handler):
        def callback():
            try:
                handler(self.now_seconds())
            except Exception as exc:  # noqa: BLE001
                if not self.context.ok():
                    return
                self.get_logger().error(f"timer {name}: {exc!r}\n{traceback.format_exc()}")
        return callback


def spin_node(node_class, make_executor, args=None) -> int:
    """Run a node as the Jazzy demos' ``main`` does, and shut down cleanly on any SIGINTs.

    ``rclpy.init`` with rclpy's default signal handling (``SignalHandlerOptions.ALL`` for the
    default context): its SIGINT and SIGTERM handlers shut the context down, which wakes the
    executor. Before that, Python's own SIGINT handler is replaced by one that only records
    the signal: rclpy's handler chains to the handler it found at ``init``, so a SIGINT never
    raises ``KeyboardInterrupt`` in the middle of a callback or of the clean-up, and the spin
    loop (``spin_once`` with a :data:`SPIN_POLL` timeout) ends at the next turn even when
    rclpy's own wake-up is lost: over the wheels' Fast DDS, 2 of 5 four-node runs of ``pndmp
    demo ros`` left the trajectory server spinning, idle, after rclpy's handler had run
    (py-spy: in ``wait_for_ready_callbacks``), and the recorded signal ends it. Ctrl-C on
    ``ros2 launch`` reaches a node twice (the terminal's SIGINT to the process group, then
    launch's), and the second one is then harmless too (``ros2 launch`` and ``ros2 run``
    suppress repeated SIGINTs the same way).

    Builds the node and the executor (``make_executor()``, after ``init``: an executor needs a
    valid context) and spins; then shuts the executor down, destroys the node (the nodes close
    what they hold there: the collector its store) and calls ``rclpy.try_shutdown()``. A
    signal that arrives while the node is being built ends the node cleanly as well.

    Before spinning, ``gc.freeze()`` moves everything built so far (the imported numpy, scipy
    and message modules, the node, the model) out of the collector's generations: a full
    collection, which a plan's thousands of message objects trigger now and then, then scans
    only what was made since, and the plan service's p99 drops from about 8 ms to 1.6 ms of
    Path building (``bench/ros_plan.py``).

    Returns
    -------
    int
        The exit code, 0.
    """
    stop = []

    def on_signal(signum, frame):        # runs in the main thread, between two spin_once
        stop.append(signum)

    signal.signal(signal.SIGINT, on_signal)
    rclpy.init(args=args)
    node = executor = None
    try:
        node = node_class()
        executor = make_executor()
        executor.add_node(node)
        gc.freeze()
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_POLL)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise       # a real error while starting: its traceback is wanted
        # else: the context was shut down (a signal) under the node's set-up
    finally:
        # from here on a SIGINT is ignored (Python would restore the default handler while it
        # exits, and a second Ctrl-C would then kill the process with -2)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return 0
