<!--
  Buehgler arm (Rizzi & Koditschek 1992, "Progress in Spatial Robot Juggling") with a flat paddle.

  The robot alone: the floor is the simulator's scene (juggler_sim/models/buehgler_scene.xml, which
  includes this file). Written from the datasheet ../config/buehgler_arm.yaml; tests in juggler_sim
  and juggler_control check that the two agree (inertials, limits, damping, eq. (5) kinematics).

  Units: m, kg, kg m^2, rad, N m, s.

  Frames (eq. 5):  H(q) = Rz(q1) . Trans(0, d2, 0) . Ry(q2) . Rz(q3)
    world      = arm base frame, z up along joint 1, origin on the joint-2 axis
    link1      = Rz(q1)                       (joint1 about z)
    link2      = link1 . Trans(0, d2, 0) Ry(q2) (joint2 about y, d2 = 0.12)
    link3      = link2 . Rz(q3)               (joint3 about z) = gripper frame F_g
  Paddle: normal = gripper x, major axis = gripper z, surface point p = origin + dg x + s2 z with
  dg = 0.05 and s2 in [0.25, 0.65]; the paddle top face is the plane x = dg of the gripper frame.
  Paddle facing up: q = (q1, -pi/2, 0).

  Contact design (see juggler_sim/scene.py, which sets the restitution):
    balls        contype 1, conaffinity 3  (collide with each other and with everything below)
    other geoms  contype 2, conaffinity 0  (collide with balls only: no arm self-collision)
  Priorities: balls 0, arm 1, paddle and floor 2: the higher-priority geom's solref/solimp/condim
  decide each ball contact (never a mix of the balls' direct solref with a standard one).

  Rendering: everything here is matte black with no emission (the stereo cameras see white balls on
  black, as the Yale cameras did with black cloth on the robot and floor).
-->
<mujoco model="buehgler">
  <compiler angle="radian" autolimits="true"/>

  <asset>
    <material name="black" rgba="0 0 0 1" specular="0" shininess="0" reflectance="0" emission="0"/>
    <!-- the camera-calibration marker (a white LED ball): self-luminous like the balls -->
    <material name="marker_white" rgba="1 1 1 1" specular="0" shininess="0" reflectance="0"
              emission="1"/>
  </asset>

  <default>
    <default class="buehgler">
      <joint type="hinge" limited="true"/>
      <!-- direct-drive torque motors, gear 1: ctrl is the joint torque in N m -->
      <motor gear="1" ctrllimited="true"/>
      <!-- priority 1 > ball priority 0: the arm's contact parameters decide ball-arm contacts
           (a plain soft, non-bouncing contact; only the paddle bounces) -->
      <geom material="black" contype="2" conaffinity="0" priority="1" condim="3"
            friction="0.3 0.005 0.0001" solref="0.002 1" solimp="0.95 0.99 0.001" group="1"/>
      <site group="4" size="0.005" rgba="1 0 0 1"/>
      <default class="paddle">
        <!-- solref/solimp here are placeholders: scene.py sets the paddle restitution alpha -->
        <geom type="box" priority="2" condim="1" group="0"/>
      </default>
    </default>
  </default>

  <worldbody>

    <!-- pedestal: static column from the floor up to the joint-1 housing -->
    <geom name="pedestal" class="buehgler" type="cylinder" fromto="0 0 -0.6 0 0 -0.09" size="0.06"/>

    <body name="link1" childclass="buehgler" pos="0 0 0">
      <!-- datasheet link1: mass 6.0, com (0, 0.06, 0), inertia diag (0.060, 0.030, 0.060) -->
      <inertial pos="0 0.06 0" mass="6.0" diaginertia="0.060 0.030 0.060"/>
      <joint name="joint1" axis="0 0 1" range="-3.1416 3.1416" damping="0.05"/>
      <geom name="link1_housing" type="cylinder" fromto="0 0 -0.09 0 0 0.05" size="0.07"/>
      <geom name="link1_boom" type="box" pos="0 0.05 0" size="0.04 0.05 0.04"/>

      <body name="link2" pos="0 0.12 0">
        <!-- datasheet link2: mass 2.0, com (0, 0, 0), inertia diag (0.010, 0.010, 0.010) -->
        <inertial pos="0 0 0" mass="2.0" diaginertia="0.010 0.010 0.010"/>
        <joint name="joint2" axis="0 1 0" range="-2.8 -0.3" damping="0.05"/>
        <geom name="link2_motor" type="cylinder" fromto="0 -0.02 0 0 0.06 0" size="0.05"/>

        <body name="link3" pos="0 0 0">
          <!-- link3 frame = gripper frame F_g (x = paddle normal, z = paddle major axis).
               datasheet link3: mass 1.5, com (0.02, 0, 0.35), inertia diag (0.030, 0.032, 0.004) -->
          <inertial pos="0.02 0 0.35" mass="1.5" diaginertia="0.030 0.032 0.004"/>
          <joint name="joint3" axis="0 0 1" range="-1.2 1.2" damping="0.02"/>
          <site name="gripper" pos="0 0 0"/>
          <!-- rod along the major axis from the gripper origin to the paddle's base -->
          <geom name="rod" type="capsule" fromto="0 0 0.06 0 0 0.25" size="0.015"/>
          <!-- neck from the rod to the back of the paddle (x from 0.015 to dg - thickness) -->
          <geom name="paddle_neck" type="box" pos="0.0275 0 0.27" size="0.0125 0.015 0.02"/>
          <!-- paddle: top face = plane x = dg = 0.05; thickness 0.01; s2 in [0.25, 0.65];
               width 0.20 along y.  Box centre x = dg - thickness/2, z = (0.25 + 0.65)/2. -->
          <geom name="paddle" class="paddle" pos="0.045 0 0.45" size="0.005 0.10 0.20"/>
          <!-- paddle surface centre: p(q, s2 = 0.45) of eq. (5) -->
          <site name="paddle_center" pos="0.05 0 0.45"/>
          <!-- camera-calibration marker (juggler_description/calibration_marker.py): a 15 mm
               sphere resting on the face centre, dg + radius along the normal. A site: no mass,
               no contact; site group 3, drawn only by a renderer asked for the marker -->
          <site name="calibration_marker" type="sphere" size="0.015" pos="0.065 0 0.45"
                group="3" material="marker_white" rgba="1 1 1 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- torque limits of the datasheet (direct-drive motors) -->
    <motor name="joint1" class="buehgler" joint="joint1" ctrlrange="-60 60"/>
    <motor name="joint2" class="buehgler" joint="joint2" ctrlrange="-60 60"/>
    <motor name="joint3" class="buehgler" joint="joint3" ctrlrange="-15 15"/>
  </actuator>

  <keyframe>
    <!-- paddle horizontal, facing up, major axis along -x: paddle centre at (-0.45, 0.12, 0.05) -->
    <key name="home" qpos="0 -1.5707963267948966 0"/>
  </keyframe>
</mujoco>
