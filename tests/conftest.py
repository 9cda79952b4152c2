"""Fixtures of the cross-package integration tests: real node processes on an isolated domain."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Callable, Iterator

import pytest
import rclpy

from juggler_bringup.launcher import die_with_parent, free_domain_id, isolated_ros_env, node_command
from juggler_bringup.scenario import NodeSpec


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """A fresh ROS_DOMAIN_ID (localhost only) for this test, in os.environ and for children."""
    env = isolated_ros_env(free_domain_id())
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE'):
        monkeypatch.setenv(key, env[key])
    return env


@pytest.fixture
def start_node(ros_domain: dict[str, str], tmp_path: Path
               ) -> Iterator[Callable[..., subprocess.Popen]]:
    """``start_node(package, executable, name, params_yaml_dict)`` -> running process."""
    procs: list[subprocess.Popen] = []

    def start(package: str, executable: str, name: str | None = None,
              params: dict | None = None) -> subprocess.Popen:
        import yaml
        name = name or executable
        params_file = tmp_path / f'{name}.params.yaml'
        params_file.write_text(yaml.safe_dump({name: {'ros__parameters': params or {}}}))
        log = open(tmp_path / f'{name}.log', 'wb')
        proc = subprocess.Popen(node_command(NodeSpec(package, executable, name), params_file),
                                env=ros_domain, stdout=log, stderr=subprocess.STDOUT,
                                preexec_fn=die_with_parent)
        proc.log_path = tmp_path / f'{name}.log'  # type: ignore[attr-defined]
        procs.append(proc)
        return proc

    yield start
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


@pytest.fixture
def rclpy_node(ros_domain: dict[str, str]) -> Iterator[rclpy.node.Node]:
    """An rclpy node in this test's domain (own context)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'test_client_{os.getpid()}', context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)
