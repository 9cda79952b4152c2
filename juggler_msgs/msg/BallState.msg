# Estimated (or, under /sim, true) state of one ball.

# Stable ball/track id.
int32 id

# Position (m) and velocity (m/s) in the enclosing array's frame_id.
geometry_msgs/Point position
geometry_msgs/Vector3 velocity

# Row-major 6x6 covariance of [position; velocity] (m^2, m^2/s, m^2/s^2); all zero for truth.
float64[36] covariance

# Tracking status.
uint8 STATUS_TRACKING = 0
uint8 STATUS_COASTING = 1
uint8 STATUS_LOST = 2
uint8 status

# Exposure stamp of the last measurement that updated this state (zero for truth).
builtin_interfaces/Time last_measurement
