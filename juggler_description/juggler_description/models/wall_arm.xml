<!--
  Wall-juggling arm (Nakashima, Kobayashi & Hayakawa, "Wall Juggling of one Ball by Robot Manipulator
  with Visual Servo"): a 6-joint PA10-like arm with joint 4 locked and a 150 mm square aluminium
  racket. The robot alone: the wall (x = l = 0.9 m) and the floor are the simulator's scene
  (juggler_sim/models/wall_arm_scene.xml, which includes this file).

  Written from the datasheet ../config/wall_arm.yaml; juggler_sim/test/test_sim_wall_model.py and
  juggler_control/test/test_arm_dynamics_vs_mujoco.py check that the two agree (inertials, limits,
  damping, the racket pose vs wall_arm_kinematics, the mass matrix vs SerialChainDynamics).

  Units: m, kg, kg m^2, rad, N m, s.

  Frames (datasheet convention F_i = F_{i-1} . Trans(offset_i) . Rot(axis_i, q_i), F_0 = world):
    world   = arm base frame Sigma_B, z up along joint 1, origin at the mounting flange on the floor
    link1   joint1 about z at (0, 0, 0)         (yaw)
    link2   joint2 about y at (0, 0, 0.317)     (shoulder pitch)
    link3   joint3 about y at (0, 0, 0.450)     (elbow pitch)
    link4   NO JOINT: joint 4 (roll about z at (0, 0, 0.160)) is locked at the datasheet's
            locked_at = 0, so it is modelled as a fixed weld (a joint-less body), not as a stiff servo.
            The arm therefore has 5 hinge joints and 5 torque motors: joint1 joint2 joint3 joint5 joint6.
    link5   joint5 about y at (0, 0, 0.320)     (wrist pitch; J3-J5 = 0.48)
    link6   joint6 about z at (0, 0, 0.070)     (tool roll) = the flange frame
    racket  rigid on link6 at flange (0, 0, 0.10), axes x_R = flange z, y_R = flange y,
            z_R = -flange x = the face normal (datasheet geometry.racket.rotation = Ry(-90 deg)).
  All links stand straight up at q = 0 (PA10 zero pose).

  Racket: 150 x 150 x 3 mm aluminium plate, 0.20 kg, centred on the racket frame (its mid-plane is the
  racket frame's x-y plane). Site racket_center = Sigma_R (paper eq. 2); site racket_surface = the hitting
  face, 1.5 mm along the normal.

  Contact design (juggler_sim/scene.py sets the restitution of the racket, the wall and the floor):
    balls        contype 1, conaffinity 3  (collide with each other and with everything below)
    other geoms  contype 2, conaffinity 0  (collide with balls only: no arm self-collision, no arm-wall)
  Priorities: balls 0, arm 1, racket, wall and floor 2. Racket and wall are frictionless (condim 1):
  the paper's Assumption 2 (smooth surfaces, tangential velocity unchanged).

  Rendering: everything is matte black with no emission (only the balls are bright for the cameras).
-->
<mujoco model="wall_arm">
  <compiler angle="radian" autolimits="true"/>

  <asset>
    <material name="black" rgba="0 0 0 1" specular="0" shininess="0" reflectance="0" emission="0"/>
    <!-- the camera-calibration marker (a white LED ball): self-luminous like the balls -->
    <material name="marker_white" rgba="1 1 1 1" specular="0" shininess="0" reflectance="0"
              emission="1"/>
  </asset>

  <default>
    <default class="wall_arm">
      <joint type="hinge" limited="true"/>
      <!-- torque motors, gear 1: ctrl is the joint torque in N m -->
      <motor gear="1" ctrllimited="true"/>
      <!-- priority 1 > ball priority 0: the arm's contact parameters decide ball-arm contacts
           (a plain soft, non-bouncing contact; only the racket and the wall bounce) -->
      <geom material="black" contype="2" conaffinity="0" priority="1" condim="3"
            friction="0.3 0.005 0.0001" solref="0.002 1" solimp="0.95 0.99 0.001" group="1"/>
      <site group="4" size="0.005" rgba="1 0 0 1"/>
      <default class="racket">
        <!-- solref/solimp here are placeholders: scene.py sets the racket restitution e -->
        <geom type="box" priority="2" condim="1" group="0"/>
      </default>
    </default>
  </default>

  <worldbody>

    <!-- base housing of joint 1 (static) -->
    <geom name="base" class="wall_arm" type="cylinder" fromto="0 0 0 0 0 0.12" size="0.09"/>

    <body name="link1" childclass="wall_arm" pos="0 0 0">
      <!-- datasheet joint1 link (W1): mass 6.61, com (0, 0, 0.200), inertia diag (0.060, 0.060, 0.021) -->
      <inertial pos="0 0 0.2" mass="6.61" diaginertia="0.06 0.06 0.021"/>
      <joint name="joint1" axis="0 0 1" range="-3.09 3.09" damping="0.5"/>
      <geom name="link1_column" type="cylinder" fromto="0 0 0.12 0 0 0.27" size="0.08"/>
      <geom name="link1_shoulder" type="cylinder" fromto="0 -0.08 0.317 0 0.08 0.317" size="0.07"/>

      <body name="link2" pos="0 0 0.317">
        <!-- datasheet joint2 link (W2): mass 6.60, com (0, 0, 0.225), inertia diag (0.117, 0.117, 0.012) -->
        <inertial pos="0 0 0.225" mass="6.6" diaginertia="0.117 0.117 0.012"/>
        <joint name="joint2" axis="0 1 0" range="-1.64 1.64" damping="0.5"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0.08 0 0 0.40" size="0.05"/>

        <body name="link3" pos="0 0 0.45">
          <!-- datasheet joint3 link (W3): mass 3.80, com (0, 0, 0.060), inertia diag (0.016, 0.016, 0.007) -->
          <inertial pos="0 0 0.06" mass="3.8" diaginertia="0.016 0.016 0.007"/>
          <joint name="joint3" axis="0 1 0" range="-2.53 2.53" damping="0.3"/>
          <geom name="elbow" type="cylinder" fromto="0 -0.06 0 0 0.06 0" size="0.055"/>

          <!-- joint 4 locked at 0: a fixed weld (joint-less body) 0.160 m up the forearm -->
          <body name="link4" pos="0 0 0.16">
            <!-- datasheet joint4 link (W4): mass 2.00, com (0, 0, 0.160), inertia diag (0.018, 0.018, 0.003) -->
            <inertial pos="0 0 0.16" mass="2.0" diaginertia="0.018 0.018 0.003"/>
            <geom name="forearm" type="capsule" fromto="0 0 -0.10 0 0 0.27" size="0.04"/>

            <body name="link5" pos="0 0 0.32">
              <!-- datasheet joint5 link (W56 wrist housing): mass 1.80, com (0, 0, 0.040),
                   inertia diag (0.003, 0.003, 0.002) -->
              <inertial pos="0 0 0.04" mass="1.8" diaginertia="0.003 0.003 0.002"/>
              <joint name="joint5" axis="0 1 0" range="-2.53 2.53" damping="0.05"/>
              <geom name="wrist" type="cylinder" fromto="0 -0.04 0 0 0.04 0" size="0.035"/>

              <body name="link6" pos="0 0 0.07">
                <!-- flange frame. datasheet joint6 link (W56 flange + bracket): mass 0.38,
                     com (0, 0, 0.020), inertia diag (0.0003, 0.0003, 0.0003) -->
                <inertial pos="0 0 0.02" mass="0.38" diaginertia="0.0003 0.0003 0.0003"/>
                <joint name="joint6" axis="0 0 1" range="-4.71 4.71" damping="0.05"/>
                <site name="flange" pos="0 0 0"/>
                <geom name="flange" type="cylinder" fromto="0 0 -0.03 0 0 0.0" size="0.03"/>
                <!-- bracket behind the plate (flange +x side; the face looks along flange -x) from the
                     flange to the plate's proximal edge at flange z = 0.025 -->
                <geom name="bracket" type="box" pos="0.011 0 0.03" size="0.0095 0.015 0.03"/>

                <!-- the racket frame Sigma_R: x_R = flange z, y_R = flange y, z_R = -flange x -->
                <body name="racket" pos="0 0 0.1" xyaxes="0 0 1 0 1 0">
                  <!-- datasheet racket: 0.20 kg plate, com at its centre, inertia diag
                       (0.000375, 0.000375, 0.00075) = m (a^2 / 12) (1, 1, 2) for a = 0.150 -->
                  <inertial pos="0 0 0" mass="0.2" diaginertia="0.000375 0.000375 0.00075"/>
                  <!-- 150 x 150 x 3 mm plate, half sizes; hitting face z_R = +0.0015 -->
                  <geom name="racket" class="racket" pos="0 0 0" size="0.075 0.075 0.0015"/>
                  <site name="racket_center" pos="0 0 0"/>
                  <site name="racket_surface" pos="0 0 0.0015"/>
                  <!-- camera-calibration marker (juggler_description/calibration_marker.py): a
                       15 mm sphere resting on the face centre; site group 3, drawn only by a
                       renderer asked for the marker -->
                  <site name="calibration_marker" type="sphere" size="0.015" pos="0 0 0.0165"
                        group="3" material="marker_white" rgba="1 1 1 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- datasheet torque limits (PA10-class drives); joint 4 has none (locked) -->
    <motor name="joint1" class="wall_arm" joint="joint1" ctrlrange="-158 158"/>
    <motor name="joint2" class="wall_arm" joint="joint2" ctrlrange="-158 158"/>
    <motor name="joint3" class="wall_arm" joint="joint3" ctrlrange="-71 71"/>
    <motor name="joint5" class="wall_arm" joint="joint5" ctrlrange="-15 15"/>
    <motor name="joint6" class="wall_arm" joint="joint6" ctrlrange="-15 15"/>
  </actuator>

  <keyframe>
    <!-- racket level, its centre at (x_bd, y_bd, p_h - 0.0215) = (0.65, -0.25, 0.3285): a ball
         resting on it has its centre on the hitting plane p_h = 0.35 (Nakashima et al., sec. 5) -->
    <key name="home" qpos="-0.3672 0.5323 1.9394 -0.9008 0"/>
  </keyframe>
</mujoco>
