"""wall_law: the wall-juggling law of Nakashima, Kobayashi & Hayakawa (eqs. 11-29) as a node.

Subscribes ``ball/states`` (the observer's estimate, never ground truth; a BallStateTrajectory
per camera frame, read from its CDR bytes) and publishes ``joint_reference`` (a
JointReferenceTrajectory: q, qd, qdd of joint1 joint2 joint3 joint5 joint6 for each of its ticks;
J4 is locked), one message per frame. The reference for t + reference_delay is computed from the
ball state stamped t, predicted forward along the flight model: the law runs one period ahead of
the torque loop (as mirror_law). Each point's ``source_exposure`` is the newest frame behind the
ball it follows (zero while waiting), from which the exposure-to-torque latency is measured.

Everything else is the core's (juggler_control.wall_reference): prediction eqs. (27)-(29), the
racket position of eq. (11) with the ball radius and the racket-surface offset, the orientation of
eqs. (15)-(26) with the paddle/wall phase latch (wall phase once an apex exceeds wall_start_apex),
the height loop on k_h (apex_height; <= 0 gives the paper's constant k_h), the once-per-flight jumps
of x_hat and the orientation ramped over ramp_time, and eq. (3) inverted (IK, qd = J^-1 xd,
qdd = J^-1 (xdd - Jdot qd)). With no ball tracked the racket waits level under (x_bd, y_bd).
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node

from juggler_control.impact_model import predict_ball
from juggler_control.racket_reference import JointReference as JointRef
from juggler_control.wall_law import WallLaw, WallLawParams
from juggler_control.wall_reference import ReferenceConfig, WallReference
from juggler_description.wall_arm_kinematics import load_wall_arm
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

#: node parameter -> (WallLawParams field, description); defaults are the paper's (sec. 5)
LAW_PARAMETERS = {
    'x_bd': ('x_bd', 'target hit point x, m (eq. 19)'),
    'y_bd': ('y_bd', 'target hit point y, m (eq. 26)'),
    'p_h': ('p_h', 'hitting plane height, m (eq. 11)'),
    'k_yp': ('k_yp', 'eq. (26) gain on y_b - y_bd, rad/m'),
    'k_ytheta': ('k_ytheta', 'eq. (26) gain on the incident angle, rad/rad'),
    'k_h': ('k_h', 'mirror gain k_h of eq. (11) (constant without the height loop)'),
    'theta_ry_bar': ('theta_ry_bar', 'linearisation point of eqs. (16)-(17), rad'),
    'restitution': ('e', 'ball-racket restitution e (eq. 12)'),
    'wall_restitution': ('e_w', 'ball-wall restitution e_w (eq. 15)'),
    'wall_distance': ('l', 'wall plane x = l, m'),
    'ball_radius': ('ball_radius', 'ball radius, m (wall met at l - r, racket offset)'),
    'wall_start_apex': ('wall_start_apex', 'wall phase once an apex exceeds this, m (sec. 5)'),
    'k_h_min': ('k_h_min', 'height loop: lowest k_h'),
    'k_h_max': ('k_h_max', 'height loop: highest k_h'),
    'theta_limit': ('theta_limit', 'largest racket tilt, rad'),
}
REFERENCE_PARAMETERS = {
    'ramp_time': 'once-per-flight jumps of x_hat and the orientation ramp over this, s',
    'new_flight_jump': 'predicted time to the hit growing by more than this = a new flight, s',
    'workspace': 'half side of the (x, y) box around (x_bd, y_bd) for the racket, m',
    'z_min': 'lowest racket centre, m',
    'lost_below': 'a falling ball this far under p_h is lost (ready pose), m',
}


class WallLawNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('wall_law', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('one reference per ball-state tick')).value
        datasheet = p('datasheet', '', _d('wall-arm datasheet YAML ("" = packaged)')).value
        self.delay_ns = sec_to_ns(p('reference_delay', 0.002,
                                    _d('lead of the reference over the ball state, s')).value)
        self.first_points = first_points_parameter(self)
        paper = WallLawParams(ball_radius=0.02)
        law = {field: float(p(name, float(getattr(paper, field)), _d(text)).value)
               for name, (field, text) in LAW_PARAMETERS.items()}
        apex = float(
            p(
                "apex_height",
                float(paper.apex_height),
                _d("height loop: apex of the ball centre, m (<= 0: constant k_h, the paper)"),
            ).value
        )
        shaping = ReferenceConfig()
        ref = {name: float(p(name, float(getattr(shaping, name)), _d(text)).value)
               for name, text in REFERENCE_PARAMETERS.items()}
        arm = load_wall_arm(datasheet or None)
        params = WallLawParams(**law, apex_height=apex if apex > 0.0 else None)
        self.reference = WallReference(
            WallLaw(params), arm, ReferenceConfig(ball_radius=params.ball_radius, **ref)
        )
        self.joint_names = list(arm.names)
        self.last: JointRef | None = None

        self.diag = NodeDiagnostics(self)
        self.ref_pub = self.create_publisher(JointReferenceTrajectory, topics.JOINT_REFERENCE,
                                             qos.COMMAND)
        # each burst written as its CDR bytes (juggler_interfaces.cdr_writers)
        self._ref_out = JointReferenceTrajectoryWriter(self.joint_names)
        # read from their CDR bytes (juggler_interfaces.cdr_views: no message built per state)
        self._balls_sub = self.create_subscription(BallStateTrajectory, topics.BALL_STATES,
                                                   self._on_states, qos.SENSOR, raw=True)
        lo, hi = (
            round(v, 3)
            for v in (1 + params.e_w) * params.wall_x / np.array([2 + params.e_w, params.e_w])
        )
        self.get_logger().info(
            f"target ({params.x_bd}, {params.y_bd}) on p_h = {params.p_h} m, eq. (24) range {lo} < "
            f"x_bd < {hi}; "
            "height loop "
            f"{'off' if params.apex_height is None else f'apex {params.apex_height} m'}; "
            f"ramp {self.reference.config.ramp_time} s"
        )

    def _on_states(self, data: bytes | BallStateTrajectory) -> None:
        msg = data if not isinstance(data, bytes) else \
            view_or_reject(BallStateTrajectoryView, data, self.diag, 'bad_ball_states')
        if msg is None:
            return
        # Real time: only the newest burst's references (a later frame's burst supersedes the
        # states of the same ticks, and the ticks before it are past): a backlog left by a busy
        # moment is skipped, not worked through. Lockstep: every tick's state, in order.
        ticks = ticks_to_compute(self._balls_sub, msg, self.diag, self.lockstep,
                                 self.get_clock().now().nanoseconds, self.delay_ns)
        send_first_ahead((self._on_balls(m) for m in ticks),
                         lambda points: self.ref_pub.publish(self._ref_out(points)),
                         self.first_points)

    def _on_balls(self, msg: BallStateArray
                  ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, int] | None:
        """The reference point (stamp, q, qd, qdd, source exposure) from one tick's states, or
        None when there is none (counted)."""
        stamp = to_ns(msg.header.stamp)
        try:
            balls = conv.balls_from_msg(msg)
        except ValueError as exc:
            self.diag.reject('bad_ball_states', str(exc))
            return None
        tracked = [b for b in balls if b.status != BallState.STATUS_LOST]
        dt = self.delay_ns * 1e-9
        t = (stamp + self.delay_ns) * 1e-9
        p_b = v_b = None
        exposure = 0
        if tracked:
            ball = min(tracked, key=lambda b: b.id)
            exposure = ball.last_measurement_ns
            w = predict_ball(np.concatenate([ball.position, ball.velocity]), dt)
            p_b, v_b = w[:3], w[3:]
        was_wall = self.reference.law.wall_phase
        try:
            ref, _ = self.reference.joint(t, p_b, v_b)
            if not all(np.all(np.isfinite(a)) for a in (ref.q, ref.qd, ref.qdd)):
                raise ValueError(f'reference not finite: {ref}')
        except ValueError as exc:
            self.diag.reject('no_joint_reference', f'{exc}; holding the last reference at rest')
            if self.last is None:
                return None
            zero = np.zeros(len(self.joint_names))
            ref = JointRef(self.last.q, zero, zero)
        self.last = ref
        if self.reference.law.wall_phase and not was_wall:
            self.get_logger().info(
                f"apex above {self.reference.law.params.wall_start_apex} m: wall phase "
                f"from t = {t:.3f} s"
            )
        self.diag.count('references_tracking' if self.reference.tracking else 'references_waiting')
        return stamp + self.delay_ns, ref.q, ref.qd, ref.qdd, exposure


NODE_CLASS = WallLawNode


def main(args: list[str] | None = None) -> None:
    run_node(WallLawNode, args)


if __name__ == '__main__':
    main()
