"""The one ``main()`` every node's console entry point uses."""

from __future__ import annotations

from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from juggler_interfaces.dds_profile import ensure_fastdds_profile


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """Init rclpy, build the node, spin until Ctrl-C/SIGTERM/shutdown, clean up.

    Every node gets the large-data Fast DDS profile (unless the user set one), so a node started
    alone with ``ros2 run`` or ``juggler node`` can exchange stereo images without loss.
    """
    ensure_fastdds_profile()
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A callback that was publishing when SIGTERM shut the context down fails with "context
        # is invalid": that is the shutdown, not an error. Anything else is re-raised.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
