"""One commander at the hardware boundary: torque commands are taken from one source only.

Core module (no ROS import). A distributed robot's amplifier must not sum or alternate the
torques of two programs: a second process that starts publishing on ``/joint_torque_cmd`` (a
forgotten test script, a second controller, a hostile node) would otherwise drive the arm, and
in lockstep the first command stamped ``t_k`` to arrive would advance the simulator.

How the commander is identified. rclpy 7.1 (Jazzy) hands a subscription callback no publisher
GID with the message (its message info holds timestamps and sequence numbers only), so a
message cannot be tied to the DDS writer that sent it. Two checks instead:

* **Per message, the commander id.** Every command carries the fully qualified name of the node
  that computed it in ``header.frame_id`` (a joint-space command has no spatial frame; the
  torque controller sets it). The id claimed first (or the one named by
  the ``commander`` parameter) is the commander; a command with any other id is refused,
  counted per id, and never applied.
* **Per endpoint, the graph.** Every publisher of the topic is listed with its node name and
  endpoint GID (``get_publishers_info_by_topic``); one whose node is not the commander is
  reported as a second commander, even if it copies the commander's id.

Neither authenticates: a program on the DDS domain can still claim the commander's name.
Authentication is what SROS2 adds on a full ROS install (README "Safety").
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Iterable

__all__ = ['CommanderGate', 'Endpoint', 'report_intruders']


@dataclass(frozen=True)
class Endpoint:
    """A publisher of the command topic as the graph shows it."""

    node: str          # fully qualified node name, e.g. /torque_controller
    gid: str           # endpoint GID, hex


@dataclass
class CommanderGate:
    """Admits the commands of one commander id; counts the others by id."""

    commander: str | None = None          # None: the first id seen claims the arm
    refused: Counter[str] = field(default_factory=Counter)

    def admit(self, commander_id: str) -> bool:
        if self.commander is None:
            self.commander = commander_id
        if commander_id == self.commander:
            return True
        self.refused[commander_id] += 1
        return False

    def intruders(self, endpoints: Iterable[Endpoint]) -> list[Endpoint]:
        """The publishers whose node is not the commander's.

        Only once a commander that names a node (``/...``) has claimed the arm: before, or for
        an anonymous commander (a test's bare publisher), the graph cannot say which is whose.
        Two writers in the commander's own node are one program; two nodes are not.
        """
        if not self.commander or not self.commander.startswith('/'):
            return []
        return sorted((e for e in set(endpoints) if e.node != self.commander),
                      key=lambda e: (e.node, e.gid))


def report_intruders(node, gate: CommanderGate, counts: dict, topic: str) -> list[Endpoint]:
    """List ``topic``'s publishers on ``node``'s graph, count and log those not ``gate``'s
    commander (``counts['second_commander_publishers']``); every node at the hardware boundary
    (juggler_sim's drivers, the ros2_control bridge) calls it on a timer."""
    endpoints = [Endpoint(f"{i.node_namespace.rstrip('/')}/{i.node_name}",
                          bytes(i.endpoint_gid).hex())
                 for i in node.get_publishers_info_by_topic(topic)]
    intruders = gate.intruders(endpoints)
    counts['second_commander_publishers'] = len(intruders)
    if intruders:
        node.get_logger().warn(
            f'{topic}: publishers other than the commander {gate.commander}: '
            + ', '.join(f'{e.node} (gid {e.gid})' for e in intruders),
            throttle_duration_sec=10.0)
    return intruders
