"""Under ``CI=true`` a test that skips because rclpy is missing fails (test/conftest.py).

The suite's own conftest runs in a pytester sub-session beside two fake test modules: one
skips at import for want of rclpy, one skips inside a test; a skip for any other reason stays
a skip. Without ``CI`` both are plain skips, as on a developer's machine without ROS.
"""
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

CONFTEST = (Path(__file__).parent / "conftest.py").read_text()
REASON = "rclpy (ROS 2 Jazzy) is not installed"


@pytest.fixture
def fake_suite(pytester):
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(
        test_module_skip=f"""
import pytest
pytest.importorskip("pndmp_no_such_module", reason="{REASON}")

def test_never_runs():
    pass
""",
        test_inner_skip=f"""
import pytest

def test_needs_rclpy():
    pytest.importorskip("pndmp_no_such_module", reason="{REASON}")

def test_other_skip():
    pytest.skip("launch_ros is not installed")
""")
    return pytester


def test_ci_turns_a_missing_rclpy_skip_into_a_failure(fake_suite, monkeypatch):
    monkeypatch.setenv("CI", "true")
    result = fake_suite.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1, skipped=1, errors=1)
    result.stdout.fnmatch_lines(["*CI=true: rclpy must be importable here*"])


def test_without_ci_a_missing_rclpy_is_a_skip(fake_suite, monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    result = fake_suite.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(skipped=3)
