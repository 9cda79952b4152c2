# Everything the stereo camera processing found in one stereo frame.
# header.stamp is the exposure time of the frame (the images' stamp; the mean of left_stamp and
# right_stamp when the cameras are free-running); header.frame_id the
# frame the positions are expressed in (world). One array is published per frame, empty when
# nothing is seen, so a consumer knows every frame up to this stamp has been processed.

std_msgs/Header header

# Each camera's own exposure stamp (equal to header.stamp for a synchronized pair).
builtin_interfaces/Time left_stamp
builtin_interfaces/Time right_stamp

# True when the frame was lost before processing (camera_info arrived, the image did not).
bool frame_dropped

BallMeasurement[] measurements
