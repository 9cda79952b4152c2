"""CPU per message of the 500 Hz loop's types: build, publish, take (issue 11).

    .venv/bin/python scripts/message_cost.py [N]

For each type the torque loop and the observer -> law -> controller chain send (JointState with
3 joints, BallStateArray with 1 ball, JointReference, JointTorqueCommand, the DiagnosticArray a
node publishes at 1 Hz), in this thread's CPU clock (``time.thread_time``, so a shared
machine's waits for a core are not counted), medians of 5 rounds of N messages:

* ``build``: the message as the nodes build it (juggler_interfaces.conversions);
* ``fill``: the same content written into one preallocated message
  (juggler_interfaces.reused_messages, what the nodes now pay per tick);
* ``deserialize``: the message built from its CDR bytes (rclpy's take does this);
* ``view``: the same bytes read by juggler_interfaces.cdr_views (what a raw reader pays);
* ``publish, no reader``: rclpy's ``publish`` with nothing matched (serialization to CDR and
  the writer's own work);
* ``publish, 1 reader``: with a reader in another process matched (Fast DDS's shared-memory
  transport; the writer's thread);
* ``take``: the reader's ``take_message`` of a queued message in the other process
  (deserialization into a Python message; no wake-up, as juggler_interfaces.pending reads);
* ``wake + take``: the reader's process CPU per message when an EventsExecutor callback takes
  each one, one every 2 ms (the wake-up a lockstep node pays per message); ``raw``: the same
  with a ``raw=True`` subscription (the CDR bytes, no Python message built).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

N_DEFAULT = 2000
ROUNDS = 5
NAMES = ['joint1', 'joint2', 'joint3']


def _types():
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    from juggler_msgs.msg import BallStateArray, JointReference, JointTorqueCommand
    return {'JointState': JointState, 'BallStateArray': BallStateArray,
            'JointReference': JointReference, 'JointTorqueCommand': JointTorqueCommand,
            'DiagnosticArray': DiagnosticArray}


def _builders():
    """name -> (build(i), fill(i) or None, view(bytes) or None)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from juggler_interfaces import cdr_views
    from juggler_interfaces import conversions as conv
    from juggler_interfaces import reused_messages as reused
    q = np.array([0.1, -1.2, 0.3])
    p, v = np.array([0.0, 0.45, 0.6]), np.array([0.1, 0.0, -1.0])
    js, bsa = reused.JointStateOut(NAMES), reused.BallStateArrayOut()
    ref, cmd = reused.JointReferenceOut(NAMES), reused.TorqueCommandOut(NAMES, '/tc')
    ball = [conv.Ball(0, p, v)]

    def diag_build(i):
        msg = DiagnosticArray()
        msg.status.append(DiagnosticStatus(name='/node', message='ok', values=[
            KeyValue(key=f'key/{k}', value=str(i + k)) for k in range(20)]))
        return msg

    return {
        'JointState': (lambda i: conv.joint_state(i * 2_000_000, NAMES, q, q, q),
                       lambda i: js.fill(i * 2_000_000, q, q, q), cdr_views.JointStateView),
        'BallStateArray': (lambda i: conv.ball_state_array(i * 2_000_000, ball),
                           lambda i: bsa.fill(i * 2_000_000, ball), cdr_views.BallStateArrayView),
        'JointReference': (lambda i: conv.joint_reference(i * 2_000_000, NAMES, q, q, q, i),
                           lambda i: ref.fill(i * 2_000_000, q, q, q, i),
                           cdr_views.JointReferenceView),
        'JointTorqueCommand': (lambda i: conv.torque_command(i * 2_000_000, NAMES, q, i),
                               lambda i: cmd.fill(i * 2_000_000, q, i),
                               cdr_views.JointTorqueCommandView),
        'DiagnosticArray': (diag_build, None, None),
    }


def _per_message_us(fn, n: int) -> float:
    rounds = []
    for _ in range(ROUNDS):
        t0 = time.thread_time()
        for i in range(n):
            fn(i)
        rounds.append((time.thread_time() - t0) / n * 1e6)
    return statistics.median(rounds)


def reader(type_name: str, mode: str, n: int) -> None:
    """The other process: a reader of ``type_name`` on topic ``cost``; prints JSON results."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    from juggler_interfaces import qos
    rclpy.init()
    node = rclpy.create_node('cost_reader')
    msg_type = _types()[type_name]
    got = []
    t = {}

    def on_msg(_m):
        if not got:
            t['cpu0'] = time.process_time()
        got.append(1)
        if len(got) == n:
            t['cpu1'] = time.process_time()
    sub = node.create_subscription(msg_type, 'cost', on_msg if mode in ('wake', 'wake-raw')
                                   else (lambda _m: None), qos.SENSOR, raw=mode == 'wake-raw')
    print('READY', flush=True)
    if mode in ('wake', 'wake-raw'):
        ex = EventsExecutor()
        ex.add_node(node)
        while 'cpu1' not in t:
            ex.spin_once(timeout_sec=0.5)
        # per message after the first (the first message's callback started the clock)
        print(json.dumps({'us': (t['cpu1'] - t['cpu0']) / (n - 1) * 1e6}), flush=True)
    else:
        sys.stdin.readline()          # the writer has published n messages
        rounds = []
        for _ in range(ROUNDS):
            sys.stdin.readline()
            t0 = time.thread_time()
            k = 0
            with sub.handle:
                while sub.handle.take_message(msg_type, False) is not None:
                    k += 1
            rounds.append((time.thread_time() - t0) / max(k, 1) * 1e6)
            print('TOOK', k, flush=True)
        print(json.dumps({'us': statistics.median(rounds)}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def writer(n: int) -> dict[str, dict[str, float]]:
    import rclpy

    from juggler_interfaces import qos
    rclpy.init()
    node = rclpy.create_node('cost_writer')
    out: dict[str, dict[str, float]] = {}
    from rclpy.serialization import deserialize_message, serialize_message
    for name, (build, fill, view) in _builders().items():
        row = {'build': _per_message_us(build, n)}
        if fill is not None:
            row['fill'] = _per_message_us(fill, n)
        msg = build(1)
        data = serialize_message(msg)
        row['deserialize'] = _per_message_us(
            lambda i: deserialize_message(data, _types()[name]), n)
        if view is not None:
            row['view'] = _per_message_us(lambda i: view(data), n)
        pub = node.create_publisher(_types()[name], 'cost', qos.SENSOR)
        row['publish, no reader'] = _per_message_us(lambda i: pub.publish(msg), n)
        # queued takes: the reader holds up to SENSOR's depth
        batch = min(n, qos.SENSOR.depth)
        proc = subprocess.Popen([sys.executable, __file__, 'reader', name, 'take', str(batch)],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == 'READY'
        while pub.get_subscription_count() < 1:
            time.sleep(0.05)
        time.sleep(1.0)
        proc.stdin.write('go\n')
        rounds = []
        for _ in range(ROUNDS):
            t0 = time.thread_time()
            for _i in range(batch):
                pub.publish(msg)
            rounds.append((time.thread_time() - t0) / batch * 1e6)
            time.sleep(0.5)
            proc.stdin.write('take\n')
            proc.stdin.flush()
            proc.stdout.readline()
        row['publish, 1 reader'] = statistics.median(rounds)
        row['take'] = json.loads(proc.stdout.readline())['us']
        proc.wait()
        # one message every 2 ms, each waking the reader (raw: the CDR bytes, no message)
        wake_n = 1000
        for mode in ('wake', 'wake-raw'):
            proc = subprocess.Popen([sys.executable, __file__, 'reader', name, mode,
                                     str(wake_n)], stdout=subprocess.PIPE, text=True)
            assert proc.stdout.readline().strip() == 'READY'
            while pub.get_subscription_count() < 1:
                time.sleep(0.05)
            time.sleep(1.0)
            for _i in range(wake_n):
                pub.publish(msg)
                time.sleep(0.002)
            row['wake + take' + (' raw' if mode == 'wake-raw' else '')] = json.loads(
                proc.stdout.readline())['us']
            proc.wait()
        node.destroy_publisher(pub)
        out[name] = row
        print(name, ', '.join(f'{k} {v:.1f} us' for k, v in row.items()), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return out


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == 'reader':
        reader(sys.argv[2], sys.argv[3], int(sys.argv[4]))
        return 0
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    n = int(sys.argv[1]) if len(sys.argv) > 1 else N_DEFAULT
    writer(n)
    return 0


if __name__ == '__main__':
    sys.exit(main())
