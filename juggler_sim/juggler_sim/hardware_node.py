"""The hardware node's protocol, for any simulated world: ticks, lockstep, real time, commands.

:class:`HardwareNode` is what ``juggler_sim/sim`` (the MuJoCo world, :mod:`juggler_sim.sim_node`)
and ``juggler_sim/rigid_body_driver`` (the numpy world with its own cameras,
:mod:`juggler_sim.rigid_body_driver_node`) share: a subclass gives the world
(:meth:`HardwareNode.make_world`: ``step``, ``joint_state``, ``ball_states``, ``spawn_ball``, ...,
as :class:`juggler_sim.world.SimWorld` has them) and may add messages to each tick. The protocol is
written once, so both drivers meet the graph's lockstep contract alike. No MuJoCo import.

Publishes ``/clock``, ``joint_states``, ``sim/ball_truth`` and ``sim/impacts``; applies
``joint_torque_cmd``; serves ``sim/spawn_ball``, ``sim/perturb_ball``, ``sim/reset_balls``.
Images come from the ``stereo_camera`` node, which renders the state this node publishes at
each exposure instant (``sim/exposure/joint_states`` + ``sim/exposure/ball_truth``, the
cameras' trigger, at ``camera_rate``).

``/clock`` goes out every ``1 / clock_rate`` in lockstep (every control tick by default), never
in real time. Every node with
``use_sim_time`` takes every ``/clock`` message, and in lockstep no node needs it for more than
timers and log stamps (each computes from the stamps of its inputs), so the scenarios publish it
at 50 Hz, as Gazebo's ``publish_rate`` does: each /clock message wakes most processes of the graph
separately (a wake-up costs ~3x a message here), and a recorder with ``use_sim_time`` stamps its
log times in 20 ms steps (replays keep that timing).

Lockstep (default): tick k publishes the state at t_k = k / control_rate and the simulator
advances past t_k only when the torque command stamped t_k has arrived (docs/architecture.md).
Real time (``lockstep`` false, every node with ``use_sim_time`` false): the simulator behaves as
a hardware driver. Once the start gate is met, tick k is for the wall-clock instant
t0 + k / control_rate and every message is stamped with the wall-clock instant its content is
for (joint states at their tick, impacts when they happen, the exposure trigger at its tick);
there is no ``/clock``. A steady-clock timer serves the newest due tick: a tick whose time passed
before the timer woke is a *missed cycle* (physics runs through it with the command valid then,
its state is never published, it is counted as ``missed_cycles`` on /diagnostics; nothing waits
for it: juggler_sim.tick_pacer). Each tick applies the newest command unless it is older than
``command_timeout`` (zero torque, counted as ``stale_command_zero_torque``). Each such stop is
timed from this side (juggler_sim.command_watchdog: wall time from taking the last command to
deciding the zero torque, and the command's age at the tick), logged when it starts and when a
fresh command ends it, and the newest one is on /diagnostics (``stops``, ``last_stop/*``).

One commander: a command whose commander id (``header.frame_id``) is not the commander's (the
``commander`` parameter, or the first id seen) is refused and counted (``second_commander``),
and every other node publishing on ``joint_torque_cmd`` is reported (``commander_gate``).

A command with the wrong length, unknown joint names, NaN or inf is rejected: logged, counted
on /diagnostics, and the arm gets the *dynamic braking* torque -safe_damping * qd for that
period (what a direct-drive amplifier does when it shorts the windings: it stops the arm
without holding it up).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.cdr_views import JointTorqueCommandView, view_or_reject
from juggler_interfaces.commander_gate import CommanderGate, report_intruders
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.parameters import describe as _describe
from juggler_interfaces.pending import take_pending, unspun_reader
from juggler_interfaces.reused_messages import BallTruthOut, JointStateOut
from juggler_interfaces.stamps import from_ns, sec_to_ns, to_ns
from juggler_msgs.msg import BallStateArray, ImpactEvent, JointTorqueCommand
from juggler_msgs.srv import PerturbBall, ResetBalls, SpawnBall
from juggler_sim.ball_kick import HALFWAY_UP, KickSchedule, ScheduledKick
from juggler_sim.ball_release import ScheduledRelease
from juggler_sim.command_watchdog import CommandWatchdog, Stop
from juggler_sim.robots import get_robot
from juggler_sim.tick_pacer import TickPacer
from juggler_sim.world_state import ImpactEvent as Impact

#: lockstep start: wall seconds to wait for the tick writers to match the graph's readers
MATCH_WAIT_S = 10.0


class Schedule:
    """Events at n / rate (n = 0, 1, ...), each taken at the first tick stamp at or after it."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.n = 0

    def take(self, stamp_ns: int) -> bool:
        if stamp_ns < sec_to_ns(self.n / self.rate):
            return False
        self.n += 1
        return True


class HardwareNode(Node):
    """The protocol; a subclass gives the world (:meth:`make_world`)."""

    #: publish the exposure trigger (``sim/exposure/*``) for a camera node outside this one
    EXPOSURE_TRIGGER = True
    #: default of ``max_catch_up`` (0: the world runs through every missed tick)
    MAX_CATCH_UP = 0

    def __init__(self, node_name: str = 'juggler_sim', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _describe('wait for each torque command')).value
        control_rate = p('control_rate', 500.0, _describe('joint state / command rate, Hz')).value
        physics_rate = p('physics_rate', 1000.0, _describe('physics steps per second, Hz')).value
        robot = p('robot', 'buehgler', _describe('robot model: buehgler or wall_arm')).value
        alpha = p('restitution', 0.8, _describe('ball-paddle coefficient of restitution')).value
        arm_parameters = p('arm_parameters', '', _describe(
            'true arm dynamics, datasheet-format YAML ("" = the MJCF as written)')).value
        n_balls = p('ball_count', 1, _describe('ball slots in the scene')).value
        seed = p('seed', 0, _describe('random seed (physics is deterministic given it)')).value
        start = list(get_robot(robot).ball_start)
        self.initial_balls = np.asarray(p(
            'initial_balls', start + [0.0, 0.0, 0.0],
            _describe('initial balls, 6 numbers each: x y z (m) vx vy vz (m/s), world frame')
        ).value, dtype=float)
        self.initial_q = p(
            "initial_joint_positions",
            [0.0],
            _describe("initial joint positions, rad ([0.0]: the home keyframe)"),
        ).value
        self.safe_damping = p('safe_damping', 2.0,
                              _describe('dynamic braking on a rejected command, N m s/rad')).value
        self.command_timeout = p('command_timeout', 0.02,
                                 _describe('real time: older command -> zero torque, s')).value
        self.max_catch_up = int(p('max_catch_up', self.MAX_CATCH_UP, _describe(
            'real time: most ticks of physics one late wake-up runs through; the world pauses '
            'for the rest (counted paused_ticks; 0: no limit)')).value)
        self.wait_for = list(p('wait_for_subscribers', ['joint_states:1'],
                               _describe('lockstep start: TOPIC:COUNT subscribers to await')
                               ).value)
        self.startup_delay = p('startup_delay', 1.0,
                               _describe('lockstep start: extra wall seconds after matching')).value
        self.resend_after = p('resend_after', 3.0,
                              _describe('lockstep: wall seconds without the awaited command '
                                        'before the tick is sent again')).value
        end_time = p('end_time', 0.0,
                     _describe('lockstep: the last tick, s (0: none); the simulator holds '
                               'there, so a run of a given duration always ends at one tick')
                     ).value
        commander = p('commander', '',
                      _describe('the commander id (header.frame_id) whose torque commands are '
                                "applied; '' = the first one seen")).value
        clock_rate = p('clock_rate', 0.0,
                       _describe('/clock messages per sim second, Hz (0: every control tick)')
                       ).value
        camera_rate = p('camera_rate', 60.0,
                        _describe('camera trigger: exposure states per sim second, Hz '
                                  '(frame n at the first tick >= n / camera_rate; 0: none)')
                        ).value

        release_after = int(p('release_after_impacts', 0, _describe(
            'release a parked ball after this many paddle impacts of ball 0 (0: never)')).value)
        release_phase = float(p('release_phase', -1.0, _describe(
            'phase difference of the pair at release, periods (0 in phase, 0.5 anti-phase; '
            '< 0: drawn from the seed)')).value)
        release_position = p('release_position', [0.0, 0.6, 0.62], _describe(
            'x y z (m) where the released ball starts at rest (its apex)')).value
        release_ball = int(p('release_ball', 1, _describe('which ball slot is released')).value)
        self.release = (
            ScheduledRelease(
                release_ball, release_after, release_phase, release_position, seed=int(seed)
            )
            if release_after > 0
            else None
        )
        kicks = p('kick_schedule', Parameter.Type.DOUBLE_ARRAY, _describe(
            'velocity kicks applied in the world, 5 numbers each: ball, after its n-th paddle '
            'impact, dv x y z (m/s, world); on that rise at kick_rise_fraction of its speed '
            '(none by default)')).value
        rise_fraction = float(p('kick_rise_fraction', HALFWAY_UP, _describe(
            'a scheduled kick lands when the rising ball\'s vertical speed has fallen to this '
            'fraction of its speed after the impact (1/sqrt 2: halfway up)')).value)
        self.kicks = (KickSchedule.from_flat(list(kicks), rise_fraction=rise_fraction)
                      if kicks else None)

        if self.initial_balls.size % 6:
            raise ValueError(f'initial_balls needs 6 numbers per ball, got '
                             f'{self.initial_balls.size}')
        if control_rate <= 0 or physics_rate % control_rate:
            raise ValueError(f'physics_rate ({physics_rate}) must be a positive multiple of '
                             f'control_rate ({control_rate})')
        if clock_rate < 0 or clock_rate > control_rate:
            raise ValueError(f'clock_rate ({clock_rate}) must be in [0, control_rate '
                             f'({control_rate})] Hz; 0 publishes /clock every tick')
        if camera_rate < 0 or camera_rate > control_rate:
            raise ValueError(f'camera_rate ({camera_rate}) must be in [0, control_rate '
                             f'({control_rate})] Hz; 0 triggers no camera')
        self.steps_per_tick = int(round(physics_rate / control_rate))
        self.tick_ns = int(round(1e9 / control_rate))
        self.end_ns = (-(-sec_to_ns(end_time) // self.tick_ns) * self.tick_ns
                       if end_time > 0 and self.lockstep else None)
        self.clock_due = Schedule(clock_rate or control_rate)
        self.camera_rate = camera_rate
        self.exposure_due = (Schedule(camera_rate)
                             if camera_rate > 0 and self.EXPOSURE_TRIGGER else None)
        self.world = self.make_world(robot=robot, n_balls=int(n_balls), alpha=float(alpha),
                                     timestep=1.0 / physics_rate, seed=int(seed),
                                     arm_parameters=arm_parameters)
        self.joint_names = list(self.world.joint_names)
        self.commander = CommanderGate(commander or None)
        self._reset_scene()

        self.diag = NodeDiagnostics(self)
        # Real time has no /clock at all (a hardware driver has none either).
        self.clock_pub = (self.create_publisher(Clock, topics.CLOCK, qos.CLOCK)
                          if self.lockstep else None)
        self.diag.add_gauge('sim_time', lambda: f'{self.now_ns * 1e-9:.3f}')
        # real time: how long after its instant an exposure tick's trigger is out (the cycle's
        # own lateness, where every frame's latency starts)
        self._trigger_age = (self.diag.frame_age('trigger_sent')
                             if not self.lockstep and self.exposure_due is not None else None)
        self.joint_pub = self.create_publisher(JointState, topics.JOINT_STATES, qos.SENSOR)
        self._joint_out = JointStateOut(self.joint_names)
        self._truth_out = BallTruthOut()
        self.truth_pub = self.create_publisher(BallStateArray, topics.SIM_BALL_TRUTH, qos.SENSOR)
        self.exposure_joint_pub = self.exposure_truth_pub = None
        if self.EXPOSURE_TRIGGER:
            self.exposure_joint_pub = self.create_publisher(
                JointState, topics.SIM_EXPOSURE_JOINT_STATES, qos.SENSOR)
            self.exposure_truth_pub = self.create_publisher(
                BallStateArray, topics.SIM_EXPOSURE_BALL_TRUTH, qos.SENSOR)
        self.impact_pub = self.create_publisher(ImpactEvent, topics.SIM_IMPACTS, qos.EVENTS)
        self._command_node: Node | None = None
        # Commands are read from their CDR bytes (juggler_interfaces.cdr_views: no message
        # built per tick in Python, the cheaper take).
        if self.lockstep:   # each command advances the simulation: it must wake us
            self.create_subscription(JointTorqueCommand, topics.JOINT_TORQUE_CMD,
                                     self._on_command_bytes, qos.COMMAND, raw=True)
        else:
            # Real time: a driver reads the newest command at its cycle, so commands are taken
            # in bulk at each tick from a reader no executor spins (a helper node): no wake-up
            # per command, half the simulator's wake-ups.
            self._command_node, self._command_sub = unspun_reader(
                self, 'commands', JointTorqueCommand, topics.JOINT_TORQUE_CMD, qos.COMMAND,
                raw=True)
        self.create_service(SpawnBall, topics.SIM_SPAWN_BALL, self._spawn)
        self.create_service(PerturbBall, topics.SIM_PERTURB_BALL, self._perturb)
        self.create_service(ResetBalls, topics.SIM_RESET_BALLS, self._reset)

        self.k = 0                        # index of the tick whose command we await
        self._last_sent: dict[object, object] = {}   # publisher -> its newest tick message
        self.watchdog = CommandWatchdog(sec_to_ns(self.command_timeout), len(self.joint_names))
        self._logged_starts = self._logged_ends = 0
        if not self.lockstep:
            self.diag.add_gauge('stops', lambda: str(len(self.watchdog.stops)))
            for key, read in (('last_stop/at_s', lambda s: (s.tick_ns - self.t0_wall_ns) * 1e-9),
                              ('last_stop/since_command_taken_s', lambda s: s.since_taken_s),
                              ('last_stop/command_age_s', lambda s: s.command_age_s),
                              ('last_stop/duration_s', lambda s: s.duration_s)):
                self.diag.add_gauge(key, self._stop_gauge(read))
        self._waiting_since = time.monotonic()
        self._steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._report_intruders, clock=self._steady)
        self.t0_wall_ns = 0                # real time: the wall-clock instant of tick 0
        self.pacer: TickPacer | None = None
        self._start_timer = self.create_timer(0.05, self._try_start, clock=self._steady)
        if self.lockstep:
            self.create_timer(2.0, self._stall_watchdog, clock=self._steady)
        self.get_logger().info(
            f'{robot} at {control_rate:g} Hz control / {physics_rate:g} Hz physics, '
            f'{"lockstep" if self.lockstep else "real time"}, '
            f'{self.initial_balls.size // 6} ball(s), restitution {alpha}')

    # --- the world (a subclass's) --------------------------------------------------------
    def make_world(self, robot: str, n_balls: int, alpha: float, timestep: float, seed: int,
                   arm_parameters: str):
        """The simulated arm and balls (``SimWorld``'s interface)."""
        raise NotImplementedError

    def tick_messages(self) -> list[tuple[object, object]]:
        """(publisher, message) pairs to send with the current tick (and to resend in a
        stall), besides the joint state, the truth and the exposure trigger."""
        return []

    def may_pause(self) -> bool:
        """Whether the world may pause now (real time, ``max_catch_up``)."""
        return True

    def tick_publishers(self) -> list[object]:
        """The publishers of :meth:`tick_messages` (the lockstep start waits for their
        readers)."""
        return []

    # --- scene --------------------------------------------------------------------------
    def _park_all(self) -> None:
        for i in range(self.world.n_balls):
            self.world.park_ball(i)

    def _reset_scene(self) -> None:
        """Arm at its initial pose at rest, the initial balls in play, the other slots parked."""
        self._park_all()
        given = len(self.initial_q) == len(self.joint_names)
        self.world.set_arm_state(np.asarray(self.initial_q if given else self.world.robot.home_q,
                                            float))
        balls = self.initial_balls.reshape(-1, 6)
        if len(balls) > self.world.n_balls:
            raise ValueError(f'initial_balls lists {len(balls)} balls but ball_count is '
                             f'{self.world.n_balls}')
        for i, ball in enumerate(balls):
            self.world.spawn_ball(i, ball[:3], ball[3:])

    @property
    def now_ns(self) -> int:
        """Time since tick 0 (the simulation's own time; lockstep: the sim time)."""
        return self.k * self.tick_ns

    @property
    def stamp_ns(self) -> int:
        """The stamp of the current tick: sim time in lockstep, the wall clock in real time."""
        return self.t0_wall_ns + self.now_ns

    # --- lockstep -----------------------------------------------------------------------
    def _try_start(self) -> None:
        for item in self.wait_for:
            topic, _, count = item.rpartition(':')
            if self.count_subscribers(topic) < int(count):
                return
        if not self._tick_writers_matched():
            return
        if not hasattr(self, '_matched_at'):
            self._matched_at = time.monotonic()
        if time.monotonic() - self._matched_at < self.startup_delay:
            return
        self._start_timer.cancel()
        if not self.lockstep:
            self._start_realtime()
            return
        self.get_logger().info('all subscribers matched: starting lockstep')
        self._publish_tick()

    def _tick_writers_matched(self) -> bool:
        """Whether each tick publisher's writer has matched every reader the graph shows.

        The graph (``count_subscribers``) lists a subscription as soon as its node announces
        it; a message published before *this writer* has matched that reader is lost to it
        with volatile QoS. A reliable writer delivers (and repairs) every sample it wrote after
        matching, so once the matched counts reach the graph's counts nothing is lost to
        discovery. Bounded by ``MATCH_WAIT_S`` of waiting (a reader that can never match,
        incompatible QoS say, must not hold the start for ever: the resend covers it).
        """
        if not hasattr(self, '_gate_since'):
            self._gate_since = time.monotonic()
        pubs = [self.clock_pub, self.joint_pub, self.truth_pub, self.exposure_joint_pub,
                self.exposure_truth_pub, self.impact_pub] + self.tick_publishers()
        short = [pub.topic_name for pub in pubs if pub is not None     # none: not published
                 and pub.get_subscription_count() < self.count_subscribers(pub.topic_name)]
        if short and time.monotonic() - self._gate_since < MATCH_WAIT_S:
            return False
        if short:
            self.get_logger().warn(f'lockstep start: writers of {short} have not matched every '
                                   f'reader in the graph after {MATCH_WAIT_S:g} s; '
                                   'starting anyway')
        return True

    def _stall_watchdog(self) -> None:
        """Warn about a stalled lockstep tick, and send the newest message of each topic again.

        A message published before its reader had matched (discovery still going on at the
        start: the start gate sees subscriptions in the graph, not which writers matched them)
        is lost for good with volatile QoS, and the chain would wait for it for ever (seen: the
        camera trigger of t = 0, a run stalled at t = 2 ms). Re-sending the newest joint state,
        truth, clock and exposure trigger is harmless: each node takes a stamp once and counts a
        repeat (the stereo processor as a late frame, the observer as an out-of-order one).
        """
        waited = time.monotonic() - self._waiting_since
        if not self._start_timer.is_canceled() or waited < self.resend_after or self._ended:
            return
        self.get_logger().warn(
            f'lockstep: waiting {waited:.0f} s for {topics.JOINT_TORQUE_CMD} stamped '
            f'{self.now_ns * 1e-9:.3f} s; sending the newest message of each topic again',
            throttle_duration_sec=10.0)
        self.diag.count('ticks_resent')
        for pub, msg in self._last_sent.items():
            pub.publish(msg)

    def _on_command_bytes(self, data: bytes) -> None:
        msg = view_or_reject(JointTorqueCommandView, data, self.diag, 'bad_command')
        if msg is not None:
            self._on_command(msg)

    def _on_command(self, msg: JointTorqueCommand | JointTorqueCommandView) -> None:
        stamp = to_ns(msg.header.stamp)
        if not self.commander.admit(msg.header.frame_id):
            self.diag.reject('second_commander', f'command from {msg.header.frame_id!r} '
                             f'refused: the commander is {self.commander.commander!r}')
            return
        self.diag.count('commands')
        try:
            tau = conv.efforts_from_msg(msg, self.joint_names)
        except ValueError as exc:
            self.diag.reject('bad_command', f'{exc}; applying dynamic braking')
            tau = None
        if not self.lockstep:
            self.watchdog.take(stamp, tau if tau is not None else self._braking(), time.time_ns())
            return
        if stamp < self.now_ns:
            self.diag.reject('late_command', f'command stamped {stamp * 1e-9:.4f} s arrived '
                             f'after that tick; expected {self.now_ns * 1e-9:.4f} s')
            return
        if self._ended:
            self.diag.count('commands_after_end')
            return
        if stamp > self.now_ns:
            self.diag.reject('future_command', f'command stamped {stamp * 1e-9:.4f} s but the '
                             f'simulator is at {self.now_ns * 1e-9:.4f} s')
            return
        self._advance(tau if tau is not None else self._braking())

    @property
    def _ended(self) -> bool:
        return self.end_ns is not None and self.now_ns >= self.end_ns

    def _report_intruders(self) -> None:
        report_intruders(self, self.commander, self.diag.counts, topics.JOINT_TORQUE_CMD)

    def _braking(self) -> np.ndarray:
        return -self.safe_damping * self.world.joint_state().qd

    def _step_world(self, tau: np.ndarray) -> list[Impact]:
        """One tick of physics; a scheduled kick lands before the first physics step that
        starts at or after its time (exact to one physics step, inside the tick)."""
        n = self.steps_per_tick
        if self.kicks is None:
            return self.world.step(tau, n)
        step_s = self.tick_ns / n * 1e-9
        impacts: list[Impact] = []
        done = 0
        while done < n:
            t = self.now_ns * 1e-9 + done * step_s
            due = self.kicks.next_time()
            # the physics steps that start before the next kick (all that are left if none)
            todo = n - done if due is None else min(
                n - done, max(0, math.ceil((due - t) / step_s - 1e-6)))
            if todo == 0:
                self._kick(self.kicks.pending.pop(0), t)
                continue
            events = self.world.step(tau, todo)
            for e in events:      # an impact times the kicks that follow it
                self.kicks.on_impact(int(e.ball_id), e.body, float(e.time),
                                     float(e.ball_velocity_after[2]))
            impacts += events
            done += todo
        return impacts

    def _kick(self, s: ScheduledKick, t: float) -> None:
        try:
            self.world.perturb_ball(s.kick.ball_id, np.asarray(s.kick.delta_velocity))
        except ValueError as exc:          # the ball is parked (lost and not respawned)
            self.diag.count('kicks_refused')
            self.get_logger().warning(f'kick of ball {s.kick.ball_id} at t = {t:.3f} s '
                                      f'refused: {exc}')
            return
        self.diag.count('kicks_applied')
        self.get_logger().info(f'kicked ball {s.kick.ball_id} by {s.kick.delta_velocity} m/s at '
                               f't = {t:.3f} s (scheduled {s.time:.4f} s, after its paddle '
                               f'impact {s.kick.after_impacts})')

    def _advance(self, tau: np.ndarray) -> None:
        impacts = self._step_world(tau)
        self.k += 1
        if self.release is not None:
            self._release(impacts)
        self._waiting_since = time.monotonic()
        self._publish_impacts(impacts)
        self._publish_tick()

    def _release(self, impacts: list[Impact]) -> None:
        r = self.release
        for e in impacts:
            r.on_impact(int(e.ball_id), e.body, float(e.time), float(e.ball_velocity_after[2]))
        if r.due(self.now_ns * 1e-9):
            self.world.spawn_ball(r.ball_id, r.position, np.zeros(3))
            self.diag.count('balls_released')
            self.get_logger().info(f'released ball {r.ball_id} at t = {self.now_ns * 1e-9:.3f} s, '
                                   f'phase difference {r.phase_difference:.3f} period')

    # --- real time ----------------------------------------------------------------------
    def _start_realtime(self) -> None:
        # Both clocks read together: the wall clock stamps, the steady clock paces; and the
        # timer started at once, so it wakes just after each tick's instant (its phase is its
        # creation's: the log line and tick 0's first publish before it cost ~2 ms, and every
        # tick went out that much after its stamp, ahead of every frame's latency).
        self.t0_wall_ns = self.get_clock().now().nanoseconds
        self.pacer = TickPacer(self.tick_ns, time.monotonic_ns())
        self.create_timer(self.tick_ns * 1e-9, self._realtime_tick, clock=self._steady)
        self._publish_tick()
        self.get_logger().info(f'all subscribers matched: starting real time, tick 0 at '
                               f'{self.t0_wall_ns * 1e-9:.3f} s (wall clock)')

    def _realtime_torque(self, wall_ns: int) -> np.ndarray:
        """The torque of the period starting at the current tick: the newest fresh command."""
        if self.watchdog.newest is None:
            self.diag.count('no_command_zero_torque')
        elif not self.watchdog.fresh(self.stamp_ns):
            self.diag.count('stale_command_zero_torque')
        return self.watchdog.torque(self.stamp_ns, wall_ns)

    def _stop_gauge(self, read: Callable[[Stop], float | None]) -> Callable[[], str]:
        def gauge() -> str:
            stop = self.watchdog.last_stop
            value = None if stop is None else read(stop)
            return '' if value is None else f'{value:.4f}'
        return gauge

    def _log_stops(self) -> None:
        """One line when a stop starts and one when it ends (a fresh command), in order."""
        stops = self.watchdog.stops
        for i in range(self._logged_ends, len(stops)):
            stop = stops[i]
            if i >= self._logged_starts:
                self.get_logger().warn(self._stop_text(stop))
                self._logged_starts = i + 1
            if stop.resumed_tick_ns is None:
                break
            self.get_logger().info(
                f'resumed at t = {(stop.resumed_tick_ns - self.t0_wall_ns) * 1e-9:.3f} s: '
                f'zero torque for {stop.duration_s:.3f} s')
            self._logged_ends = i + 1

    def _stop_text(self, stop: Stop) -> str:
        return (f'zero torque from t = {(stop.tick_ns - self.t0_wall_ns) * 1e-9:.3f} s: '
                f'{stop.since_taken_s * 1e3:.1f} ms after taking the last command, which was '
                f'{stop.command_age_s * 1e3:.1f} ms old at that tick (command_timeout '
                f'{self.command_timeout * 1e3:g} ms)')

    def _take_commands(self) -> None:
        """Every command received since the last tick, in order (the newest wins)."""
        for data in take_pending(self._command_sub):
            self._on_command_bytes(data)

    def _realtime_tick(self) -> None:
        ticks, missed = self.pacer.serve(time.monotonic_ns())
        if ticks == 0:
            return
        if self.max_catch_up and ticks > self.max_catch_up and self.may_pause():
            # A world whose physics costs more than the wall time it covers (a numpy world on a
            # loaded machine) would fall further behind at each wake-up and never publish
            # again; instead it pauses: tick 0's instant moves on by the ticks not run, so
            # every stamp stays the wall-clock instant its content is for.
            paused = ticks - self.max_catch_up
            self.pacer.start_ns += paused * self.tick_ns
            self.pacer.served -= paused
            self.t0_wall_ns += paused * self.tick_ns
            self.diag.count('paused_ticks', paused)
            ticks, missed = self.max_catch_up, self.max_catch_up - 1
        self._take_commands()
        impacts: list[Impact] = []
        wall_ns = time.time_ns()
        for _ in range(ticks):   # the world does not wait: physics runs through missed ticks
            impacts += self._step_world(self._realtime_torque(wall_ns))
            self.k += 1
        if self.watchdog.stops:
            self._log_stops()
        self.diag.count('cycles')
        if missed:
            self.diag.count('missed_cycles', missed)
        self._publish_impacts(impacts)
        self._publish_tick()

    # --- publishing ---------------------------------------------------------------------
    def _publish_tick(self) -> None:
        t = self.stamp_ns
        js = self.world.joint_state()
        truth = self.world.ball_states()
        active = np.flatnonzero(truth.active)
        # The two control-rate messages are refilled each tick (a built one costs ~5x more,
        # docs/results.md issue 11); _last_sent keeps them for a stall's resend, which sends
        # the current tick's, so that is still the newest of each topic.
        joints = self._joint_out.fill(t, js.q, js.qd, js.tau)
        balls = self._truth_out.fill(t, active, truth.positions[active],
                                     truth.velocities[active])
        out = []
        trigger = self.exposure_due is not None and self.exposure_due.take(self.now_ns)
        if trigger:
            # First, both built before either is sent: the camera renders once it has the two,
            # and a frame's latency starts here (the torque loop's joint state follows within
            # ~0.1 ms). Built, not refilled: _last_sent must keep the exposure instant's state.
            out += [(self.exposure_joint_pub,
                     conv.joint_state(t, self.joint_names, js.q, js.qd, js.tau)),
                    (self.exposure_truth_pub, conv.ball_state_array(
                        t, [conv.Ball(i, truth.positions[i], truth.velocities[i])
                            for i in active]))]
        if self.lockstep and (self.clock_due.take(self.now_ns) or self._ended):
            out.append((self.clock_pub, Clock(clock=from_ns(t))))
        out += [(self.joint_pub, joints), (self.truth_pub, balls)]
        out += self.tick_messages()
        for pub, msg in out:
            pub.publish(msg)
            self._last_sent[pub] = msg
            if trigger and self._trigger_age is not None and pub is self.exposure_truth_pub:
                self._trigger_age.at(self.get_clock().now().nanoseconds, t)

    def _publish_impacts(self, impacts: list[Impact]) -> None:
        for e in impacts:
            self.impact_pub.publish(ImpactEvent(
                header=conv.header(self.t0_wall_ns + sec_to_ns(e.time)), ball_id=int(e.ball_id),
                body=e.body, position=conv.point(e.point),
                ball_velocity_before=conv.vector3(e.ball_velocity_before),
                ball_velocity_after=conv.vector3(e.ball_velocity_after),
                body_velocity=conv.vector3(e.body_velocity), normal=conv.vector3(e.normal)))
            self.diag.count(f'impacts/{e.body}')

    def destroy_node(self) -> None:
        if self._command_node is not None:
            self._command_node.destroy_node()
        super().destroy_node()

    # --- services -----------------------------------------------------------------------
    def _spawn(self, req: SpawnBall.Request, res: SpawnBall.Response) -> SpawnBall.Response:
        try:
            ball_id = req.id
            if ball_id < 0:
                free = np.flatnonzero(~self.world.ball_states().active)
                if free.size == 0:
                    raise ValueError(f'all {self.world.n_balls} ball slots are in play '
                                     f'(raise ball_count)')
                ball_id = int(free[0])
            self.world.spawn_ball(ball_id, conv.xyz(req.position), conv.xyz(req.velocity))
            res.id, res.success, res.message = ball_id, True, f'ball {ball_id} spawned'
        except ValueError as exc:
            res.success, res.message = False, str(exc)
        return res

    def _perturb(self, req: PerturbBall.Request, res: PerturbBall.Response
                 ) -> PerturbBall.Response:
        try:
            self.world.perturb_ball(req.id, conv.xyz(req.delta_velocity))
            res.success, res.message = (
                True,
                f"ball {req.id} kicked by {conv.xyz(req.delta_velocity)} m/s",
            )
        except ValueError as exc:
            res.success, res.message = False, str(exc)
        return res

    def _reset(self, req: ResetBalls.Request, res: ResetBalls.Response) -> ResetBalls.Response:
        if req.respawn:
            self._reset_scene()
        else:
            self._park_all()
        res.success, res.message = True, 'balls reset'
        return res
