"""mirror_law: the spatial mirror law, eq. (14), as a node.

Subscribes ``ball/states`` (the observer's estimate, never ground truth) and publishes
``joint_reference`` (q, qd, qdd) at the control rate. The reference for t + reference_delay is
computed from the ball state stamped t, predicted forward along the flight model: the law runs
one period ahead of the torque loop, so the two run in parallel (docs/architecture.md).

Set points ``apex_height`` (m, world z of the ball centre at the apex) and ``apex_position``
([x, y] m) can be changed while juggling (``ros2 param set`` or a parameter event). With no ball
tracked the paddle waits level under the apex position.
"""

from __future__ import annotations

import numpy as np
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.stamps import sec_to_ns, to_ns
from juggler_msgs.msg import BallState, BallStateArray, JointReference
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from juggler_control.buehgler_kinematics import inverse_kinematics, load_arm_datasheet
from juggler_control.impact_model import predict_ball
from juggler_control.mirror_law import MirrorLaw, MirrorLawGains

_GAIN_NAMES = ('kappa0', 'kappa1', 'kappa00', 'kappa01', 'kappa10', 'kappa11')


def _d(text: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=text)


class MirrorLawNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('mirror_law', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('one reference per ball-state tick')).value
        datasheet = p('datasheet', '', _d('arm datasheet YAML ("" = packaged Buehgler)')).value
        self.delay_ns = sec_to_ns(p('reference_delay', 0.002,
                                    _d('lead of the reference over the ball state, s')).value)
        p('apex_height', 0.6, _d('world z of the ball centre at the apex, m'))
        p('apex_position', [0.0, 0.45], _d('[x, y] of the apex in the annulus, m'))
        defaults = MirrorLawGains()
        for name in _GAIN_NAMES:
            p(name, float(getattr(defaults, name)), _d(f'eq. (14) gain {name}'))
        sheet = load_arm_datasheet(datasheet or None)
        self.geometry = sheet.geometry
        self.joint_names = list(sheet.joints.names)
        self.law = self._make_law({})
        self.add_on_set_parameters_callback(self._on_parameters)

        self.diag = NodeDiagnostics(self)
        self.ref_pub = self.create_publisher(JointReference, topics.JOINT_REFERENCE, qos.COMMAND)
        self.create_subscription(BallStateArray, topics.BALL_STATES, self._on_balls, qos.SENSOR)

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

    def _on_parameters(self, params: list[Parameter]) -> SetParametersResult:
        watched = {'apex_height', 'apex_position', *_GAIN_NAMES}
        changed = {p.name: p.value for p in params if p.name in watched}
        if not changed:
            return SetParametersResult(successful=True)
        try:
            self.law = self._make_law(changed)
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

    def _on_balls(self, msg: BallStateArray) -> None:
        stamp = to_ns(msg.header.stamp)
        try:
            balls = conv.balls_from_msg(msg)
        except ValueError as exc:
            self.diag.reject('bad_ball_states', str(exc))
            return
        tracked = [b for b in balls if b.status != BallState.STATUS_LOST]
        dt = self.delay_ns * 1e-9
        exposure = 0          # the frame behind the reference (latency is measured from it)
        if tracked:
            ball = min(tracked, key=lambda b: b.id)
            exposure = ball.last_measurement_ns
            w = predict_ball(np.concatenate([ball.position, ball.velocity]), dt)
            try:
                q, qd, qdd = self.law.reference(w)
                if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))
                        and np.all(np.isfinite(qdd))):
                    raise ValueError(f'mirror law gave {q}, {qd}, {qdd}')
            except ValueError as exc:   # e.g. a ball the paddle cannot reach (eq. 6 has no root)
                self.diag.reject('law_failed', f'{exc} for ball state {w.round(3).tolist()}; '
                                 f'holding the ready pose')
                q, qd, qdd = self.ready_pose(), np.zeros(3), np.zeros(3)
            self.diag.count('references_tracking')
        else:
            q, qd, qdd = self.ready_pose(), np.zeros(3), np.zeros(3)
            self.diag.count('references_waiting')
        self.ref_pub.publish(conv.joint_reference(stamp + self.delay_ns, self.joint_names,
                                                  q, qd, qdd, exposure))


NODE_CLASS = MirrorLawNode


def main(args: list[str] | None = None) -> None:
    run_node(MirrorLawNode, args)


if __name__ == '__main__':
    main()
