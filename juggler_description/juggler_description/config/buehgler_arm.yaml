# Datasheet of the Buehgler arm (the MJCF robot file ../models/buehgler.xml is written from the
# same numbers, and tests check that the two agree).
# SI units: m, kg, kg m^2, N m. Frames follow eq. (5) of Rizzi & Koditschek 1992:
#   H(q) = Rz(q1) . Trans(0, d2, 0) . Ry(q2) . Rz(q3)   (ZYZ with a lateral offset d2)
#   paddle normal = x axis of the gripper frame, paddle major axis = its z axis,
#   paddle point p(q, s2) = origin + dg * x + s2 * z.
# The world frame is the arm's base frame: z up through joint 1, origin on the joint-2 axis.
geometry:
  d2: 0.12          # lateral offset of the shoulder (joint 2) axis from joint 1, m
  dg: 0.05          # paddle surface offset from the major axis along the normal, m
  paddle_s2_min: 0.25   # paddle extent along the major axis, m
  paddle_s2_max: 0.65
  paddle_width: 0.20    # along the gripper y axis, m (s1 is held at 0 by the laws)
  paddle_thickness: 0.01
links:
  # mass (kg), com (m, in the link frame), inertia about the com (kg m^2, diagonal in the link frame)
  # link1: turns with q1; frame = Rz(q1) (origin at the base)
  link1: {mass: 6.0, com: [0.0, 0.06, 0.0], inertia: [0.060, 0.030, 0.060]}
  # link2: turns with q2; frame = Rz(q1) Trans(0, d2, 0) Ry(q2)
  link2: {mass: 2.0, com: [0.0, 0.0, 0.0], inertia: [0.010, 0.010, 0.010]}
  # link3: rod and paddle, turns with q3; frame = gripper frame H(q)
  link3: {mass: 1.5, com: [0.02, 0.0, 0.35], inertia: [0.030, 0.032, 0.004]}
joints:
  names: [joint1, joint2, joint3]
  position_min: [-3.1416, -2.8, -1.2]   # rad
  position_max: [3.1416, -0.3, 1.2]
  torque_max: [60.0, 60.0, 15.0]        # N m, direct-drive motor limits
  damping: [0.05, 0.05, 0.02]           # viscous joint friction, N m s / rad
