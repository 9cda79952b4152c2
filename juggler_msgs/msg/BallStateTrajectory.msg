# The observer's ball states at consecutive control ticks, sent once per camera frame.
#
# states[i] is the estimate at control tick i of the ticks this frame decides (each its own
# header.stamp, strictly increasing, on the control-rate grid). One message per frame instead of
# one per tick: a subscriber is woken once a frame (docs/results.md, issue 11). In real time the
# ticks run from just before the frame's arrival to a horizon ahead, and a newer trajectory
# supersedes an older one's states of the same ticks.
#
# header.stamp: states[0]'s stamp (the first tick covered); header.frame_id: world.

std_msgs/Header header
BallStateArray[] states
