"""The probe: this process's node in the run's domain (impacts, kicks, services).

Ground truth is read here only to time the experiment (when to kick), never sent to control.
"""

from __future__ import annotations

import math
import signal
import time

import rclpy
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter

from juggler_bringup.run_monitor import MonitorThread
from juggler_bringup.scoring import is_drop, is_strike
from juggler_interfaces import qos, topics
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateArray, ImpactEvent
from juggler_msgs.srv import PerturbBall, ResetBalls


class ExperimentError(RuntimeError):
    """A run that could not be carried out (a node died, a service did not answer)."""


class RunStalled(ExperimentError):
    """Lockstep made no progress (a message the chain waits for never came)."""


#: a kick fires when the rising ball has climbed half its flight (vz = vz0 / sqrt 2)
KICK_RISE_FRACTION = 1.0 / math.sqrt(2.0)
#: the node whose set point the set-point experiment changes
LAW_NODE = '/mirror_law'


class ExperimentProbe(Node):
    """Counts impacts, times kicks from /sim/ball_truth, calls the simulator's and the law's
    services. Truth is read here only to time the experiment, never sent to control."""

    def __init__(self, context: rclpy.Context, respawn_on_drop: bool) -> None:
        super().__init__('juggler_experiment', context=context)
        self.respawn_on_drop = respawn_on_drop
        self.strikes = self.drops = 0
        self.kick_times: list[float] = []
        self._last_body: str | None = None
        self._rise_speed: float | None = None   # vz after the last paddle impact
        self._kick: tuple[float, float, float] | None = None
        self.create_subscription(ImpactEvent, topics.SIM_IMPACTS, self._on_impact, qos.EVENTS)
        self.create_subscription(BallStateArray, topics.SIM_BALL_TRUTH, self._on_truth,
                                 qos.SENSOR)
        self.perturb = self.create_client(PerturbBall, topics.SIM_PERTURB_BALL)
        self.reset = self.create_client(ResetBalls, topics.SIM_RESET_BALLS)
        self.law_parameters = self.create_client(SetParameters, f'{LAW_NODE}/set_parameters')

    @property
    def kick_pending(self) -> bool:
        return self._kick is not None

    def arm_kick(self, delta_velocity: tuple[float, float, float]) -> None:
        """Kick ball 0 by ``delta_velocity`` (m/s) when it is next halfway up a struck flight."""
        if not self.perturb.wait_for_service(timeout_sec=30.0):
            raise ExperimentError(f'no service {topics.SIM_PERTURB_BALL}')
        self._kick = delta_velocity

    def _on_impact(self, msg: ImpactEvent) -> None:
        if msg.ball_id != 0:
            return
        if is_strike(msg.body):
            self.strikes += 1
            self._rise_speed = float(msg.ball_velocity_after.z)
        elif is_drop(self._last_body, msg.body):
            self.drops += 1
            self._rise_speed = None
            if self.respawn_on_drop:
                self.reset.call_async(ResetBalls.Request(respawn=True))
        self._last_body = msg.body

    def _on_truth(self, msg: BallStateArray) -> None:
        if self._kick is None or not self._rise_speed:
            return
        ball = next((b for b in msg.balls if b.id == 0), None)
        if ball is None or not 0.0 < ball.velocity.z <= KICK_RISE_FRACTION * self._rise_speed:
            return
        request = PerturbBall.Request(id=0)
        request.delta_velocity.x, request.delta_velocity.y, request.delta_velocity.z = self._kick
        self.perturb.call_async(request)
        self.kick_times.append(to_ns(msg.header.stamp) * 1e-9)
        self._kick = None

    def set_parameters(self, values: dict[str, object], timeout_s: float = 60.0) -> str:
        """Set parameters of LAW_NODE through its parameter service; returns what it said."""
        if not self.law_parameters.wait_for_service(timeout_sec=30.0):
            raise ExperimentError(f'no service {LAW_NODE}/set_parameters')
        request = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        future = self.law_parameters.call_async(request)
        deadline = time.monotonic() + timeout_s
        while not future.done():
            if time.monotonic() > deadline:
                raise ExperimentError(f'{LAW_NODE}/set_parameters did not answer in {timeout_s} s')
            time.sleep(0.01)
        results = future.result().results
        if not all(r.successful for r in results):
            raise ExperimentError(f'{LAW_NODE} refused {values}: '
                                  f'{[r.reason for r in results]}')
        return 'accepted'


class ProbeThread(MonitorThread):
    """The launcher's run monitor (sim time, progress) with the probe on the same executor."""

    def __init__(self, respawn_on_drop: bool = False) -> None:
        super().__init__()
        # rclpy.init took SIGINT over (it would only shut the context down): give Ctrl-C back
        # to Python so the graph is stopped by the ``with`` blocks.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        self.probe = ExperimentProbe(self._context, respawn_on_drop)
        self._executor.add_node(self.probe)
        self._closed = False

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        super().close()
        self.probe.destroy_node()
