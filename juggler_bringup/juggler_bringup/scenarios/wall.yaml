description: wall juggling of one ball by the 6-DOF arm with J4 locked (Nakashima, Kobayashi & Hayakawa), vision in the loop
nodes:
  - {package: juggler_sim, executable: sim, name: juggler_sim}
  - {package: juggler_sim, executable: stereo_camera, name: stereo_camera}
  - {package: juggler_vision, executable: stereo_processor, name: stereo_processor}
  - {package: juggler_vision, executable: ball_observer, name: ball_observer}
  - {package: juggler_control, executable: wall_law, name: wall_law}
  - {package: juggler_control, executable: torque_controller, name: torque_controller}
parameters:
  /**:
    ros__parameters:
      use_sim_time: true
      lockstep: true
      # the law's lead over the ball state = one control period (docs/architecture.md)
      reference_delay: 0.002
      # the simulator's tick and the observer's ball-state rate, Hz
      control_rate: 500.0
  juggler_sim:
    ros__parameters:
      robot: wall_arm
      physics_rate: 1000.0
      seed: 0
      # ball-racket e (sec. 5); the ball-wall e_w = 0.91 is the wall_arm scene's default
      restitution: 0.84
      ball_count: 1
      # x y z (m), vx vy vz (m/s): released at rest above the racket at (x_bd, y_bd) (sec. 5)
      initial_balls: [0.65, -0.25, 0.70, 0.0, 0.0, 0.0]
      # the arm starts in its home keyframe (juggler_description models/wall_arm.xml): racket level,
      # its face on the hitting plane p_h = 0.35 under the ball
      # the cameras' trigger: exposure states at this rate (sim time)
      camera_rate: 120.0
      # lockstep nodes compute from their inputs' stamps; /clock only drives timers and log
      # stamps, and every /clock message wakes every node (docs/architecture.md)
      clock_rate: 50.0
      # every subscriber of the lockstep chain must be matched before t = 0 (a message sent
      # before its reader matched is lost, and the chain would wait for it for ever)
      wait_for_subscribers: ['joint_states:1', 'sim/exposure/joint_states:1',
                             'sim/exposure/ball_truth:1', 'stereo/left/image_raw:1',
                             'stereo/right/image_raw:1', 'stereo/left/camera_info:1',
                             'stereo/right/camera_info:1', 'ball/measurements:1',
                             'ball/states:2', 'joint_reference:1']
      startup_delay: 1.0
  stereo_camera:
    ros__parameters:
      robot: wall_arm
      seed: 0
      pixel_sigma: 0.5
  stereo_processor:
    ros__parameters:
      pixel_sigma: 0.5
      # the wall_arm rig's left optical frame in world: x y z (m) qx qy qz qw (juggler_sim WALL_ARM.stereo)
      camera_pose: [0.05136832, -2.26694274, 0.9, -0.73665186, 0.03049177, -0.02794012, 0.6750064]
      distance_range: [1.5, 3.5]
  ball_observer:
    ros__parameters:
      # > one frame (8.3 ms at 120 Hz) + one control period (docs/architecture.md)
      vision_delay: 0.01
      # real time: each frame's burst reaches a frame (8.3 ms) and the spread of the frames'
      # latency ahead; the default 22 ms (for 60 Hz) had the wall law compute each tick's
      # reference 2.6 times over at 120 Hz (0.6 ms each)
      realtime_horizon: 0.014
      # impact times from the racket's (and the wall's) contact with the predicted flight
      robot: wall_arm
      # eq. (3)'s e at the racket and the wall (as wall_law's) as a prior on the post-impact
      # normal speed; the sim's effective e from a bag's truth: racket 0.834 sd 0.004, wall 0.910
      restitution: 0.84
      wall_restitution: 0.91
      restitution_sigma: 0.01
  wall_law:
    ros__parameters:
      # the paper's values (sec. 5), plus the height loop (apex_height; <= 0 turns it off)
      x_bd: 0.65
      y_bd: -0.25
      p_h: 0.35
      k_h: 0.2
      restitution: 0.84
      wall_restitution: 0.91
      wall_distance: 0.9
      ball_radius: 0.02
      wall_start_apex: 0.75
      apex_height: 0.80
      ramp_time: 0.15
  torque_controller:
    ros__parameters:
      robot: wall_arm
      control_space: task
      reference_source: topic
