"""QoS profiles of the topic contract, defined once.

Lockstep needs every message of the chain delivered (a lost message would stall it), so the
streams are reliable with a history deep enough to absorb a burst while a subscriber is busy.
A hardware driver uses the same profiles: in real time latest-data-wins is done by the
subscribers (they keep only the newest sample), not by dropping in DDS.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SENSOR = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""Joint states, camera_info, measurements, ball states, ground truth: small messages, so 2 s at
500 Hz of history costs little and lets a reader that falls behind under CPU load catch up
instead of losing samples (keep-last overwrites what a slow reader has not acknowledged)."""

RECENT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=8,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""A reader that needs only the last few samples of a stream (the stereo processor's window
priors, read once a frame from the observer's ~2-4 ball-state trajectories a frame): older ones
are replaced in the reader's own history, so they cost no take and no deserialization.
Compatible with writers of the profiles above (reader-side depth)."""

IMAGE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=60,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""Camera images: 1 s of history at 60 Hz (300 KB a frame, so not the small-message depth)."""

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
