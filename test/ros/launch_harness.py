"""Run ``ros2 launch pndmp ...`` as a user does: its own process group, output read, SIGINT.

Used by the launch tests that need what launch_testing cannot give: a signal to the launch's
whole process group (what Ctrl-C in a terminal sends), and two launches side by side.
"""
import os
import re
import shutil
import signal
import subprocess
import threading
import time

NODES = ("trajectory_server", "demo_collector", "sim_bridge", "bottle_detector")


class Launch:
    """``ros2 launch pndmp <file> <arguments>`` in a new session (its own process group).

    Parameters
    ----------
    launch_file : str
        A launch file of the pndmp package.
    arguments : dict
        Launch arguments, passed as ``name:=value``.
    """

    def __init__(self, launch_file, arguments):
        ros2 = shutil.which("ros2")
        if ros2 is None:
            raise RuntimeError("ros2 must be on PATH (source a ROS 2 Jazzy setup), got none.")
        env = dict(os.environ, PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0")
        self.command = [ros2, "launch", "pndmp", launch_file] + [
            f"{k}:={v}" for k, v in arguments.items()]
        self.proc = subprocess.Popen(self.command, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, env=env,
                                     start_new_session=True)
        self.pgid = os.getpgid(self.proc.pid)
        self.lines = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            with self._lock:
                self.lines.append(line.rstrip("\n"))

    @property
    def output(self):
        """Everything the launch printed so far, one string."""
        with self._lock:
            return "\n".join(self.lines)

    def wait_for(self, pattern, count=1, timeout=120.0):
        """Wait until ``pattern`` (a regex) matched ``count`` lines; False on timeout or exit."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                hits = sum(1 for line in self.lines if regex.search(line))
            if hits >= count:
                return True
            if self.proc.poll() is not None:
                return False
            time.sleep(0.1)
        return False

    def wait_ready(self, timeout=120.0):
        """Wait until each of the four nodes logged ``ready:``."""
        # the logger name is "<namespace>.<node>"
        return all(self.wait_for(rf"[\[.]{node}\]: ready:", timeout=timeout) for node in NODES)

    def interrupt_group(self, times=1, gap=0.1):
        """Send SIGINT to the whole process group ``times`` times, ``gap`` s apart."""
        for k in range(times):
            if k:
                time.sleep(gap)
            os.killpg(self.pgid, signal.SIGINT)

    def interrupt_launch(self):
        """Send SIGINT to the launch process only (launch then signals each node once)."""
        os.kill(self.proc.pid, signal.SIGINT)

    def wait(self, timeout=60.0):
        """Wait for the launch to exit; returns its exit code (kills the group on timeout)."""
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise
        self._reader.join(timeout=5)
        return rc

    def kill(self):
        """SIGKILL the whole process group (clean-up after a failed test)."""
        try:
            os.killpg(self.pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait(timeout=10)

    def node_exits(self):
        """``{node: 'clean' or the exit code text}`` from launch's process-exit lines."""
        out = {}
        for line in self.lines:
            m = re.search(r"\[(\w+)-\d+\]: process has finished cleanly", line)
            if m:
                out[m.group(1)] = "clean"
            m = re.search(r"\[(\w+)-\d+\]: process has died \[pid \d+, exit code (-?\d+)",
                          line)
            if m:
                out[m.group(1)] = f"exit code {m.group(2)}"
        return out
