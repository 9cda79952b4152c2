# Joint torques to apply. header.stamp is the (sim or hardware) time the command is for:
# in lockstep the simulator applies it over the control period that starts there.
# effort in N*m, one per name.

std_msgs/Header header
string[] name
float64[] effort
# Exposure stamp of the newest camera frame behind this command (its reference's
# source_exposure; zero: none). A driver may ignore it; bags use it for latency.
builtin_interfaces/Time source_exposure
