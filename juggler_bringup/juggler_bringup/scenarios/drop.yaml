description: a ball dropped onto the held paddle (simulator + torque controller only)
nodes:
  - {package: juggler_sim, executable: sim, name: juggler_sim}
  - {package: juggler_control, executable: torque_controller, name: torque_controller}
parameters:
  /**:
    ros__parameters:
      use_sim_time: true
      lockstep: true
  juggler_sim:
    ros__parameters:
      control_rate: 500.0
      physics_rate: 1000.0
      seed: 0
      restitution: 0.8
      ball_count: 1
      # x y z (m), vx vy vz (m/s): 0.55 m above the paddle surface at s2 = 0.45
      initial_balls: [-0.45, 0.12, 0.62, 0.0, 0.0, 0.0]
      initial_joint_positions: [0.0, -1.5707963, 0.0]
      wait_for_subscribers: ['joint_states:1']
      startup_delay: 0.5
  torque_controller:
    ros__parameters:
      # no law in this scenario: hold the paddle level
      reference_source: hold
      hold_position: [0.0, -1.5707963, 0.0]
