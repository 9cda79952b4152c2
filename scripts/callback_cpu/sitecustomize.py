"""Thread CPU per publish and per subscription callback, by topic, in every node of a run.

    JUGGLER_CALLBACK_CPU_DIR=DIR PYTHONPATH=scripts/callback_cpu juggler run one_ball --duration 10

Each process that imports rclpy with this directory on PYTHONPATH (the graph's nodes inherit
it) wraps ``Publisher.publish`` and every callback given to ``Node.create_subscription`` with
``time.thread_time`` and writes ``DIR/NODE-PID.txt`` at exit: its main thread's and its
process's CPU seconds, then per topic the count, total and mean of each. What a main thread
spends outside the callbacks is the executor's: waiting for, taking and dispatching messages
(docs/results.md, issue 11). A measurement aid, not part of any node.
"""

import atexit
import collections
import os
import sys
import time

_DIR = os.environ.get('JUGGLER_CALLBACK_CPU_DIR', '')


def _install() -> None:
    import rclpy.node
    import rclpy.publisher
    acc: dict[str, list] = collections.defaultdict(lambda: [0, 0.0])
    publish = rclpy.publisher.Publisher.publish

    def timed_publish(self, msg):
        t0 = time.thread_time()
        try:
            return publish(self, msg)
        finally:
            a = acc['pub ' + self.topic_name]
            a[0] += 1
            a[1] += time.thread_time() - t0
    rclpy.publisher.Publisher.publish = timed_publish
    create_subscription = rclpy.node.Node.create_subscription

    def timed_create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        key = 'cb ' + topic

        def timed(*a):
            t0 = time.thread_time()
            try:
                return callback(*a)
            finally:
                x = acc[key]
                x[0] += 1
                x[1] += time.thread_time() - t0
        return create_subscription(self, msg_type, topic, timed, *args, **kwargs)
    rclpy.node.Node.create_subscription = timed_create_subscription

    def dump() -> None:
        name = next((a.split(':=')[1] for a in sys.argv if a.startswith('__node:=')),
                    os.path.basename(sys.argv[0]))
        os.makedirs(_DIR, exist_ok=True)
        with open(os.path.join(_DIR, f'{name}-{os.getpid()}.txt'), 'w') as f:
            f.write(f'main thread CPU {time.thread_time():.4f} s, process CPU '
                    f'{time.process_time():.4f} s\n')
            for k, (n, t) in sorted(acc.items(), key=lambda kv: -kv[1][1]):
                f.write(f'{k} n={n} total={t:.4f}s per={t / max(n, 1) * 1e6:.1f}us\n')
    atexit.register(dump)


if _DIR:
    _install()
