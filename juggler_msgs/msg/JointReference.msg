# Desired joint trajectory sample. header.stamp is the time this reference is for.
# Units: rad, rad/s, rad/s^2 for revolute joints. All arrays have the length of name.

std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] acceleration
# Exposure stamp of the newest camera frame this reference was computed from (zero: none, e.g.
# a waiting pose). Carried on to the torque command: it is how exposure-to-torque latency is
# measured from a bag.
builtin_interfaces/Time source_exposure
