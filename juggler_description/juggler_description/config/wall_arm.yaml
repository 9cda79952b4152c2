# Datasheet of the wall-juggling arm (Nakashima, Kobayashi & Hayakawa,
# sec. 2 and 5): a 6-joint PA10-like arm with joint 4 locked, so 5 active joints J1 J2 J3 J5 J6, and a
# 150 mm square aluminium racket. The MJCF robot file (../models/wall_arm.xml) is
# written from the same numbers.
#
# SI units: m, kg, kg m^2, rad, N m. World frame = the arm's base frame Sigma_B (REP-103: z up,
# gravity -z); origin on the joint-1 axis at the mounting flange. The wall is parallel to the (y, z)
# plane at x = wall.distance (the paper's l).
#
# Serial chain, one frame per joint (the link of joint i is rigid in frame i):
#   F_i = F_{i-1} . Trans(offset_i) . Rot(axis_i, q_i)      F_0 = Sigma_B
# All axes are unit vectors in frame i. With every q = 0 the arm stands straight up (PA10 zero pose):
# J1 yaw about z; J2, J3, J5 pitch about y; J4 (locked at locked_at) and J6 roll about the link's z.
# J2, J3 and J5 are parallel (J4 locked at 0), so the arm moves in the vertical plane turned by q1,
# and J6 rolls the racket about the tool axis.
#
# Racket frame Sigma_R (its centre; paper eq. 2): F_R = F_6 . Trans(racket.offset) . racket.rotation.
# The racket is mounted edge-on on a short bracket: its plane contains the tool axis (flange z),
# x_R = flange z (along the bracket), y_R = flange y, z_R = -flange x = the face normal.
# So in the zero pose the face looks along world -x; the working pose is tool axis ~horizontal,
# normal ~+z. Only the normal matters to the ball (rotation about z_R is free): 5 joints suffice.
#
# Nominal hitting pose (racket centre at x_bd = 0.65, y_bd = -0.25, z = p_h = 0.35, normal tilted
# theta_Ry = -15 deg toward the wall, theta_Rx = 0; angle conventions in wall_arm_kinematics.py):
#   q = [J1, J2, J3, J5, J6] = [-0.3672, 0.4299, 1.9128, -0.5269, -0.0930] rad, elbow up, shoulder-to-
#   wrist distance 0.54 m of 0.93 m reach; +-0.15 m around it stays 0.41..0.74 m from the shoulder.
geometry:
  racket:
    offset: [0.0, 0.0, 0.10]          # flange -> racket centre along the tool axis (25 mm bracket + 75 mm)
    rotation: [[0.0, 0.0, -1.0],      # columns x_R, y_R, z_R in the flange frame (= Ry(-90 deg))
               [0.0, 1.0, 0.0],
               [1.0, 0.0, 0.0]]
    side: 0.150                       # square plate, m
    thickness: 0.003
wall:
  distance: 0.9                       # l: the wall plane x = l (Sigma_B)
joints:
  # offset: origin of frame i in frame i-1 (m); axis: rotation axis in frame i
  - {name: joint1, offset: [0.0, 0.0, 0.0], axis: [0.0, 0.0, 1.0]}
  - {name: joint2, offset: [0.0, 0.0, 0.317], axis: [0.0, 1.0, 0.0]}     # shoulder height
  - {name: joint3, offset: [0.0, 0.0, 0.450], axis: [0.0, 1.0, 0.0]}     # upper arm
  - {name: joint4, offset: [0.0, 0.0, 0.160], axis: [0.0, 0.0, 1.0], locked_at: 0.0}
  - {name: joint5, offset: [0.0, 0.0, 0.320], axis: [0.0, 1.0, 0.0]}     # forearm J3-J5 = 0.48
  - {name: joint6, offset: [0.0, 0.0, 0.070], axis: [0.0, 0.0, 1.0]}     # wrist to flange
links:
  # mass (kg; paper Fig. 7: W1..W4, W56), com (m) and principal inertia about the com (kg m^2, diagonal
  # in the link frame), from cylinder / box approximations of PA10-sized links.
  joint1: {mass: 6.61, com: [0.0, 0.0, 0.200], inertia: [0.060, 0.060, 0.021]}   # W1 column + shoulder
  joint2: {mass: 6.60, com: [0.0, 0.0, 0.225], inertia: [0.117, 0.117, 0.012]}   # W2 upper arm
  joint3: {mass: 3.80, com: [0.0, 0.0, 0.060], inertia: [0.016, 0.016, 0.007]}   # W3 elbow
  joint4: {mass: 2.00, com: [0.0, 0.0, 0.160], inertia: [0.018, 0.018, 0.003]}   # W4 forearm
  joint5: {mass: 1.80, com: [0.0, 0.0, 0.040], inertia: [0.003, 0.003, 0.002]}   # W56 wrist housing
  joint6: {mass: 0.38, com: [0.0, 0.0, 0.020], inertia: [0.0003, 0.0003, 0.0003]}  # W56 flange + bracket
  # the racket plate, rigid on link 6, com/inertia in the racket frame (z_R = normal)
  racket: {mass: 0.20, com: [0.0, 0.0, 0.0], inertia: [0.000375, 0.000375, 0.00075]}
actuators:
  # for the active joints, in chain order (joint4 is held by its brake)
  names: [joint1, joint2, joint3, joint5, joint6]
  position_min: [-3.09, -1.64, -2.53, -2.53, -4.71]   # rad
  position_max: [3.09, 1.64, 2.53, 2.53, 4.71]
  torque_max: [158.0, 158.0, 71.0, 15.0, 15.0]         # N m (PA10-class drives)
  damping: [0.5, 0.5, 0.3, 0.05, 0.05]                 # viscous joint friction, N m s / rad
