"""juggler_description: the Juggler arms as data and plain numpy, importable without ROS.

Datasheets (config/*.yaml), forward kinematics (buehgler_kinematics, wall_arm_kinematics on
serial_chain), the striking surfaces (striker_surface) and the MJCF robot files (models/*.xml,
robot_models). The simulator, the vision and the control all read the arms from here.
"""
