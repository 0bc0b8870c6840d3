"""DDS on loopback: the environment under which pndmp starts ROS itself.

Tests, ``pndmp demo ros`` and ``bench/ros_plan.py`` start nodes of their own. None of their
DDS traffic may leave this machine, and two runs side by side (two pytest-xdist workers) must
not see each other's nodes. :func:`loopback_environment` returns the variables that do both:

- ``FASTRTPS_DEFAULT_PROFILES_FILE``: ``config/fastdds_loopback.xml``, one UDPv4 transport on
  127.0.0.1 in place of Fast DDS's builtin ones, unicast discovery on 127.0.0.1;
- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (what every Jazzy RMW honours: Cyclone DDS as well);
- ``ROS_DOMAIN_ID``: the run's own domain;
- ``ROS_LOCALHOST_ONLY`` removed (deprecated in Jazzy, and it would override the range).

A user's own ``ros2 launch`` is left alone: nothing here runs unless the project starts ROS.
This module does not import rclpy, so it can set the variables before rclpy is loaded.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["PROFILE_NAME", "domain_for_worker", "loopback_environment", "profile_path",
           "use_loopback"]

PROFILE_NAME = "fastdds_loopback.xml"
# Domains of the project's own runs: pytest worker k gets TEST_DOMAIN_BASE + k. Valid Linux
# domain ids are 0-101 (their ports stay below the ephemeral range); 0 is everybody's default.
TEST_DOMAIN_BASE = 60
DEMO_DOMAIN = 59


def profile_path() -> str:
    """Return the path of ``fastdds_loopback.xml`` (source tree, pip prefix or ament share).

    Raises
    ------
    FileNotFoundError
        When no installed copy is found; the message lists where it looked.
    """
    candidates = [Path(__file__).resolve().parent.parent / "config" / PROFILE_NAME,
                  Path(sys.prefix) / "share" / "pndmp" / "config" / PROFILE_NAME]
    try:    # a colcon install: share/pndmp from the ament index
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("pndmp")) / "config" / PROFILE_NAME)
    except Exception:  # noqa: BLE001 - ament_index_python absent, or pndmp not in the index
        pass
    for path in candidates:
        if path.is_file():
            return str(path)
    raise FileNotFoundError(
        f"the loopback DDS profile {PROFILE_NAME} was not found; looked in "
        + ", ".join(str(p) for p in candidates))


def domain_for_worker(worker: str | None = None, base: int = TEST_DOMAIN_BASE) -> int:
    """Return the ROS domain of a pytest-xdist worker (``"gw3"`` -> ``base + 3``).

    Parameters
    ----------
    worker : str, optional
        The worker id, default ``$PYTEST_XDIST_WORKER``; ``None`` or ``"master"`` (no xdist)
        give ``base``.
    base : int
        The first domain, default :data:`TEST_DOMAIN_BASE` (or ``$PNDMP_TEST_DOMAIN_BASE``).
    """
    worker = os.environ.get("PYTEST_XDIST_WORKER") if worker is None else worker
    base = int(os.environ.get("PNDMP_TEST_DOMAIN_BASE", base))
    index = int(worker[2:]) if worker and worker.startswith("gw") else 0
    domain = base + index
    if not 0 <= domain <= 101:
        raise ValueError(f"ROS_DOMAIN_ID must be in 0..101 on Linux, got {domain} "
                         f"(base {base}, worker {worker!r}).")
    return domain


def loopback_environment(domain_id: int, base: dict | None = None) -> dict:
    """Return a copy of ``base`` (default ``os.environ``) with DDS confined to loopback.

    Parameters
    ----------
    domain_id : int
        ``ROS_DOMAIN_ID`` of the run, 0..101.
    base : dict, optional
        The environment to start from.

    Returns
    -------
    dict
        The environment for a ROS process (or for this one: :func:`use_loopback`).
    """
    if not 0 <= int(domain_id) <= 101:
        raise ValueError(f"domain_id must be in 0..101 on Linux, got {domain_id}.")
    env = dict(os.environ if base is None else base)
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.update(FASTRTPS_DEFAULT_PROFILES_FILE=profile_path(),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(int(domain_id)))
    env.pop("ROS_STATIC_PEERS", None)
    return env


def use_loopback(domain_id: int) -> dict:
    """Confine this process's DDS to loopback (call before ``rclpy.init``); return the changes.

    Child processes started afterwards inherit the same settings.
    """
    env = loopback_environment(domain_id)
    changed = {k: env[k] for k in ("FASTRTPS_DEFAULT_PROFILES_FILE",
                                   "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")}
    os.environ.update(changed)
    for key in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS"):
        os.environ.pop(key, None)
    return changed
