"""The experiment probe ends a run whose ball is lost, with or without a floor bounce (issue 16:
`juggler experiment kicks` once ran on for ever with the ball on the floor)."""

from __future__ import annotations

import rclpy

from juggler_bringup.experiments.probe import LOST_AFTER_S, MAX_RESPAWNS, ExperimentProbe
from juggler_msgs.msg import BallState, BallStateArray, ImpactEvent


def _impact(t: float, body: str, ball: int = 0) -> ImpactEvent:
    msg = ImpactEvent(ball_id=ball, body=body)
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
    msg.ball_velocity_after.z = 3.0
    return msg


def _truth(t: float) -> BallStateArray:
    msg = BallStateArray(balls=[BallState(id=0)])
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
    return msg


def _probe(respawn: bool) -> tuple[rclpy.Context, ExperimentProbe]:
    context = rclpy.Context()
    rclpy.init(context=context)
    return context, ExperimentProbe(context, respawn_on_drop=respawn)


def test_floor_bounce_and_silent_loss_are_drops() -> None:
    context, probe = _probe(respawn=False)
    try:
        probe._on_truth(_truth(0.0))
        probe._on_impact(_impact(0.5, 'paddle'))
        probe._on_truth(_truth(0.5 + LOST_AFTER_S - 0.1))
        assert probe.drops == 0 and not probe.ended
        probe._on_truth(_truth(0.5 + LOST_AFTER_S + 0.1))   # resting on the arm: no floor contact
        assert probe.drops == 1 and probe.lost == 1 and probe.ended
        probe._on_impact(_impact(5.0, 'floor'))            # the same loss is not counted twice
        assert probe.drops == 1
        probe._on_impact(_impact(5.1, 'floor', ball=1))
        assert probe.other_drops == 1 and probe.drops == 1
    finally:
        probe.destroy_node()
        rclpy.shutdown(context=context)


def test_respawns_are_counted_and_bounded() -> None:
    context, probe = _probe(respawn=True)
    try:
        t = 0.0
        probe._on_truth(_truth(t))
        for k in range(MAX_RESPAWNS + 1):
            probe._on_impact(_impact(t + 0.5, 'paddle'))
            t += 1.0
            probe._on_impact(_impact(t, 'floor'))
            probe._on_impact(_impact(t + 0.2, 'floor'))       # it bounces on before the reset
            assert probe.drops == k + 1 and probe.respawns == k + 1
            assert probe.ended == (k + 1 > MAX_RESPAWNS)
        t += LOST_AFTER_S + 0.1                             # a respawned ball never struck
        probe._on_truth(_truth(t))
        assert probe.lost == 1
    finally:
        probe.destroy_node()
        rclpy.shutdown(context=context)


def test_the_probe_follows_the_simulators_kick_schedule() -> None:
    """The simulator applies the kicks; the probe runs the same schedule on /sim/impacts to
    know when each landed (either ball, on the rise after its n-th paddle impact)."""
    from juggler_sim.ball_kick import HALFWAY_UP, Kick
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = ExperimentProbe(context, respawn_on_drop=False,
                            kicks=[Kick(1, 1, (0.2, 0.0, 0.0)), Kick(0, 2, (0.0, 0.2, 0.0))])
    try:
        rise = (1.0 - HALFWAY_UP) * 3.0 / 9.81       # _impact's vz after: 3 m/s
        probe._on_impact(_impact(0.5, 'paddle'))
        probe._on_impact(_impact(0.8, 'paddle', ball=1))
        probe._on_truth(_truth(0.8 + rise - 0.001))
        assert probe.kick_times == []
        probe._on_truth(_truth(0.8 + rise + 0.001))
        probe._on_impact(_impact(1.2, 'paddle'))
        probe._on_truth(_truth(2.0))
        assert probe.kicked_balls == [1, 0]
        assert max(abs(a - b) for a, b in zip(probe.kick_times, (0.8 + rise, 1.2 + rise))) < 1e-9
    finally:
        probe.destroy_node()
        rclpy.shutdown(context=context)


def test_a_kick_is_recorded_by_the_impact_after_it_without_the_truth() -> None:
    """The drop a kick causes can end the run before the probe reads the truth past the kick:
    the impact after the kick records it (two-ball kicks once lost a kick that dropped ball 1)."""
    from juggler_sim.ball_kick import Kick
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = ExperimentProbe(context, respawn_on_drop=False, kicks=[Kick(1, 1, (0.2, 0.0, 0.0))])
    try:
        probe._on_impact(_impact(0.8, 'paddle', ball=1))
        probe._on_impact(_impact(1.5, 'floor', ball=1))
        assert probe.kicked_balls == [1] and probe.other_drops == 1
    finally:
        probe.destroy_node()
        rclpy.shutdown(context=context)
