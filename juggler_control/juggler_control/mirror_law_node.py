"""mirror_law: the spatial mirror law, eq. (14), as a node.

Subscribes ``ball/states`` (the observer's estimate, never ground truth; a BallStateTrajectory
per camera frame) and publishes ``joint_reference`` (a JointReferenceTrajectory: q, qd, qdd for
each of its ticks, one message per frame). The reference for t + reference_delay is computed from
the ball state stamped t, predicted forward along the flight model: the law runs one period ahead
of the torque loop, so the two run in parallel (docs/architecture.md).

Each trajectory taken is answered with one (the observer sends a burst's first ticks ahead of
the rest, so the controller's next tick need not wait for the whole burst); ``first_points`` > 0
splits a burst that comes whole the same way (juggler_interfaces.burst_sending).
Real time: the trajectories queued when one is taken are taken with it, and only the newest
burst (its parts) is computed (juggler_interfaces.pending.take_newest_burst); the older ones are
superseded (counted ``stale_states_skipped``), and so are its states whose reference time is
already past when it is taken (``past_states_skipped``).

Set points ``apex_height`` (m, world z of the ball centre at the apex) and ``apex_position``
([x, y] m) can be changed while juggling (``ros2 param set`` or a parameter event). With no ball
tracked the paddle waits level under the apex position.

Two balls (sec. 3.3): with ``second_apex_position`` set, a second tracked ball gets that set point
(same apex height: equal flight times) and the reference is the two-juggle law m_II of eq. (15)
with phase regulation (``phase_gain``, 0 = the pure eqs. 15-16 law;
:mod:`juggler_control.two_juggle`). Each track id keeps its set point
(:mod:`juggler_control.juggle_slots`); a ball that falls past the paddle or leaves reach is let go
and the other juggled as a one-juggle, which /diagnostics says (``mode``, ``let_go/<id>``).

Apex trim (:mod:`juggler_control.apex_trim`): each set point's law aims at the set point plus an
integral of the apex errors the observer's states showed (``apex_trim_gain``, 0 = off), which
removes the constant bias of the real impact from the ideal one of eq. (14); ``apex_trim/<slot>``
on /diagnostics is the offset (mm).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from juggler_control.apex_trim import ApexTrim
from juggler_control.impact_model import predict_ball
from juggler_control.juggle_slots import JuggleSlots
from juggler_control.mirror_law import MirrorLaw, MirrorLawGains
from juggler_control.two_juggle import PhaseRegulation, SwitchGains, TwoJuggleLaw, impact_height
from juggler_description.buehgler_kinematics import inverse_kinematics, load_arm_datasheet
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.burst_sending import first_points_parameter, send_first_ahead
from juggler_interfaces.cdr_views import BallStateTrajectoryView, view_or_reject
from juggler_interfaces.cdr_writers import JointReferenceTrajectoryWriter
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.pending import ticks_to_compute
from juggler_interfaces.stamps import sec_to_ns, to_ns
from juggler_msgs.msg import (
    BallState,
    BallStateArray,
    BallStateTrajectory,
    JointReferenceTrajectory,
)

_GAIN_NAMES = ('kappa0', 'kappa1', 'kappa00', 'kappa01', 'kappa10', 'kappa11')
_TWO_BALL_NAMES = ('second_apex_position', 'phase_gain', 'phase_max_trim', 'switch_ka', 'switch_kb',
                   'switch_kc', 'switch_min_gap')
_TRIM_NAMES = ('apex_trim_gain', 'apex_trim_gate', 'apex_trim_max')


class MirrorLawNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('mirror_law', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('one reference per ball-state tick')).value
        datasheet = p('datasheet', '', _d('arm datasheet YAML ("" = packaged Buehgler)')).value
        self.delay_ns = sec_to_ns(p('reference_delay', 0.002,
                                    _d('lead of the reference over the ball state, s')).value)
        self.first_points = first_points_parameter(self)
        p('apex_height', 0.6, _d('world z of the ball centre at the apex, m'))
        p('apex_position', [0.0, 0.45], _d('[x, y] of the apex in the annulus, m'))
        defaults = MirrorLawGains()
        for name in _GAIN_NAMES:
            p(name, float(getattr(defaults, name)), _d(f'eq. (14) gain {name}'))
        p(
            "second_apex_position",
            [0.0],
            _d("[x, y] of the second ball's apex, m ([0.0] = one ball)"),
        )
        p('phase_gain', PhaseRegulation().gain, _d('phase regulation gain c (0 = pure eqs. 15-16)'))
        p(
            "phase_max_trim",
            PhaseRegulation().max_trim,
            _d("largest relative energy trim of a ball"),
        )
        for name in ('ka', 'kb', 'kc'):
            p(
                f"switch_{name}",
                float(getattr(SwitchGains(), name)),
                _d(f"urgency sigma shape {name}"),
            )
        p('switch_min_gap', SwitchGains().min_gap, _d(
            'impacts of the two balls predicted closer than this are struck with one pose blended '
            'toward the mean of their laws, s (0 = eq. 16 alone)'))
        trim = ApexTrim()
        p('apex_trim_gain', trim.gain, _d('apex trim gain k of (T1) per flight (0 = off)'))
        p('apex_trim_gate', trim.gate, _d('apex errors larger than this are not integrated, m'))
        p('apex_trim_max', trim.max_trim, _d('largest apex trim per axis, m'))
        sheet = load_arm_datasheet(datasheet or None)
        self.geometry = sheet.geometry
        self.joint_names = list(sheet.joints.names)
        self.law = self._make_law({})
        self.two_law = self._make_two_law({})
        self.slots = self._make_slots()
        self.trims = self._make_trims({})
        self.previous: dict[int, np.ndarray] = {}   # track id -> its state of the tick before
        self._aim()
        self.mode = ''
        self.add_on_set_parameters_callback(self._on_parameters)

        self.newest = -1      # stamp of the newest ball states taken
        self.max_lead_ns = sec_to_ns(p('max_stamp_lead', 2.0, _d(
            'ball states stamped further ahead of this node\'s clock are refused, s')).value)
        self.diag = NodeDiagnostics(self)
        self.diag.add_gauge('mode', lambda: self.mode)
        for slot in range(2):
            self.diag.add_gauge(f'apex_trim/{slot}', lambda slot=slot: self._trim_text(slot))
        # real time: where the frames' latency accumulates (in, and out with the reference)
        self.ages = (None if self.lockstep else
                     (self.diag.frame_age('ball_states'), self.diag.frame_age('published')))
        self.ref_pub = self.create_publisher(JointReferenceTrajectory, topics.JOINT_REFERENCE,
                                             qos.COMMAND)
        # each burst written as its CDR bytes (juggler_interfaces.cdr_writers)
        self._ref_out = JointReferenceTrajectoryWriter(self.joint_names)
        # read from their CDR bytes (juggler_interfaces.cdr_views: no message built per state)
        self._balls_sub = self.create_subscription(BallStateTrajectory, topics.BALL_STATES,
                                                   self._on_states, qos.SENSOR, raw=True)

    # --- set points ---------------------------------------------------------------------
    def _make_law(self, changed: dict[str, object]) -> MirrorLaw:
        def get(name: str):
            return changed[name] if name in changed else self.get_parameter(name).value
        apex_position = tuple(float(v) for v in get('apex_position'))
        if len(apex_position) != 2:
            raise ValueError(f'apex_position needs [x, y], got {list(apex_position)}')
        gains = MirrorLawGains(**{n: float(get(n)) for n in _GAIN_NAMES})
        return MirrorLaw(apex_height=float(get('apex_height')), apex_position=apex_position,
                         gains=gains, geom=self.geometry)

    def _make_two_law(self, changed: dict[str, object]) -> TwoJuggleLaw | None:
        def get(name: str):
            return changed[name] if name in changed else self.get_parameter(name).value
        second = tuple(float(v) for v in get('second_apex_position'))
        if len(second) == 1:
            return None
        if len(second) != 2:
            raise ValueError(
                f"second_apex_position needs [x, y] (or [0.0] for one ball), got {list(second)}"
            )
        one = self._make_law(changed)
        laws = (one, MirrorLaw(apex_height=one.apex_height, apex_position=second, gains=one.gains,
                               geom=self.geometry))
        return TwoJuggleLaw(
            laws=laws,
            switch_gains=SwitchGains(
                ka=float(get("switch_ka")), kb=float(get("switch_kb")), kc=float(get("switch_kc")),
                min_gap=float(get("switch_min_gap")),
            ),
            regulation=PhaseRegulation(
                gain=float(get("phase_gain")), max_trim=float(get("phase_max_trim"))
            ),
        )

    def _make_slots(self) -> JuggleSlots:
        laws = (self.law,) if self.two_law is None else self.two_law.laws
        old = getattr(self, 'slots', None)
        slots = JuggleSlots(
            [tuple(law.apex_position) for law in laws], impact_height(self.geometry)
        )
        if old is not None and len(old.apex_positions) == len(slots.apex_positions):
            slots.slot_of, slots.let_go = old.slot_of, old.let_go
        return slots

    def _make_trims(self, changed: dict[str, object]) -> list[ApexTrim]:
        """One trim per set point; a set point's learnt offset is kept across changes (the bias
        is a property of the rig, nearly the same over the annulus)."""
        def get(name: str):
            return changed[name] if name in changed else self.get_parameter(name).value
        old = getattr(self, 'trims', [])
        trims = []
        for slot in range(len(self.slots.apex_positions)):
            trim = ApexTrim(gain=float(get('apex_trim_gain')), gate=float(get('apex_trim_gate')),
                            max_trim=float(get('apex_trim_max')))
            if slot < len(old):
                trim.offset, trim.flights, trim.gated = old[slot].offset, old[slot].flights, \
                    old[slot].gated
            trims.append(trim)
        return trims

    def _set_point_laws(self) -> tuple[MirrorLaw, ...]:
        return (self.law,) if self.two_law is None else self.two_law.laws

    def _aim(self) -> None:
        """The laws the reference comes from: each set point's law aimed at set point + trim."""
        aimed = []
        for law, trim in zip(self._set_point_laws(), self.trims):
            x, y, z = trim.aim([*law.apex_position, law.apex_height])
            aimed.append(MirrorLaw(apex_height=z, apex_position=(x, y), gains=law.gains,
                                   geom=self.geometry))
        self.aimed = tuple(aimed)
        self.aimed_two = (None if self.two_law is None
                          else replace(self.two_law, laws=self.aimed))

    def _learn(self, in_play: dict[int, int], states: dict[int, np.ndarray]) -> None:
        """(T1) for each ball in play that passed its apex since the tick before."""
        moved = False
        for slot, tid in in_play.items():
            if tid not in self.previous:
                continue
            law = self._set_point_laws()[slot]
            before = self.trims[slot].gated
            if self.trims[slot].update([*law.apex_position, law.apex_height],
                                       self.previous[tid], states[tid]) is not None:
                moved = True
                self.diag.count('apex_trim_flights')
            elif self.trims[slot].gated > before:
                self.diag.count('apex_trim_gated')
        self.previous = states
        if moved:
            self._aim()

    def _trim_text(self, slot: int) -> str:
        if slot >= len(self.trims):
            return '-'
        u = self.trims[slot].offset * 1e3
        return f'{u[0]:+.1f} {u[1]:+.1f} {u[2]:+.1f} mm ({self.trims[slot].flights} flights)'

    def _on_parameters(self, params: list[Parameter]) -> SetParametersResult:
        watched = {'apex_height', 'apex_position', *_GAIN_NAMES, *_TWO_BALL_NAMES, *_TRIM_NAMES}
        changed = {p.name: p.value for p in params if p.name in watched}
        if not changed:
            return SetParametersResult(successful=True)
        try:
            law, two_law = self._make_law(changed), self._make_two_law(changed)
            self.law, self.two_law = law, two_law
            self.slots = self._make_slots()
            self.trims = self._make_trims(changed)
            self._aim()
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.get_logger().info(f'set point now apex {self.law.apex_height:.3f} m at '
                               f'{self.law.apex_position}')
        return SetParametersResult(successful=True)

    # --- the law ------------------------------------------------------------------------
    def ready_pose(self) -> np.ndarray:
        """Level paddle whose surface is under the apex position (where the first ball falls)."""
        x, y = self.law.apex_position
        q1, q2, _ = inverse_kinematics(np.array([x, y, self.geometry.dg]), 0.0, self.geometry)
        return np.array([q1, q2, 0.0])

    def _on_states(self, data: bytes | BallStateTrajectory) -> None:
        msg = data if not isinstance(data, bytes) else \
            view_or_reject(BallStateTrajectoryView, data, self.diag, 'bad_ball_states')
        if msg is None:
            return
        # Real time: only the newest burst's references (a later frame's burst supersedes the
        # states of the same ticks, and the ticks before it are past): a backlog left by a busy
        # moment is skipped, not worked through. Lockstep: every tick's state, in order.
        # One clock read per burst (rclpy's now() costs tens of microseconds).
        now = self.get_clock().now().nanoseconds
        ticks = ticks_to_compute(self._balls_sub, msg, self.diag, self.lockstep, now,
                                 self.delay_ns)
        send_first_ahead((self._on_balls(m, now) for m in ticks), self._send, self.first_points)

    def _send(self, points: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, int]]) -> None:
        self.ref_pub.publish(self._ref_out(points))
        exposure = max(point[4] for point in points)
        if self.ages is not None and self.ages[1].is_new(exposure):
            self.ages[1].at(self.get_clock().now().nanoseconds, exposure)

    def _on_balls(self, msg: BallStateArray, now: int
                  ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, int] | None:
        """The reference point (stamp, q, qd, qdd, source exposure) from one tick's states, or
        None when they are refused (counted)."""
        stamp = to_ns(msg.header.stamp)
        lead = stamp - now
        # lockstep: one state per tick, in order (real time may replace a tick's state)
        old = self.lockstep and stamp <= self.newest
        if old or lead > self.max_lead_ns:
            self.diag.reject('old_ball_states' if old else 'future_ball_states',
                             f'ball states stamped {stamp * 1e-9:.4f} s; expected after '
                             f'{self.newest * 1e-9:.4f} s and at most '
                             f'{self.max_lead_ns * 1e-9:g} s ahead of the clock')
            return None
        try:
            balls = conv.balls_from_msg(msg)
        except ValueError as exc:
            self.diag.reject('bad_ball_states', str(exc))
            return None
        self.newest = stamp
        dt = self.delay_ns * 1e-9
        states = {b.id: predict_ball(np.concatenate([b.position, b.velocity]), dt)
                  for b in balls if b.status != BallState.STATUS_LOST}
        in_play, newly_let_go = self.slots.assign(states, stamp * 1e-9)
        for tid, why in newly_let_go:
            self.diag.count('balls_let_go')
            self.diag.add_gauge(f'let_go/{tid}', lambda why=why: why)
            self.get_logger().warning(f'ball {tid} let go: {why}')
        self._set_mode(in_play)
        self._learn(in_play, states)
        # the frame behind the reference (latency is measured from it): the newest of the balls used
        exposure = max(
            (b.last_measurement_ns for b in balls if b.id in in_play.values()), default=0
        )
        if self.ages is not None and self.ages[0].is_new(exposure):
            self.ages[0].at(now, exposure)
        if in_play:
            try:
                q, qd, qdd = self._reference(in_play, states)
                if not np.isfinite(np.concatenate((q, qd, qdd))).all():
                    raise ValueError(f'mirror law gave {q}, {qd}, {qdd}')
            except ValueError as exc:   # e.g. a ball the paddle cannot reach (eq. 6 has no root)
                self.diag.reject('law_failed', f'{exc} for ball states '
                                 f'{ {k: w.round(3).tolist() for k, w in states.items()} }; '
                                 f'holding the ready pose')
                q, qd, qdd = self.ready_pose(), np.zeros(3), np.zeros(3)
            self.diag.count('references_tracking')
            if len(in_play) == 2:
                self.diag.count('references_two_juggle')
        else:
            q, qd, qdd = self.ready_pose(), np.zeros(3), np.zeros(3)
            self.diag.count('references_waiting')
        return stamp + self.delay_ns, q, qd, qdd, exposure


    def _reference(self, in_play: dict[int, int], states: dict[int, np.ndarray]):
        """m_II of eq. (15) for two balls in play, else the one-juggle of the ball's own set
        point."""
        if len(in_play) == 2:
            return self.aimed_two.reference(states[in_play[0]], states[in_play[1]])
        (slot, tid), = in_play.items()
        return self.aimed[slot].reference(states[tid])

    def _set_mode(self, in_play: dict[int, int]) -> None:
        if not in_play:
            mode = 'waiting'
        elif len(in_play) == 2:
            mode = f'two_juggle (balls {in_play[0]}, {in_play[1]})'
        else:
            (slot, tid), = in_play.items()
            mode = f'one_juggle (ball {tid} at set point {slot})'
        if mode != self.mode:
            if self.mode:
                self.get_logger().info(f'now {mode} (was {self.mode})')
            self.mode = mode


NODE_CLASS = MirrorLawNode


def main(args: list[str] | None = None) -> None:
    run_node(MirrorLawNode, args)


if __name__ == '__main__':
    main()
