"""What a hardware world reports: the arm's joint state, the balls' truth, impact events.

Shared by the MuJoCo world (:mod:`juggler_sim.world`) and the numpy one
(:mod:`juggler_sim.rigid_body_world`), and read by the driver node's protocol
(:mod:`juggler_sim.hardware_node`). No MuJoCo, no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class JointState:
    """Arm joint state.

    Attributes:
        names: joint names in command order.
        q: positions (rad). qd: velocities (rad/s).
        tau: torque applied in the last step (N m), after clamping to the limits.
    """

    names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray


@dataclass
class BallStates:
    """Ground truth of all balls (index = ball id).

    Attributes:
        positions: (N, 3) centres (m, world). velocities: (N, 3) (m/s, world).
        active: (N,) True for balls in play, False for parked ones.
    """

    positions: np.ndarray
    velocities: np.ndarray
    active: np.ndarray


@dataclass
class ImpactEvent:
    """One contact of a ball with something, from onset to end.

    Attributes:
        ball_id: the ball.
        time: sim time of the onset (state in which the contact first appeared, before any force).
        end_time: sim time at which the after-velocities were taken (just after the last push).
        body: category of what was hit: ``'paddle'``, ``'floor'``, ``'arm'``, ``'ball'`` (plus the
            robot's own categories, e.g. ``'wall'``).
        geom: name of the geom hit.
        other_ball_id: the other ball for ``body == 'ball'``, else -1.
        point: contact point at onset (m, world).
        normal: unit contact normal at onset, pointing from the body hit towards the ball.
        ball_velocity_before, ball_velocity_after: ball centre velocity (m/s, world).
        body_velocity, body_velocity_after: velocity of the hit body's material point at the
            contact point (m/s, world), at onset and at ``end_time``.
        ended: False if reported because the contact outlasted ``max_contact_duration``.
    """

    ball_id: int
    time: float
    end_time: float
    body: str
    geom: str
    other_ball_id: int
    point: np.ndarray
    normal: np.ndarray
    ball_velocity_before: np.ndarray
    ball_velocity_after: np.ndarray
    body_velocity: np.ndarray
    body_velocity_after: np.ndarray
    ended: bool = True

    def restitution(self) -> float:
        """Measured coefficient of restitution of the normal relative velocity (eq. 3)."""
        n = self.normal
        before = float(n @ (self.ball_velocity_before - self.body_velocity))
        after = float(n @ (self.ball_velocity_after - self.body_velocity_after))
        return -after / before if before != 0.0 else float('nan')
