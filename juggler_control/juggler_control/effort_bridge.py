"""The arm side of the hardware contract, mapped onto ros2_control's effort interface.

Most torque-controlled arms are driven through ros2_control. Its ``forward_command_controller``
with the effort interface takes a bare ``std_msgs/Float64MultiArray`` on
``/<controller>/commands``, one value per joint in the order of the controller's ``joints``
parameter, and applies the last one it got for as long as it runs: it has no command timeout,
no names and no stamp. ``joint_state_broadcaster`` publishes ``sensor_msgs/JointState`` with
the joints in the order of the hardware's state interfaces, with any other joint the hardware has
(a gripper, a locked joint), and velocity or effort only if the hardware exports them.

This module is what the bridge needs, with no ROS import:

* :meth:`EffortBridge.command`: a ``joint_torque_cmd`` (names, efforts, the stamp it is for) ->
  efforts in the controller's joint order, clipped at the datasheet limits; a command with
  unknown or missing names, a wrong length, NaN / inf, or a stamp in the future of the bridge's
  clock by more than ``command_timeout`` is refused and *zero effort* goes out instead;
* :meth:`EffortBridge.watchdog`: called on a timer; once the newest accepted command is older
  than ``command_timeout`` (by its stamp, on the bridge's clock) it returns zeros, every call,
  until a fresh command comes. This is the timeout the controller lacks;
* :meth:`EffortBridge.joint_state`: a broadcaster ``JointState`` -> positions, velocities and
  efforts of the robot's joints in datasheet order (extra joints dropped, any order accepted;
  missing velocities are refused, the torque controller needs them).

Zero effort, not braking: ros2_control cannot damp on its own, and a zero-effort arm falls
under gravity onto its stops; an arm that must not (a wall arm holding a racket up) needs its
brake, which is the hardware's business, engaged by its own timeout (README "Bring your own
robot", safety).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class BridgeOutput:
    """Efforts to send (controller joint order) and why they are zero, if they are."""

    effort: np.ndarray
    refused: str | None = None  # reason key (counted) when a command was refused
    detail: str = ''


class EffortBridge:
    def __init__(self, joints: Sequence[str], command_timeout_s: float,
                 effort_limits: Sequence[float] = ()) -> None:
        if not joints or len(set(joints)) != len(joints):
            raise ValueError(f'joints must be a non-empty list of distinct names, got {joints}')
        if not command_timeout_s > 0.0:
            raise ValueError(f'command_timeout must be > 0 s, got {command_timeout_s}')
        limits = np.asarray(effort_limits, float)
        if limits.size and (limits.shape != (len(joints),) or np.any(~(limits > 0))):
            raise ValueError(f'effort_limits must be {len(joints)} positive values (one per '
                             f'joint of {list(joints)}) or empty, got {list(effort_limits)}')
        self.joints = list(joints)
        self.timeout_ns = int(round(command_timeout_s * 1e9))
        self.limits = limits if limits.size else None
        self._index = {n: i for i, n in enumerate(self.joints)}
        self._last_stamp_ns: int | None = None
        self.zero = np.zeros(len(self.joints))

    def _refuse(self, reason: str, detail: str) -> BridgeOutput:
        self._last_stamp_ns = None  # a refused command also ends the previous one
        return BridgeOutput(self.zero.copy(), reason, detail)

    def command(self, names: Sequence[str], effort: Sequence[float], stamp_ns: int,
                now_ns: int) -> BridgeOutput:
        """Efforts for one joint_torque_cmd, or zeros and the reason it was refused."""
        names, effort = list(names), list(effort)
        if len(names) != len(effort):
            return self._refuse('bad_command', f'{len(effort)} efforts for {len(names)} names '
                                '(expected one effort per name)')
        if sorted(names) != sorted(self.joints):
            return self._refuse('bad_command', f'joint names {names}, expected each of '
                                f'{self.joints} once')
        if not all(map(math.isfinite, effort)):
            return self._refuse('bad_command', f'efforts must be finite, got {effort}')
        if stamp_ns - now_ns > self.timeout_ns:
            return self._refuse('future_command', f'command stamped {stamp_ns * 1e-9:.4f} s is '
                                f'{(stamp_ns - now_ns) * 1e-9:.4f} s ahead of the bridge clock '
                                '(clocks not shared? use_sim_time differs?)')
        if now_ns - stamp_ns > self.timeout_ns:
            return self._refuse('stale_command', f'command stamped {stamp_ns * 1e-9:.4f} s is '
                                f'{(now_ns - stamp_ns) * 1e-9:.4f} s old, over the timeout')
        out = np.zeros(len(self.joints))
        for n, e in zip(names, effort):
            out[self._index[n]] = e
        if self.limits is not None:
            out = np.clip(out, -self.limits, self.limits)
        self._last_stamp_ns = stamp_ns
        return BridgeOutput(out)

    def watchdog(self, now_ns: int) -> np.ndarray | None:
        """Zeros when no accepted command is younger than the timeout, else None (keep going)."""
        if self._last_stamp_ns is not None and now_ns - self._last_stamp_ns <= self.timeout_ns:
            return None
        return self.zero.copy()

    def joint_state(self, names: Sequence[str], position: Sequence[float],
                    velocity: Sequence[float], effort: Sequence[float]
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The robot's joints from a broadcaster JointState, datasheet order (ValueError if not)."""
        names = list(names)
        where = {n: i for i, n in enumerate(names)}
        missing = [n for n in self.joints if n not in where]
        if missing:
            raise ValueError(f'joint_states lacks joints {missing} (has {names}); expected '
                             f'{self.joints} among them')
        if len(position) != len(names) or len(velocity) != len(names):
            raise ValueError(f'joint_states has {len(names)} names, {len(position)} positions '
                             f'and {len(velocity)} velocities; expected one position and one '
                             'velocity per name (export the velocity state interface)')
        if effort and len(effort) != len(names):
            raise ValueError(f'joint_states has {len(names)} names and {len(effort)} efforts')
        idx = [where[n] for n in self.joints]
        q = np.array([position[i] for i in idx], float)
        qd = np.array([velocity[i] for i in idx], float)
        tau = np.array([effort[i] for i in idx], float) if effort else np.zeros(len(idx))
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise ValueError(f'joint_states position / velocity of {self.joints} must be finite, '
                             f'got {q.tolist()}, {qd.tolist()}')
        return q, qd, tau
