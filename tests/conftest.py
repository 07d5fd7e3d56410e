"""What several test modules share: a small stratifying fill and the command line in a subprocess."""

import subprocess
import sys

import pytest

#: a fill of a few seconds: 60 cells, 5 frames
SMALL = """
[mixture]
preset = "stratification"
[silo]
length = 30.0
nx = 60
[run]
rise = 6.0
frames = 5
"""


def cli(*args, timeout=300):
    """``fipy-granular ARGS`` in a subprocess (signals and exit statuses as a user sees them)."""
    return subprocess.run([sys.executable, "-m", "fipy_granular", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture
def small(tmp_path):
    """The SMALL config as a file."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


@pytest.fixture
def small_config(small):
    return small
