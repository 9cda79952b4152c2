"""Fixtures of the juggler_bringup tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from bringup_helpers import make_ros_env


@pytest.fixture
def ros_env(tmp_path: Path) -> dict[str, str]:
    """An isolated ROS environment (own domain id, localhost discovery) for one test."""
    return make_ros_env(tmp_path)
