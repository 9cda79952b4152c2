# Everything the stereo camera processing found in one stereo frame.
# header.stamp is the exposure time of the frame (the images' stamp); header.frame_id the
# frame the positions are expressed in (world). One array is published per frame, empty when
# nothing is seen, so a consumer knows every frame up to this stamp has been processed.

std_msgs/Header header

# True when the frame was lost before processing (camera_info arrived, the image did not).
bool frame_dropped

BallMeasurement[] measurements
