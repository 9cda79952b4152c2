description: "the spatial two-juggle (Rizzi & Koditschek 1992 sec. 3.3, eqs. 15-16, with phase regulation) - one ball juggled, the second released after a few impacts at a phase drawn from the seed, both juggled"
nodes:
  - {package: juggler_sim, executable: sim, name: juggler_sim}
  - {package: juggler_sim, executable: stereo_camera, name: stereo_camera}
  - {package: juggler_vision, executable: stereo_processor, name: stereo_processor}
  - {package: juggler_vision, executable: ball_observer, name: ball_observer}
  - {package: juggler_control, executable: mirror_law, name: mirror_law}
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
      physics_rate: 1000.0
      seed: 0
      restitution: 0.8
      ball_count: 2
      # x y z (m), vx vy vz (m/s): ball 0 at rest at its apex (the first set point)
      initial_balls: [0.026667, 0.353621, 0.62, 0.0, 0.0, 0.0]
      # ball 1 is released at rest at its apex (the second set point) after ball 0's 4th paddle
      # impact, at a phase difference of the pair drawn from the seed (release_phase < 0) or given
      # (periods: 0 in phase, 0.5 anti-phase)
      release_after_impacts: 4
      release_phase: -1.0
      release_position: [-0.026667, 0.546379, 0.62]
      release_ball: 1
      # start level under the apex position (q1 turns the paddle under it)
      initial_joint_positions: [-1.3009, -1.5708, 0.0]
      # the cameras' trigger: exposure states at this rate (sim time)
      camera_rate: 60.0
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
      seed: 0
      ball_count: 2
      pixel_sigma: 0.5
  stereo_processor:
    ros__parameters:
      pixel_sigma: 0.5
  ball_observer:
    ros__parameters:
      vision_delay: 0.02
      # eq. (3)'s e (the sim's paddle restitution) as a prior on the post-impact normal speed;
      # the sim's effective e from a bag's truth: 0.7990 sd 0.0013 (docs/results.md)
      restitution: 0.8
      restitution_sigma: 0.01
  mirror_law:
    ros__parameters:
      apex_height: 0.62
      # two apex points 0.2 m apart on the level paddle's blade line through (0, 0.45)
      # (two_juggle.blade_apex_positions): switching balls needs almost no turn of joint 1
      apex_position: [0.026667, 0.353621]
      second_apex_position: [-0.026667, 0.546379]
      # phase regulation gain (0: the pure eqs. 15-16 law)
      phase_gain: 1.0
  torque_controller:
    ros__parameters:
      reference_source: topic
