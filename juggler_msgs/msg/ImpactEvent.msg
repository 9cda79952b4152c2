# A ball touched something. Simulator ground truth (published under /sim).
# header.stamp is the time of first contact, frame_id the world frame.

std_msgs/Header header

int32 ball_id

# What the ball hit: "paddle", "racket", "wall", "floor", "arm", "ball".
string body

# Contact point (m), ball velocity just before and just after (m/s), and the velocity of the
# struck body's contact point (m/s), all in the world frame.
geometry_msgs/Point position
geometry_msgs/Vector3 ball_velocity_before
geometry_msgs/Vector3 ball_velocity_after
geometry_msgs/Vector3 body_velocity

# Unit contact normal pointing from the body toward the ball.
geometry_msgs/Vector3 normal
