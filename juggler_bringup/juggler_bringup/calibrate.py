"""``juggler calibrate``: the arm's dynamics, the cameras' pose and the restitution from data.

    juggler calibrate perturb --robot R --output-dir DIR [--seed N] [--spread 0.25]
                              [--camera-shift 0.05] [--camera-turn 2] [--restitution 0.75]
    juggler calibrate arm --robot R --output FILE.yaml (--bag BAG | --live | --simulate) [--sim-arm
    FILE]
                          [--duration S] [--max-condition C] [--held-out F] [--write-excitation F]
    juggler calibrate cameras (--points F.yaml | --simulate --robot R [--sim-overrides F])
                              --output FILE.yaml
    juggler calibrate restitution BAG --robot R [--output FILE.yaml]
    juggler calibrate proof [--out DIR] [--robot R ...] [--strikes N]   (calibration_proof)

``perturb`` writes a deliberately wrong rig for the simulator (the arm file for ``juggler_sim``'s
``arm_parameters``, camera ``position``/``target`` and ``restitution`` overrides), never for the
controller, processor or observer. ``arm`` fits the dynamics
(``juggler_control.arm_identification``) from a bag of ``/joint_states`` and ``/joint_torque_cmd``
recorded while the arm followed an excitation (``--write-excitation`` writes one within the limits),
or runs it through the real simulator and torque-controller processes (``--live``: this process
publishes the reference and records), or on the MuJoCo arm in-process (``--simulate``); it writes
the controller's datasheet. ``cameras`` registers the stereo pair from marker correspondences;
``restitution`` estimates each striker's coefficient from the observer's ``/ball/states`` and
``/joint_states`` (no ground truth).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from juggler_bringup.lockstep_progress import (
    STALL_S,
    START_S,
    DriverDied,
    DriverStalled,
    ProgressWatchdog,
)

if TYPE_CHECKING:
    from juggler_control.arm_identification import MotionData

ROBOTS = ('buehgler', 'wall_arm')


# --- reading bags (rosbags, no rclpy) -------------------------------------------------------------

def _stamp(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def read_arm_bag(
    bag: str | Path, names: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t, q, qd, tau) of the joint states that have a torque command stamped for them."""
    from rosbags.highlevel import AnyReader

    states: dict[int, tuple[list[float], list[float]]] = {}
    torques: dict[int, list[float]] = {}
    with AnyReader([Path(bag)]) as reader:
        wanted = [
            c for c in reader.connections if c.topic in ("/joint_states", "/joint_torque_cmd")
        ]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            key = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            order = [list(msg.name).index(n) for n in names]
            if conn.topic == '/joint_states':
                states[key] = (
                    [float(msg.position[i]) for i in order],
                    [float(msg.velocity[i]) for i in order],
                )
            else:
                torques[key] = [float(msg.effort[i]) for i in order]
    stamps = sorted(set(states) & set(torques))
    if len(stamps) < 3:
        raise ValueError(
            f"{bag}: {len(stamps)} joint states with a matching torque command; record "
            f"/joint_states and /joint_torque_cmd while the arm moves"
        )
    t = np.array(stamps, dtype=float) * 1e-9
    return (t, np.array([states[s][0] for s in stamps]), np.array([states[s][1] for s in stamps]),
            np.array([torques[s] for s in stamps]))


def read_ball_states(bag: str | Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per ball id: (t, positions) of the observer's tracked (not lost) states."""
    from rosbags.highlevel import AnyReader

    from juggler_bringup.bag_analysis.reading import per_tick

    out: dict[int, tuple[list[float], list[list[float]]]] = {}
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections if c.topic == '/ball/states']
        if not wanted:
            raise ValueError(f'{bag} has no /ball/states (the observer\'s estimates)')
        for conn, _, raw in reader.messages(connections=wanted):
            for msg in per_tick(reader.deserialize(raw, conn.msgtype)):
                for ball in msg.balls:
                    if ball.status == 2:   # LOST
                        continue
                    t, p = out.setdefault(int(ball.id), ([], []))
                    t.append(_stamp(msg.header))
                    p.append([ball.position.x, ball.position.y, ball.position.z])
    return {k: (np.array(t), np.array(p)) for k, (t, p) in out.items()}


def read_joint_track(bag: str | Path, names: tuple[str, ...]):
    from rosbags.highlevel import AnyReader

    from juggler_vision.restitution_estimate import JointTrack

    rows: dict[float, tuple[list[float], list[float]]] = {}
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections if c.topic == '/joint_states']
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            order = [list(msg.name).index(n) for n in names]
            rows[_stamp(msg.header)] = (
                [msg.position[i] for i in order],
                [msg.velocity[i] for i in order],
            )
    t = sorted(rows)
    return JointTrack(
        np.array(t), np.array([rows[s][0] for s in t]), np.array([rows[s][1] for s in t])
    )


# --- the in-process MuJoCo driver
# ------------------------------------------------------------------

def simulate_excitation(world, nominal, excitation, rate: float = 500.0):
    """Track ``excitation`` on a :class:`juggler_sim.world.SimWorld` with computed torque on the
    *nominal* model (what the controller knows; 40 rad/s critically damped), the torque held per
    control period as the simulator node holds it; returns (t, q, qd, tau) at the control rate."""
    from juggler_control.serial_chain_dynamics import SerialChainDynamics

    dyn = SerialChainDynamics(nominal.dynamics_chain(), nominal.damping)
    steps = int(round(1.0 / rate / world.timestep))
    t = np.arange(0.0, excitation.duration, 1.0 / rate)
    q_ref, qd_ref, qdd_ref = excitation.sample(t)
    world.set_arm_state(q_ref[0], np.zeros(nominal.dof))
    qs, qds, taus = [], [], []
    for k in range(len(t)):
        state = world.joint_state()
        e, ed = q_ref[k] - state.q, qd_ref[k] - state.qd
        tau = np.clip(dyn.inverse_dynamics(state.q, state.qd, qdd_ref[k] + 1600.0 * e + 80.0 * ed),
                      -nominal.torque_max, nominal.torque_max)
        qs.append(state.q.copy())
        qds.append(state.qd.copy())
        taus.append(tau)
        world.step(tau, steps)
    return t, np.array(qs), np.array(qds), np.array(taus)


#: Ball parked on the floor far from the arm during arm calibration (x y z vx vy vz, m, m/s).
_FAR_BALL = {
    "buehgler": [3.0, 3.0, -0.58, 0.0, 0.0, 0.0],
    "wall_arm": [3.0, 3.0, 0.02, 0.0, 0.0, 0.0],
}


def live_excitation(robot: str, nominal, excitation, sim_params: dict | None = None,
                    log_dir: Path | None = None, datasheet: str = '',
                    stall_timeout: float = STALL_S, start_timeout: float = START_S,
                    on_started: Callable[[Path, ProgressWatchdog], None] | None = None):
    """Run ``excitation`` through the real graph: the simulator and the torque controller as
    processes (lockstep), this process publishing the reference one control period ahead of each
    joint state (as a law does) and recording the states and the commands; returns (t, q, qd, tau).

    ``sim_params``: extra simulator parameters (the perturbed rig's ``arm_parameters``, say).
    It waits as long as the joint states' sim time advances, however slowly (lockstep on a loaded
    machine), printing progress every 15 s; no new state for ``stall_timeout`` wall s
    (``start_timeout`` before the first) raises :class:`DriverStalled`, a node that exits
    :class:`DriverDied`. ``on_started(log_dir, watchdog)`` is called once the processes are
    started (the watchdog's ``sim_time`` is the run's progress).
    """
    import os

    from juggler_bringup import launcher
    from juggler_bringup.scenario import NodeSpec, Scenario

    env = launcher.isolated_ros_env()
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rate, delay = 500.0, 0.002
    sim = {'robot': robot, 'control_rate': rate, 'physics_rate': 1000.0, 'camera_rate': 0.0,
           'ball_count': 1, 'initial_balls': _FAR_BALL[robot],
           'initial_joint_positions': [float(v) for v in excitation.centre],
           'wait_for_subscribers': ['joint_states:2', 'joint_reference:1', 'joint_torque_cmd:2'],
           'startup_delay': 0.5, 'end_time': float(excitation.duration + 0.1)} | (sim_params or {})
    controller = {
        "robot": robot,
        "reference_source": "topic",
        "reference_delay": delay,
        "datasheet": datasheet,
    }
    scenario = Scenario('calibrate_arm', 'excitation for arm identification',
                        [NodeSpec('juggler_sim', 'sim', 'juggler_sim'),
                         NodeSpec('juggler_control', 'torque_controller', 'torque_controller')],
                        {'/**': {'ros__parameters': {'use_sim_time': True, 'lockstep': True}},
                         'juggler_sim': {'ros__parameters': sim},
                         'torque_controller': {'ros__parameters': controller}})
    import rclpy
    from sensor_msgs.msg import JointState

    from juggler_interfaces import conversions as conv
    from juggler_interfaces import qos, topics
    from juggler_interfaces.stamps import to_ns
    from juggler_msgs.msg import JointReferenceTrajectory, JointTorqueCommand

    states: dict[int, tuple] = {}
    torques: dict[int, list[float]] = {}
    names = list(nominal.names)
    rclpy.init()
    node = rclpy.create_node('arm_calibration')
    pub = node.create_publisher(JointReferenceTrajectory, topics.JOINT_REFERENCE, qos.COMMAND)

    def publish_reference(stamp: int) -> None:
        """The excitation's reference for ``stamp``, as a one-point trajectory (the controller
        needs the next tick's only: a lockstep tick waits for it)."""
        ref = [x[0] for x in excitation.sample(np.array([min(stamp * 1e-9, excitation.duration)]))]
        pub.publish(conv.joint_reference_trajectory([conv.joint_reference(stamp, names, *ref)]))

    def on_state(msg: JointState) -> None:
        stamp = to_ns(msg.header.stamp)
        q, qd = conv.joint_state_from_msg(msg, names)
        if stamp in states and stamp >= int(round(delay * 1e9)):
            # The simulator sends its newest joint state again when the lockstep chain waits
            # (a message lost, e.g. our first reference sent before the controller's reader
            # had matched ours): the tick it waits for needs the reference stamped with this
            # state's time, which came from the state before; send it again (the controller
            # counts a repeat it already had and keeps the first).
            publish_reference(stamp)
        states[stamp] = (q, qd)
        publish_reference(stamp + int(round(delay * 1e9)))

    def on_torque(msg: JointTorqueCommand) -> None:
        torques[to_ns(msg.header.stamp)] = [
            float(msg.effort[list(msg.name).index(n)]) for n in names
        ]

    node.create_subscription(JointState, topics.JOINT_STATES, on_state, qos.SENSOR)
    node.create_subscription(JointTorqueCommand, topics.JOINT_TORQUE_CMD, on_torque, qos.COMMAND)
    log_dir = log_dir or launcher.default_log_dir('calibrate_arm')
    end_ns = int(excitation.duration * 1e9)
    watchdog = ProgressWatchdog('calibrate arm --live: excitation', excitation.duration,
                                start_s=start_timeout, stall_s=stall_timeout)
    try:
        with launcher.GraphProcesses(scenario, log_dir, env) as graph:
            if on_started is not None:
                on_started(log_dir, watchdog)
            newest = 0
            while newest < end_ns:
                rclpy.spin_once(node, timeout_sec=0.1)
                if states:
                    newest = max(newest, max(states))
                dead = graph.dead()
                if dead:
                    p = dead[0]
                    raise DriverDied(
                        f'calibrate arm --live: {p.name} exited (code {p.process.returncode}) '
                        f'at sim {newest * 1e-9:.3f} s of {excitation.duration:.3f} s; last lines '
                        f'of {p.log_path}:\n{p.tail()}')
                try:
                    line = watchdog.update(newest * 1e-9 if states else None)
                except DriverStalled as exc:
                    raise DriverStalled(f'{exc} (logs in {log_dir})', exc.sim_time) from None
                if line:
                    print(line, flush=True)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    stamps = sorted(set(states) & set(torques))
    t = np.array(stamps, dtype=float) * 1e-9
    return (t, np.array([states[s][0] for s in stamps]), np.array([states[s][1] for s in stamps]),
            np.array([torques[s] for s in stamps]))


# --- subcommands
# -------------------------------------------------------------------------------------

def _split_held_out(t: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray,
                    held_out: float) -> tuple[MotionData, MotionData | None]:
    """The first 1 - held_out of a recording to fit, the rest (None for 0) to check the fit on."""
    from juggler_control.arm_identification import MotionData

    split = int(len(t) * (1.0 - held_out))
    fit_data = MotionData.from_states(t[:split], q[:split], qd[:split], tau[:split])
    if held_out <= 0:
        return fit_data, None
    return fit_data, MotionData.from_states(t[split:], q[split:], qd[split:], tau[split:])


#: a live run that never got its first joint state (a DDS match that never came) is started
#: again this often in all, as the experiments' runs are
LIVE_ATTEMPTS = 3


def _live_retrying(args: argparse.Namespace, nominal, exc, sim_params: dict):
    """``live_excitation``, started again while it stalls before its first sample."""
    for k in range(1, LIVE_ATTEMPTS + 1):
        try:
            return live_excitation(args.robot, nominal, exc, sim_params,
                                   datasheet=args.datasheet or '',
                                   stall_timeout=args.stall_timeout,
                                   start_timeout=args.start_timeout)
        except DriverStalled as error:
            if error.sim_time is not None or k == LIVE_ATTEMPTS:
                raise
            print(f'{error}; starting again ({k + 1}/{LIVE_ATTEMPTS})', flush=True)
    raise AssertionError('not reached')


def _perturb(args: argparse.Namespace) -> int:
    from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
    from juggler_control.arm_perturbation import perturbed_arm
    from juggler_sim.scene import get_robot

    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    truth = perturbed_arm(load_arm_model(args.robot), seed=args.seed, spread=args.spread)
    arm = write_parameter_file(
        truth,
        out / "arm_truth.yaml",
        f"# perturbed {args.robot} (seed {args.seed}, spread {args.spread}): the "
        f"simulator's truth, never the controller's file",
    )
    stereo = get_robot(args.robot).stereo
    rng = np.random.default_rng(args.seed)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    position = np.asarray(stereo.position, float) + args.camera_shift * direction
    # Turn the view by camera_turn degrees: move the target sideways at its distance.
    target = np.asarray(stereo.target, float)
    view = target - position
    side = np.cross(view, rng.normal(size=3))
    side /= np.linalg.norm(side)
    target = (
        position + view + math.tan(math.radians(args.camera_turn)) * np.linalg.norm(view) * side
    )
    overrides = [f'juggler_sim.arm_parameters={arm.resolve()}',
                 f'juggler_sim.restitution={args.restitution}',
                 f'stereo_camera.position=[{",".join(f"{v:.6f}" for v in position)}]',
                 f'stereo_camera.target=[{",".join(f"{v:.6f}" for v in target)}]']
    (out / 'sim_overrides.txt').write_text('\n'.join(overrides) + '\n', encoding='utf-8')
    print(f'wrote {arm} and {out / "sim_overrides.txt"}; run the perturbed rig with')
    print('  juggler run SCENARIO ' + ' '.join(f'--param {o}' for o in overrides))
    return 0


def _arm(args: argparse.Namespace) -> int:
    from juggler_control.arm_identification import (
        MotionData,
        PoorExcitationError,
        identify,
        torque_rms,
    )
    from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
    from juggler_control.excitation_trajectory import design_excitation

    nominal = load_arm_model(args.robot, args.datasheet or None)
    started = time.monotonic()
    if args.write_excitation:
        exc, cond = design_excitation(nominal, duration=args.duration, seed=args.seed)
        t = np.arange(0.0, exc.duration, 0.002)
        q, qd, qdd = exc.sample(t)
        np.savez(args.write_excitation, t=t, q=q, qd=qd, qdd=qdd, names=np.array(nominal.names))
        print(
            f"excitation ({exc.duration:.1f} s, condition {cond:.1f}) written to "
            f"{args.write_excitation}"
        )
        if not (args.bag or args.simulate):
            return 0
    if args.bag:
        t, q, qd, tau = read_arm_bag(args.bag, nominal.names)
        fit_data, held = _split_held_out(t, q, qd, tau, args.held_out)
        source = f'bag {args.bag}'
    elif args.live:
        exc, _ = design_excitation(nominal, duration=args.duration, seed=args.seed)
        sim_params = {'arm_parameters': str(Path(args.sim_arm).resolve())} if args.sim_arm else {}
        try:
            t, q, qd, tau = _live_retrying(args, nominal, exc, sim_params)
        except (DriverStalled, DriverDied) as error:
            print(f'juggler calibrate arm: {error}', file=sys.stderr)
            return 4
        fit_data, held = _split_held_out(t, q, qd, tau, args.held_out)
        source = f'the simulator and torque controller processes (arm {args.sim_arm or "nominal"})'
    elif args.simulate:
        from juggler_sim.scene import SceneOptions
        from juggler_sim.world import SimWorld

        world = SimWorld(SceneOptions(robot=args.robot, n_balls=1, cameras=False),
                         arm_parameters=args.sim_arm or '')
        exc, _ = design_excitation(nominal, duration=args.duration, seed=args.seed)
        fit_data = MotionData.from_states(*simulate_excitation(world, nominal, exc))
        held_exc, _ = design_excitation(
            nominal, duration=max(8.0, 0.5 * args.duration), seed=args.seed + 100, candidates=1
        )
        held = MotionData.from_states(*simulate_excitation(world, nominal, held_exc))
        source = f'simulated MuJoCo arm {args.sim_arm or "(nominal MJCF)"}'
    else:
        print('juggler calibrate arm: give --bag BAG, --live or --simulate', file=sys.stderr)
        return 2
    try:
        base, fit, phys = identify(nominal, fit_data, max_condition=args.max_condition)
    except PoorExcitationError as exc_error:
        print(f'juggler calibrate arm: {exc_error}', file=sys.stderr)
        return 3
    lines = [
        f"# identified by juggler calibrate arm from {source}",
        f"# {len(fit_data.q)} samples, {base.count} base parameters, condition number "
        f"{fit.condition:.1f}",
        f"# least-squares torque residual RMS per joint (N m): {np.round(fit.rms, 4).tolist()}",
        f"# physically consistent fit adds {100 * phys.gap:.3f} % to it",
    ]
    if held is not None and len(held.q) > 10:
        lines.append(
            "# held-out torque RMS (N m): nominal "
            f"{np.round(torque_rms(base, nominal, held), 4).tolist()}"
            f" -> calibrated {np.round(torque_rms(base, phys.model, held), 4).tolist()}"
        )
    if args.sim_arm:
        from juggler_control.arm_parameter_file import load_arm_model as load

        truth = load(args.robot, args.sim_arm)
        bt = base.of(truth.theta())
        err = lambda b: float(np.linalg.norm(b - bt) / np.linalg.norm(bt))  # noqa: E731
        lines.append(f'# base parameter error vs the simulator truth (relative norm): nominal '
                     f'{err(base.of(nominal.theta())):.4f} -> calibrated {err(phys.beta):.4f}')
    path = write_parameter_file(phys.model, args.output, '\n'.join(lines))
    print('\n'.join(line[2:] for line in lines))
    print(f'wrote {path} ({time.monotonic() - started:.0f} s)')
    return 0


def read_sim_overrides(path: str | Path | None) -> dict[str, str]:
    """``perturb``'s sim_overrides.txt (NODE.NAME=VALUE lines) as a dict; {} for None."""
    if not path:
        return {}
    out = {}
    for line in Path(path).read_text(encoding='utf-8').splitlines():
        if '=' in line:
            key, value = line.split('=', 1)
            out[key.strip()] = value.strip()
    return out


def _simulated_rig(robot: str, overrides: dict[str, str]):
    """The simulated hardware of a calibration run: the MuJoCo arm (the overrides' arm_parameters)
    and the camera pair (their position / target), as the simulator and camera nodes take them."""
    from dataclasses import replace

    from juggler_sim.scene import SceneOptions, get_robot
    from juggler_sim.world import SimWorld

    stereo = get_robot(robot).stereo
    for name in ('position', 'target'):
        value = overrides.get(f'stereo_camera.{name}')
        if value is not None:
            stereo = replace(stereo, **{name: tuple(yaml.safe_load(value))})
    world = SimWorld(SceneOptions(robot=robot, n_balls=1, cameras=False),
                     arm_parameters=overrides.get('juggler_sim.arm_parameters', ''))
    return world, SceneOptions(robot=robot, n_balls=1, stereo=stereo)


def _write_camera_pose(output: str | Path, pose: list[float], comment: str) -> None:
    Path(output).write_text(
        f'# juggler calibrate cameras: {comment}\n'
        + yaml.safe_dump({'stereo_processor': {'ros__parameters': {'camera_pose': pose}}},
                         default_flow_style=None), encoding='utf-8')


def _cameras(args: argparse.Namespace) -> int:
    from juggler_vision.camera_registration import pose_vector, register_stereo

    if args.simulate:
        return _cameras_simulated(args)
    if not args.points:
        print('juggler calibrate cameras: give --points FILE or --simulate', file=sys.stderr)
        return 2
    raw = yaml.safe_load(Path(args.points).read_text(encoding='utf-8'))
    try:
        reg = register_stereo(np.array(raw['world']), np.array(raw['left']), np.array(raw['right']),
                              np.array(raw['p_left']), np.array(raw['p_right']))
    except (KeyError, ValueError) as exc:
        print(f'juggler calibrate cameras: {exc}', file=sys.stderr)
        return 3
    pose = pose_vector(reg.camera_to_world)
    _write_camera_pose(args.output, pose,
                       f'{reg.points} markers, reprojection RMS {reg.rms_px:.3f} px')
    print(
        f"camera_pose {np.round(pose, 6).tolist()} (reprojection RMS {reg.rms_px:.3f} px), wrote "
        f"{args.output}"
    )
    return 0


def _cameras_simulated(args: argparse.Namespace) -> int:
    """The marker tour on the simulated rig (juggler_bringup.marker_calibration)."""
    from juggler_bringup.marker_calibration import (
        PoseTour,
        marker_observations,
        plan_marker_poses,
        triangulation_rms,
    )
    from juggler_control.arm_parameter_file import load_arm_model
    from juggler_sim.stereo_geometry import StereoGeometry
    from juggler_sim.stereo_rig import StereoRenderer
    from juggler_vision.camera_registration import pose_difference, pose_vector, register_stereo

    started = time.process_time()
    overrides = read_sim_overrides(args.sim_overrides)
    world, scene = _simulated_rig(args.robot, overrides)
    model = load_arm_model(args.robot, args.datasheet or None)
    # hold: 0.3 s to settle, then the frames at the cameras' 60 Hz
    tour = PoseTour.through(plan_marker_poses(args.robot, args.poses, seed=args.seed),
                            hold=0.3 + args.frames / 60.0)
    t, q, _, _ = simulate_excitation(world, model, tour)
    with StereoRenderer(scene, seed=args.seed, marker=True) as renderer:
        obs = marker_observations(args.robot, tour, t, q, renderer, frames=args.frames)
    try:
        reg = register_stereo(obs.world, obs.left, obs.right, obs.p_left, obs.p_right)
    except ValueError as exc:
        print(f'juggler calibrate cameras: {exc}', file=sys.stderr)
        return 3
    nominal = _camera_to_world(StereoGeometry(scene.robot_description.stereo))
    lines = [f'{len(obs.world)} of {args.poses} marker poses ({args.frames} frames each; left '
             f'out: {obs.left_out}), reprojection RMS {reg.rms_px:.3f} px',
             f'marker triangulation RMS vs forward kinematics: nominal pose '
             f'{1000 * triangulation_rms(obs, nominal):.2f} mm -> registered '
             f'{1000 * triangulation_rms(obs, reg.camera_to_world):.2f} mm']
    if 'stereo_camera.position' in overrides:
        # the report's check only: the simulated rig's true left optical frame
        truth = _camera_to_world(StereoGeometry(scene.stereo_config))
        for label, pose in (('nominal', nominal), ('left PnP', reg.pnp_left),
                            ('right PnP', reg.pnp_right_as_left),
                            ('registered', reg.camera_to_world)):
            d, a = pose_difference(pose, truth)
            lines.append(f'{label} pose vs the simulated rig: {1000 * d:.3f} mm, {a:.4f} deg')
    pose = pose_vector(reg.camera_to_world)
    _write_camera_pose(args.output, pose, '; '.join(lines))
    print('\n'.join(lines))
    print(f'camera_pose {np.round(pose, 6).tolist()}; wrote {args.output} '
          f'({time.process_time() - started:.0f} s CPU, {tour.duration:.0f} s of tour)')
    return 0


def _camera_to_world(geometry) -> np.ndarray:
    left = geometry.cameras[0]
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = left.R_world_optical, left.position
    return out


def _restitution(args: argparse.Namespace) -> int:
    from juggler_description.striker_surface import striker_model
    from juggler_vision.restitution_estimate import estimate_impacts, summarize

    model = striker_model(args.robot)
    track = read_joint_track(args.bag, model.joint_names)
    name = 'paddle' if args.robot == 'buehgler' else 'racket'
    impacts = []
    for t, p in read_ball_states(args.bag).values():
        impacts += estimate_impacts(
            t, p, track, moving=[(name, model.surface)], static=model.static
        )
    if not impacts:
        print(f'juggler calibrate restitution: no impacts found in {args.bag}', file=sys.stderr)
        return 3
    summary = summarize(impacts)
    params = {}
    for s in summary:
        print(
            f"{s.surface}: restitution {s.restitution:.4f} (spread {s.spread:.4f}, {s.impacts} "
            f"impacts)"
        )
        params["wall_restitution" if s.surface == "wall" else "restitution"] = round(
            s.restitution, 4
        )
    if args.output:
        Path(args.output).write_text(
            "# juggler calibrate restitution: the observer's eq. (3) priors (ball_observer) and "
            "the laws'\n"
            + yaml.safe_dump(
                {"ball_observer": {"ros__parameters": params}}, default_flow_style=None
            ),
            encoding="utf-8",
        )
        print(f'wrote {args.output}')
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='juggler calibrate', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='what', required=True)
    p = sub.add_parser('perturb', help='write a deliberately wrong simulated rig')
    p.add_argument('--robot', choices=ROBOTS, default='buehgler')
    p.add_argument('--output-dir', required=True)
    p.add_argument('--seed', type=int, default=13)
    p.add_argument(
        "--spread", type=float, default=0.25, help="mass / inertia factors in 1 +- spread"
    )
    p.add_argument('--camera-shift', type=float, default=0.05, help='m')
    p.add_argument('--camera-turn', type=float, default=2.0, help='deg')
    p.add_argument('--restitution', type=float, default=0.75)
    a = sub.add_parser('arm', help='identify the arm dynamics, write the controller datasheet')
    a.add_argument('--robot', choices=ROBOTS, default='buehgler')
    a.add_argument('--output', required=True)
    a.add_argument('--datasheet', help='nominal datasheet (default: the packaged one)')
    a.add_argument('--bag', help='recorded /joint_states and /joint_torque_cmd')
    a.add_argument(
        "--simulate", action="store_true", help="run the excitation on the MuJoCo arm here"
    )
    a.add_argument(
        "--live",
        action="store_true",
        help="start the simulator and torque controller processes and run the excitation",
    )
    a.add_argument(
        "--sim-arm", help="with --simulate / --live: the simulated arm's true parameters"
    )
    a.add_argument('--duration', type=float, default=20.0, help='excitation seconds')
    a.add_argument('--seed', type=int, default=1)
    a.add_argument('--max-condition', type=float, default=1000.0)
    a.add_argument('--stall-timeout', type=float, default=STALL_S, metavar='S',
                   help='with --live: wall s without a new joint state before the driver counts '
                        f'as stalled (lockstep: waits as long as sim time advances) ({STALL_S:g})')
    a.add_argument('--start-timeout', type=float, default=START_S, metavar='S',
                   help=f'with --live: wall s to the first joint state ({START_S:g})')
    a.add_argument(
        "--held-out", type=float, default=0.25, help="with --bag: fraction kept for validation"
    )
    a.add_argument(
        "--write-excitation", metavar="FILE.npz", help="write the excitation (t, q, qd, qdd)"
    )
    c = sub.add_parser('cameras', help='register the stereo pair from marker correspondences')
    c.add_argument(
        "--points", help="YAML: world (N,3), left, right (N,2), p_left, p_right"
    )
    c.add_argument('--simulate', action='store_true',
                   help='carry the striker marker through poses on the simulated rig, render')
    c.add_argument('--robot', choices=ROBOTS, default='buehgler')
    c.add_argument('--sim-overrides', help='with --simulate: the rig (perturb: sim_overrides.txt)')
    c.add_argument('--datasheet', help='with --simulate: the controller\'s arm file')
    c.add_argument('--poses', type=int, default=120, help='marker poses (120)')
    c.add_argument('--frames', type=int, default=30, help='frames averaged per pose (30)')
    c.add_argument('--seed', type=int, default=0)
    c.add_argument('--output', required=True)
    r = sub.add_parser('restitution', help='each striker\'s restitution from a juggle bag')
    r.add_argument('bag')
    r.add_argument('--robot', choices=ROBOTS, default='buehgler')
    r.add_argument('--output')
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ['proof']:
        from juggler_bringup.calibration_proof import main as proof
        return proof(argv[1:])
    args = build_parser().parse_args(argv)
    handlers = {'perturb': _perturb, 'arm': _arm, 'cameras': _cameras, 'restitution': _restitution}
    return handlers[args.what](args)


__all__ = ['main', 'read_arm_bag', 'read_ball_states', 'simulate_excitation']
