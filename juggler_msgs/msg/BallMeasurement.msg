# One ball seen by the stereo pair in one frame, triangulated to a 3D point.
# The enclosing BallMeasurementArray carries the exposure stamp and the frame.

# Track id the camera processing gave this blob (-1: not yet associated).
int32 id

# Triangulated ball centre in the array's frame_id (world), metres.
geometry_msgs/Point position

# Row-major 3x3 covariance of position, m^2 (from the pixel noise propagated through
# the triangulation).
float64[9] position_covariance

# Blob centroids (first-order moments) in each rectified image, pixels (u right, v down).
float64 left_u
float64 left_v
float64 right_u
float64 right_v

# Blob areas, pixels, in each image.
float64 left_area
float64 right_area

# d(position)/d(ball velocity), row-major 3x3, seconds. The two cameras may expose at different
# times (free-running cameras, left_stamp != right_stamp of the array): then the triangulated
# point is, to first order, x(stamp) + velocity_sensitivity * v(stamp), and the observer removes
# that with its own velocity estimate. All zero for a synchronized pair.
float64[9] velocity_sensitivity
