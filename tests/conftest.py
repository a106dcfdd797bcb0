"""Shared fixtures: small worlds that run in milliseconds."""

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from abm.foraging.config import load_config  # noqa: E402


@pytest.fixture
def testbed():
    """The paper's test bed preset."""
    return load_config("testbed")


@pytest.fixture
def small_world_config():
    """A 20 x 20 cell world, 3 robots, 5 minutes: fast enough for loops of runs."""
    return load_config("testbed", {"arena.width_m": 1.6, "arena.height_m": 1.6,
                                   "robots.count": 3, "duration_s": 300.0,
                                   "tags.clusters": [8, 4], "tags.min_separation_m": 0.3,
                                   "tags.nest_clearance_m": 0.2})


@pytest.fixture
def cli_env():
    """Environment for running the CLI in a subprocess from the checkout."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env
