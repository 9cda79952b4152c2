"""A test-only node that dies on purpose (test_run_crash.py installs it into a temporary ament
prefix as ``juggler_test_nodes/crasher``; no production node carries a test hook).

Parameters: ``crash_at`` (sim seconds on /clock; the node raises in its callback once the clock
gets there), ``crash_after`` (wall seconds: it raises then whatever the clock says, so a graph
that never starts still ends the test), ``helper`` (start a ``sleep`` child first, as a node with
a helper process would, to prove the launcher leaves no grandchild behind either; its pid goes
to ``helper_pid_file``).
"""

from __future__ import annotations

import subprocess
import sys
import time

import rclpy
from rclpy.clock import Clock as WallClock
from rclpy.node import Node
from rosgraph_msgs.msg import Clock


class CrashingNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('crasher', **kwargs)
        self.crash_at = float(self.declare_parameter('crash_at', 0.3).value)
        crash_after = float(self.declare_parameter('crash_after', 15.0).value)
        pid_file = str(self.declare_parameter('helper_pid_file', '').value)
        if self.declare_parameter('helper', True).value:
            helper = subprocess.Popen(['sleep', '300'])
            if pid_file:
                with open(pid_file, 'w') as f:
                    f.write(str(helper.pid))
        self.create_subscription(Clock, '/clock', self._on_clock, 10)
        self._deadline = time.monotonic() + crash_after
        self.create_timer(0.1, self._on_timer, clock=WallClock())

    def _on_clock(self, msg: Clock) -> None:
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        if t >= self.crash_at:
            raise RuntimeError(f'crashing on purpose at sim time {t:.3f} s')

    def _on_timer(self) -> None:
        if time.monotonic() > self._deadline:
            raise RuntimeError('crashing on purpose: no /clock reached crash_at in time')


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=sys.argv if args is None else args)
    node = CrashingNode()
    rclpy.spin(node)  # the exception of a callback comes out here: the process dies


if __name__ == '__main__':
    main()
