"""CPU per lockstep tick of the simulator and the torque controller, by part (issue 11).

    PYTHONPATH=TREE/juggler_sim:TREE/juggler_control:TREE/juggler_msgs \
        .venv/bin/python scripts/tick_cost.py [TICKS]

In one process, no executor and no reader (so no wake-up and no transport: what is left is each
node's own Python work per tick, with the take's deserialization: each input is handed over as
its CDR bytes, deserialized into a message as rclpy's take does unless the node reads raw
bytes itself), in this thread's CPU clock (``time.thread_time``), medians of
5 rounds of TICKS ticks:

* simulator: the whole command callback (``_on_command``: validate the command, step the world,
  build and publish the tick's messages), and its parts: the command's validation
  (``conversions.efforts_from_msg``), the world's step (``_step_world``), publishing prebuilt
  tick messages (``publish`` of a JointState and a BallStateArray, no reader);
* torque controller: one tick's reference callback (``_on_reference``) plus joint-state callback
  (``_on_state``, which computes and publishes the command), and the torque computation alone.

A tree's ``juggler_*`` packages go first on PYTHONPATH, so two trees compare side by side.
"""

from __future__ import annotations

import os
import statistics
import sys
import time

import numpy as np

ROUNDS = 5
TICK_NS = 2_000_000


def _median_us(fn, n: int) -> float:
    rounds = []
    k = 0
    for _ in range(ROUNDS):
        t0 = time.thread_time()
        for _i in range(n):
            fn(k)
            k += 1
        rounds.append((time.thread_time() - t0) / n * 1e6)
    return statistics.median(rounds)


def sim_costs(n: int) -> dict[str, float]:
    from rclpy.parameter import Parameter
    from rclpy.serialization import deserialize_message, serialize_message

    from juggler_interfaces import conversions as conv
    from juggler_msgs.msg import JointTorqueCommand
    from juggler_sim.sim_node import SimNode
    node = SimNode(parameter_overrides=[Parameter('clock_rate', value=50.0)])  # the scenarios'
    names = node.joint_names
    tau = np.zeros(len(names))
    cmd = conv.torque_command(0, names, tau)
    # what the subscription hands over, the tick's command as its bytes
    cmds = [serialize_message(conv.torque_command(k * TICK_NS, names, tau))
            for k in range(ROUNDS * n + 1)]
    on_bytes = getattr(node, '_on_command_bytes', None) or (
        lambda data: node._on_command(deserialize_message(data, JointTorqueCommand)))

    def tick(k: int) -> None:
        on_bytes(cmds[k])
    out = {'command callback (all)': _median_us(tick, n)}
    out['validate command'] = _median_us(lambda k: conv.efforts_from_msg(cmd, names), n)
    out['step world'] = _median_us(lambda k: node._step_world(tau), n)
    js = conv.joint_state(0, names, tau, tau, tau)
    truth = conv.ball_state_array(0, [conv.Ball(0, np.zeros(3), np.zeros(3))])
    out['publish 2 messages (no reader)'] = _median_us(
        lambda k: (node.joint_pub.publish(js), node.truth_pub.publish(truth)), n)
    node.destroy_node()
    return out


def controller_costs(n: int) -> dict[str, float]:
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    from juggler_control.torque_controller_node import TorqueControllerNode
    from juggler_interfaces import conversions as conv
    from juggler_msgs.msg import JointReference
    node = TorqueControllerNode()
    names = node.joint_names
    q = np.array([-1.3, -1.57, 0.0])
    z = np.zeros(3)
    total = ROUNDS * n + 2
    # a one-point trajectory a tick where the controller takes trajectories (since they came,
    # the law sends one a frame: this is the per-tick cost as it was, a reference a tick)
    one_point = getattr(conv, 'joint_reference_trajectory', lambda points: points[0])
    refs = [serialize_message(one_point([conv.joint_reference((k + 1) * TICK_NS, names, q, z,
                                                              z)]))
            for k in range(total)]
    states = [serialize_message(conv.joint_state((k + 1) * TICK_NS, names, q, z, z))
              for k in range(total)]
    raw = getattr(node, '_on_reference_bytes', None) is not None
    on_ref = node._on_reference_bytes if raw else (
        lambda data: node._on_reference(deserialize_message(data, JointReference)))
    on_state = node._on_state if raw else (
        lambda data: node._on_state(deserialize_message(data, JointState)))

    def tick(k: int) -> None:
        on_ref(refs[k])
        on_state(states[k])
    out = {'reference + state callbacks (all)': _median_us(tick, n)}
    ref = (q, z, z)
    out['torque computation'] = _median_us(lambda k: node._torque(q, z, ref), n)
    node.destroy_node()
    return out


def main() -> int:
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    import rclpy
    rclpy.init()
    for name, costs in (('juggler_sim', sim_costs(n)), ('torque_controller',
                                                        controller_costs(n))):
        print(name + ': ' + ', '.join(f'{k} {v:.1f} us' for k, v in costs.items()), flush=True)
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
