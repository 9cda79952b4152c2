"""ROS-side helpers shared by every Juggler node: the topic contract in code.

Topic names, QoS profiles, stamp conversions, message <-> numpy conversions, the lockstep
gate and diagnostics counters live here once, so the node shells stay thin.
"""
