"""Run several Juggler nodes in one process on one executor (``juggler run --composed``).

The same node classes as the one-process-per-node graph: each node module names its class in
``NODE_CLASS`` and accepts rclpy ``Node`` keyword arguments, so composition only changes the
transport (intra-process calls instead of DDS between processes). That is how the cost of
distribution is measured.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import distribution

import rclpy
from rclpy.executors import ExternalShutdownException

from juggler_interfaces.node_main import init, make_executor, spin


def node_class(package: str, executable: str) -> type:
    for ep in distribution(package).entry_points:
        if ep.group == 'console_scripts' and ep.name == executable:
            module = importlib.import_module(ep.value.split(':')[0])
            try:
                return module.NODE_CLASS
            except AttributeError as exc:
                raise LookupError(f'{ep.value}: module defines no NODE_CLASS, so it cannot be '
                                  f'composed') from exc
    raise LookupError(f'package {package!r} has no executable {executable!r}')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--nodes', required=True,
                        help='comma-separated PACKAGE/EXECUTABLE/NAME list')
    parser.add_argument('--params-file', required=True)
    args, _ = parser.parse_known_args(argv)
    stop = init()
    executor = make_executor()       # the one executor choice of every node's own main()
    nodes = []
    try:
        for spec in args.nodes.split(','):
            package, executable, name = spec.split('/')
            cls = node_class(package, executable)
            node = cls(cli_args=['--ros-args', '-r', f'__node:={name}',
                                 '--params-file', args.params_file])
            nodes.append(node)
            executor.add_node(node)
        spin(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
