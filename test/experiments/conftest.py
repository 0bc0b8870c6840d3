"""Shared fixtures of the experiment tests: the letters folder (skipped when absent)."""
import pytest

from pndmp_core.datasets import letters_dir


@pytest.fixture(scope="session")
def letters_folder():
    """The 2D letters folder; the test is skipped, with the reason, when it is absent."""
    try:
        return letters_dir()
    except FileNotFoundError as exc:
        pytest.skip(f"2D letters data absent (../shared/data/2Dletters): {exc}")
