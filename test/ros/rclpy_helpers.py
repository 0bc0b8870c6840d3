"""What the rclpy tests share: the synthetic reach demonstrations and a plan request.

Imported by the tests beside it (pytest puts this folder on the path); nothing here imports
rclpy at import time, so a test module can still skip cleanly where ROS is missing.
"""
import numpy as np

START = np.array([0.4, -0.2, 0.3])
GOAL = np.array([0.5, 0.2, 0.2])


def reach_demo(k, n=60, duration=2.0, start=START, goal=GOAL):
    """Make the ``k``-th demonstration: a minimum-jerk reach, arc 0.1 m + 4 mm k in z.

    Returns
    -------
    t : ndarray of shape (n,)
        Seconds.
    p : ndarray of shape (n, 3)
        Metres.
    """
    t = np.linspace(0.0, duration, n)
    s = t / duration
    p = start + (goal - start) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    p[:, 2] += 0.1 * np.sin(np.pi * s) + 0.004 * k
    return t, p


def plan_request(start=START, goal=GOAL):
    """Make a ``nav_msgs/GetPlan`` request from ``start`` to ``goal`` (3,), metres."""
    from nav_msgs.srv import GetPlan

    request = GetPlan.Request()
    p, g = request.start.pose.position, request.goal.pose.position
    p.x, p.y, p.z = (float(v) for v in start)
    g.x, g.y, g.z = (float(v) for v in goal)
    return request
