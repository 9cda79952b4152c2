"""The two-juggle through the real processes in lockstep: both balls struck >= 10 times, no drop.

One recorded run of the `two_ball` scenario: ball 0 juggled alone, ball 1 released after ball 0's
4th impact 0.3 period off anti-phase, both juggled by the mirror law's two-ball mode (eq. 15 with
phase regulation). Lockstep makes the result independent of CPU load.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from juggler_bringup.two_ball_analysis import analyze_two_ball

pytestmark = pytest.mark.integration

SIM_SECONDS = 14.0   # ball 1 is released at ~3 s; ~16 impacts of it follow


@pytest.fixture(scope='module')
def two_juggle(tmp_path_factory: pytest.TempPathFactory):
    tmp = tmp_path_factory.mktemp('two_ball')
    bag = tmp / 'bag'
    cmd = [
        sys.executable,
        "-m",
        "juggler_bringup.cli",
        "run",
        "two_ball",
        "--duration",
        str(SIM_SECONDS),
        "--record",
        str(bag),
        "--log-dir",
        str(tmp / "logs"),
        "--param",
        "juggler_sim.release_phase=0.2",
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    return analyze_two_ball(bag, skip=10), tmp / "logs"


def test_both_balls_struck_ten_times_without_a_drop(two_juggle):
    a, _ = two_juggle
    for ball in (0, 1):
        assert a.balls[ball].drops == 0
        assert a.balls[ball].strikes >= 10
        assert a.balls[ball].apex_height_rms_error < 0.015     # after its first 10 strikes
    assert a.pair.ball_contacts == 0
    assert a.pair.swaps == 0


def test_phase_regulation_reaches_anti_phase(two_juggle):
    a, _ = two_juggle
    assert abs(a.pair.phase_errors[0]) > 0.2          # released 0.3 period off anti-phase
    assert a.pair.settled_after is not None and a.pair.settled_max_error < 0.1
    assert a.pair.settled_after < a.pair.phase_times[-1] - 5.0   # and it stays there


def test_law_reports_the_two_juggle(two_juggle):
    _, logs = two_juggle
    text = (logs / 'mirror_law.log').read_text()
    assert 'now two_juggle (balls 0, 1)' in text
