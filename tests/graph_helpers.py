"""Helpers of the cross-package integration tests (a module name no other test folder uses)."""

from __future__ import annotations

import time
from typing import Callable

import rclpy


def spin_until(node: rclpy.node.Node, done: Callable[[], bool], timeout: float) -> bool:
    """Spin ``node`` until ``done()`` or ``timeout`` wall seconds; returns ``done()``."""
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    deadline = time.monotonic() + timeout
    try:
        while not done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.remove_node(node)
    return done()
