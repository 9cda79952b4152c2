# The joint reference at consecutive control ticks, sent once per camera frame.
#
# points[i] is the reference for control tick i (each its own header.stamp, strictly increasing,
# and its own source_exposure). A controller samples the points at its ticks, as a
# ros2_control trajectory controller samples a trajectory_msgs/JointTrajectory; in real time a
# newer trajectory's point of the same tick supersedes an older one's.
#
# header.stamp: points[0]'s stamp (the first tick covered).

std_msgs/Header header
JointReference[] points
