"""effort_bridge: joint_torque_cmd <-> ros2_control's effort controller, and its watchdog."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_control.effort_bridge import EffortBridge

J = ['shoulder', 'elbow', 'wrist']
MS = 1_000_000


def bridge(**kw) -> EffortBridge:
    return EffortBridge(J, 0.02, **kw)


def test_command_reordered_into_the_controller_order_and_clipped():
    b = bridge(effort_limits=[10.0, 10.0, 1.0])
    out = b.command(['wrist', 'shoulder', 'elbow'], [3.0, -12.0, 2.0], 100 * MS, 101 * MS)
    assert out.refused is None
    np.testing.assert_allclose(out.effort, [-10.0, 2.0, 1.0])


@pytest.mark.parametrize('names,effort,stamp,reason', [
    (J, [1.0, float('nan'), 0.0], 100, 'bad_command'),
    (J, [1.0, float('inf'), 0.0], 100, 'bad_command'),
    (['shoulder', 'elbow', 'gripper'], [1.0, 1.0, 1.0], 100, 'bad_command'),
    (['shoulder', 'elbow'], [1.0, 1.0], 100, 'bad_command'),
    (J, [1.0, 1.0], 100, 'bad_command'),
    (J + ['shoulder'], [1.0] * 4, 100, 'bad_command'),
    (J, [1.0] * 3, 50, 'stale_command'),
    (J, [1.0] * 3, 150, 'future_command'),
])
def test_bad_commands_give_zero_and_a_reason(names, effort, stamp, reason):
    b = bridge()
    assert b.command(J, [5.0] * 3, 99 * MS, 100 * MS).refused is None
    out = b.command(names, effort, stamp * MS, 100 * MS)
    assert out.refused == reason and out.detail
    np.testing.assert_array_equal(out.effort, 0.0)
    # the refused command also ended the good one before it: the watchdog keeps zero
    np.testing.assert_array_equal(b.watchdog(101 * MS), 0.0)


def test_watchdog_zeroes_once_the_newest_command_is_older_than_the_timeout():
    b = bridge()
    np.testing.assert_array_equal(b.watchdog(0), 0.0)  # nothing commanded yet
    b.command(J, [1.0, 2.0, 3.0], 100 * MS, 100 * MS)
    assert b.watchdog(110 * MS) is None and b.watchdog(120 * MS) is None
    np.testing.assert_array_equal(b.watchdog(120 * MS + 1), 0.0)
    b.command(J, [1.0, 2.0, 3.0], 130 * MS, 131 * MS)
    assert b.watchdog(140 * MS) is None


def test_broadcaster_joint_states_any_order_extra_joints():
    b = bridge()
    names = ['gripper', 'wrist', 'shoulder', 'elbow']
    q, qd, tau = b.joint_state(names, [9.0, 3.0, 1.0, 2.0], [0.0, 0.3, 0.1, 0.2], [])
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(qd, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(tau, 0.0)
    with pytest.raises(ValueError, match=r"lacks joints \['elbow'\]"):
        b.joint_state(['shoulder', 'wrist'], [0.0] * 2, [0.0] * 2, [])
    with pytest.raises(ValueError, match='velocity state interface'):
        b.joint_state(J, [0.0] * 3, [], [])
    with pytest.raises(ValueError, match='finite'):
        b.joint_state(J, [0.0, float('nan'), 0.0], [0.0] * 3, [])


def test_construction_is_checked():
    with pytest.raises(ValueError, match='distinct'):
        EffortBridge(['a', 'a'], 0.02)
    with pytest.raises(ValueError, match='command_timeout'):
        EffortBridge(J, 0.0)
    with pytest.raises(ValueError, match='effort_limits'):
        EffortBridge(J, 0.02, [1.0, 2.0])
