"""The probe: this process's node in the run's domain (impacts, kicks, services).

Ground truth is read here only to time the experiment, never sent to control. Kicks are not sent
from here: the simulator applies them itself (``juggler_sim.kick_schedule``, set when the run
starts), timed by its own impacts, so a lockstep kick run is the same whatever the load; the probe
runs the same schedule on the published impacts to know when each kick landed.
"""

from __future__ import annotations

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
from juggler_msgs.srv import ResetBalls
from juggler_sim.ball_kick import Kick, KickSchedule


class ExperimentError(RuntimeError):
    """A run that could not be carried out (a node died, a service did not answer)."""


class RunStalled(ExperimentError):
    """Lockstep made no progress (a message the chain waits for never came)."""


#: the node whose set point the set-point experiment changes
LAW_NODE = '/mirror_law'
#: ball 0 with no strike for this long (sim s) is lost even without a floor bounce (it came to
#: rest on the arm, or rolls): counted as a drop (and respawned), so no experiment waits for ever
#: for a strike that cannot come. Longer than any flight here (<= 1.3 s) plus the first fall.
LOST_AFTER_S = 4.0
#: a run whose ball was respawned more often than this ends (the law cannot catch it)
MAX_RESPAWNS = 5


class ExperimentProbe(Node):
    """Counts impacts, follows the simulator's kick schedule, calls the simulator's and the law's
    services. Truth is read here only to time the experiment, never sent to control."""

    def __init__(self, context: rclpy.Context, respawn_on_drop: bool,
                 kicks: list[Kick] | None = None) -> None:
        super().__init__('juggler_experiment', context=context)
        self.respawn_on_drop = respawn_on_drop
        self.strikes = self.drops = 0
        self.lost = 0           # drops without a floor bounce: LOST_AFTER_S without a strike
        self.respawns = 0
        self.other_drops = 0    # floor bounces of the other balls (the two-juggle's ball 1, ...)
        self.kick_times: list[float] = []     # sim s of each kick landed so far
        self.kicked_balls: list[int] = []
        self._kicks = KickSchedule(list(kicks)) if kicks else None
        self._last_body: str | None = None
        self._other_last: dict[int, str] = {}
        self._last_strike_t: float | None = None   # sim time of the last strike (or of the start)
        self._counted_lost = False
        self.create_subscription(ImpactEvent, topics.SIM_IMPACTS, self._on_impact, qos.EVENTS)
        self.create_subscription(BallStateArray, topics.SIM_BALL_TRUTH, self._on_truth,
                                 qos.SENSOR)
        self.reset = self.create_client(ResetBalls, topics.SIM_RESET_BALLS)
        self.law_parameters = self.create_client(SetParameters, f'{LAW_NODE}/set_parameters')

    @property
    def ended(self) -> bool:
        """The run cannot go on: ball 0 lost for good (no respawn, or too many of them)."""
        return ((self.drops > 0 and not self.respawn_on_drop)
                or self.respawns > MAX_RESPAWNS)

    def _on_impact(self, msg: ImpactEvent) -> None:
        if self._kicks is not None:   # the simulator's schedule, on the same impacts
            t_impact = to_ns(msg.header.stamp) * 1e-9
            # a kick due before this impact has landed: record it now, not only from the truth,
            # which may come after the impact that ends the run (a drop the kick caused)
            self._land_kicks(t_impact)
            self._kicks.on_impact(int(msg.ball_id), msg.body, t_impact,
                                  float(msg.ball_velocity_after.z))
        if msg.ball_id != 0:
            if is_drop(self._other_last.get(msg.ball_id), msg.body):
                self.other_drops += 1
            self._other_last[msg.ball_id] = msg.body
            return
        t = to_ns(msg.header.stamp) * 1e-9
        previous, self._last_body = self._last_body, msg.body
        if is_strike(msg.body):
            self.strikes += 1
            self._last_strike_t, self._counted_lost = t, False
        elif is_drop(previous, msg.body) and not self._counted_lost:
            self._dropped(t)

    def _dropped(self, t: float) -> None:
        """Ball 0 is down (a floor bounce, or lost): count it once, respawn if asked."""
        self.drops += 1
        self._counted_lost = True
        if self.respawn_on_drop:
            self.respawns += 1
            # the respawned ball gets its own LOST_AFTER_S; the floor bounces before the reset
            # lands are not drops (floor after floor), a respawned ball never struck is lost
            self._last_strike_t = t
            self._counted_lost = False
            self.reset.call_async(ResetBalls.Request(respawn=True))

    def _on_truth(self, msg: BallStateArray) -> None:
        t = to_ns(msg.header.stamp) * 1e-9
        if self._last_strike_t is None:
            self._last_strike_t = t
        elif not self._counted_lost and t - self._last_strike_t > LOST_AFTER_S:
            self.lost += 1
            self._dropped(t)
        self._land_kicks(t)

    def _land_kicks(self, t: float) -> None:
        """Record the kicks the simulator has applied by sim time ``t``."""
        if self._kicks is not None:
            for s in self._kicks.due(t):
                self.kick_times.append(s.time)
                self.kicked_balls.append(s.kick.ball_id)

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

    def __init__(self, respawn_on_drop: bool = False, kicks: list[Kick] | None = None) -> None:
        super().__init__()
        # rclpy.init took SIGINT over (it would only shut the context down): give Ctrl-C back
        # to Python so the graph is stopped by the ``with`` blocks.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        self.probe = ExperimentProbe(self._context, respawn_on_drop, kicks)
        self._executor.add_node(self.probe)
        self._closed = False

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        super().close()
        self.probe.destroy_node()
