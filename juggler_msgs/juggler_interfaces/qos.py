"""QoS profiles of the topic contract, defined once.

Lockstep needs every message of the chain delivered (a lost message would stall it), so the
streams are reliable with a history deep enough to absorb a burst while a subscriber is busy.
A hardware driver uses the same profiles: in real time latest-data-wins is done by the
subscribers (they keep only the newest sample), not by dropping in DDS.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SENSOR = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=50,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""Images, camera_info, joint states, measurements, ball states, ground truth."""

COMMAND = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=50,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""Torque commands and joint references."""

CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

EVENTS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""Impact events and diagnostics."""
