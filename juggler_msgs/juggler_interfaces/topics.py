"""Default topic and service names of the Juggler graph (docs/architecture.md, DESIGN.md).

Names may be remapped with ``--ros-args -r``; these defaults are what bags, tests and outside
tools rely on. Relative names, so a node namespace prefixes them.
"""

CLOCK = '/clock'
JOINT_STATES = 'joint_states'
JOINT_TORQUE_CMD = 'joint_torque_cmd'
JOINT_REFERENCE = 'joint_reference'

# Camera namespaces, as stereo_image_proc's left_namespace / right_namespace: each camera
# publishes <namespace>/image_raw and <namespace>/camera_info.
LEFT_CAMERA_NAMESPACE = 'stereo/left'
RIGHT_CAMERA_NAMESPACE = 'stereo/right'
LEFT_IMAGE = f'{LEFT_CAMERA_NAMESPACE}/image_raw'
RIGHT_IMAGE = f'{RIGHT_CAMERA_NAMESPACE}/image_raw'
LEFT_CAMERA_INFO = f'{LEFT_CAMERA_NAMESPACE}/camera_info'
RIGHT_CAMERA_INFO = f'{RIGHT_CAMERA_NAMESPACE}/camera_info'

BALL_MEASUREMENTS = 'ball/measurements'
BALL_STATES = 'ball/states'

# Ground truth only a simulator has: recorded, never read by a control node.
SIM_BALL_TRUTH = 'sim/ball_truth'
# The simulated cameras' trigger: the state at each exposure instant (camera_rate), so the
# renderer does not have to take the full control-rate streams for one state in eight.
SIM_EXPOSURE_JOINT_STATES = 'sim/exposure/joint_states'
SIM_EXPOSURE_BALL_TRUTH = 'sim/exposure/ball_truth'
SIM_IMPACTS = 'sim/impacts'
SIM_SPAWN_BALL = 'sim/spawn_ball'
SIM_PERTURB_BALL = 'sim/perturb_ball'
SIM_RESET_BALLS = 'sim/reset_balls'

DIAGNOSTICS = '/diagnostics'

WORLD_FRAME = 'world'
LEFT_OPTICAL_FRAME = 'stereo_left_optical'
RIGHT_OPTICAL_FRAME = 'stereo_right_optical'
