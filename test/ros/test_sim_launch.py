"""launch_testing: the sim launch file, end to end through ROS.

Launch ``sim.launch.py`` (all four nodes) in a fresh data folder; call ``plan`` (an empty
Path before any model); publish three demonstrations and label them; ``retrain`` and see a
model on ``model``; send the plan to ``execute`` and get its rollout marked negative (by the
sim bridge's ``auto_mark_collisions`` when it collides, else by publishing ``mark_negative``);
``retrain`` again and see a new model and a changed plan; see ``bottle_pose`` from the
camera. Skipped where rclpy or launch_testing cannot be imported.
"""
import json
import os
import tempfile
import time
import unittest

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")
launch_testing = pytest.importorskip("launch_testing",
                                     reason="launch_testing (ROS 2 Jazzy) is not installed")

import launch  # noqa: E402
import launch_testing.actions  # noqa: E402
from ament_index_python.packages import get_package_share_directory  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from std_msgs.msg import Bool, Empty, String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from pndmp_ros.store import DemoStore  # noqa: E402
from pndmp_ros import conversions as cv  # noqa: E402
from pndmp_ros import qos  # noqa: E402
from pndmp_ros._node import rclpy_factory  # noqa: E402
from rclpy_helpers import plan_request  # noqa: E402

NS = "pndmp_test"
# demonstrations from above the box down into its centre cell: the open fingers (14 cm) are
# wider than a cell (12 cm), so the plan collides with the grid box or the bottle
START = np.array([0.35, 0.0, 0.40])
GOAL = np.array([0.55, 0.0, 0.07])


def _demo(k, n=60, duration=2.0):
    """Demonstrations that differ (height of the arc, side): PNEM needs spread to move."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    u = 10 * s**3 - 15 * s**4 + 6 * s**5
    p = START + (GOAL - START) * u[:, None]
    p[:, 2] += (0.08 + 0.02 * k) * np.sin(np.pi * u)
    p[:, 1] += (0.06 + 0.01 * k) * (-1) ** k * np.sin(np.pi * u)
    return t, p


@pytest.mark.launch_test
def generate_test_description():
    data_dir = tempfile.mkdtemp(prefix="pndmp_launch_test_")
    sim = launch.actions.IncludeLaunchDescription(
        PythonLaunchDescriptionSource(os.path.join(
            get_package_share_directory("pndmp"), "launch", "sim.launch.py")),
        launch_arguments={"namespace": NS, "data_dir": data_dir,
                          "camera_rate": "2.0"}.items())
    return launch.LaunchDescription([sim, launch_testing.actions.ReadyToTest()]), {
        "data_dir": data_dir}


class TestSimLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rclpy.init()
        cls.node = rclpy.create_node("pndmp_launch_test", namespace=NS)

    @classmethod
    def tearDownClass(cls):
        cls.node.destroy_node()
        rclpy.shutdown()

    def _wait(self, predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                self.fail(f"timed out after {timeout} s waiting for {what}")
            rclpy.spin_once(self.node, timeout_sec=0.05)

    def _call(self, client, request, timeout=60.0):
        self.assertTrue(client.wait_for_service(timeout_sec=timeout), client.srv_name)
        future = client.call_async(request)
        self._wait(future.done, timeout, f"an answer of {client.srv_name}")
        return future.result()

    def _plan(self, client):
        return self._call(client, plan_request(START, GOAL)).plan

    def test_plan_label_retrain_mark_negative_retrain(self, data_dir):
        node, f = self.node, rclpy_factory()
        plan = node.create_client(GetPlan, "plan")
        label = node.create_client(SetBool, "label_demonstration")
        retrain = node.create_client(Trigger, "retrain")
        models, collided, poses = [], [], []
        node.create_subscription(String, "model", models.append, qos.MODEL_QOS)
        node.create_subscription(Bool, "rollout_collided", collided.append, qos.PATH_QOS)
        node.create_subscription(PoseStamped, "bottle_pose", poses.append, qos.PATH_QOS)
        demos = node.create_publisher(Path, "demonstrations", qos.PATH_QOS)
        execute = node.create_publisher(Path, "execute", qos.PATH_QOS)
        mark = node.create_publisher(Empty, "mark_negative", qos.EVENT_QOS)

        # before any model: an empty Path
        self.assertEqual(len(self._plan(plan).poses), 0)

        # three demonstrations, each labelled positive once it is stored
        self._wait(lambda: demos.get_subscription_count() >= 1, 60, "the collector")
        for k in range(3):
            t, p = _demo(k)
            demos.publish(cv.arrays_to_path(f, t, p, frame_id="world", stamp=10.0 + k))
            answer = [None]

            def labelled():
                answer[0] = self._call(label, SetBool.Request(data=True))
                return answer[0].success

            self._wait(labelled, 20, "the demonstration to be stored")
        answer = self._call(retrain, Trigger.Request(), timeout=180)
        self.assertTrue(answer.success, answer.message)
        self._wait(lambda: len(models) >= 1, 30, "a model on the model topic")
        self.assertEqual(json.loads(models[-1].data)["format"], "pndmp-model")
        self._wait(lambda: len(self._plan(plan).poses) > 0, 30, "a plan from the model")
        first = cv.path_to_arrays(self._plan(plan))

        # execute it in the sim bridge; the rollout is marked negative
        self._wait(lambda: execute.get_subscription_count() >= 2, 60, "bridge and collector")
        execute.publish(cv.arrays_to_path(f, first.stamps - first.stamps[0], first.positions,
                                          frame_id="world", stamp=first.stamp))
        self._wait(lambda: len(collided) >= 1, 60, "the rollout")
        if not collided[-1].data:
            mark.publish(Empty())

        def marked():
            with DemoStore.open_dir(data_dir) as store:
                return [d for d in store.list(source="rollout") if d.label == "negative"]

        self._wait(lambda: bool(marked()), 30, "the rollout to be marked negative")

        answer = self._call(retrain, Trigger.Request(), timeout=180)
        self.assertTrue(answer.success, answer.message)
        self.assertIn("+1 negatives", answer.message)
        self._wait(lambda: len(models) >= 2, 30, "a second model")
        second = [None]

        def changed():
            second[0] = cv.path_to_arrays(self._plan(plan))
            n = min(len(second[0].positions), len(first.positions))
            return n > 0 and (len(second[0].positions) != len(first.positions)
                              or np.abs(second[0].positions[:n]
                                        - first.positions[:n]).max() > 1e-4)

        self._wait(changed, 30, "a changed plan")

        # the camera -> detector path gives the bottle pose
        self._wait(lambda: len(poses) >= 1, 60, "bottle_pose")
        self.assertEqual(poses[-1].header.frame_id, "world")
        self.assertTrue(0.3 < poses[-1].pose.position.x < 0.8)


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_exit_codes(self, proc_info):
        # SIGINT from launch at the end of the test: every node ends cleanly, with 0
        launch_testing.asserts.assertExitCodes(proc_info, allowable_exit_codes=[0])

    def test_no_traceback(self, proc_output):
        for output in proc_output:
            self.assertNotIn("Traceback", output.text.decode(errors="replace"))
