<!--
  The buehgler scene the simulator runs: physics options, rendering set-up, the floor, and the
  robot (juggler_description/models/buehgler.xml, included by juggler_sim/scene.py). scene.py adds the
  balls and the stereo cameras and sets the restitution of the striker, the floor.
  The floor and the robot share the robot file's matte black material.
-->
<mujoco model="buehgler">
  <!-- 1 ms physics step, semi-implicit Euler (implicit damping): the restitution model needs it. -->
  <option timestep="0.001" gravity="0 0 -9.81" integrator="Euler"/>

  <visual>
    <!-- no headlight: the only bright things are the (emissive) balls -->
    <headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0" active="0"/>
    <quality shadowsize="0" offsamples="0"/>
    <rgba haze="0 0 0 1" fog="0 0 0 1"/>
    <map znear="0.01" zfar="50"/>
  </visual>

  <worldbody>
    <!-- floor 0.6 m below the joint-2 axis: a dropped ball lands here (restitution set by scene.py) -->
    <geom name="floor" type="plane" pos="0 0 -0.6" size="4 4 0.05" material="black"
          contype="2" conaffinity="0" priority="2" condim="3" friction="0.5 0.005 0.0001"/>
  </worldbody>

  <include file="buehgler.xml"/>
</mujoco>
