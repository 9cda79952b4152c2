# Desired joint trajectory sample. header.stamp is the time this reference is for.
# Units: rad, rad/s, rad/s^2 for revolute joints. All arrays have the length of name.

std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] acceleration
