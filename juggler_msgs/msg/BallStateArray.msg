# States of all balls at one instant. header.stamp is the time the states are for (not the
# time they were computed); header.frame_id the frame (world).

std_msgs/Header header
BallState[] balls
