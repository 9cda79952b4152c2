"""The controller's own exposure-to-torque latency: the first command of each frame counts."""

from juggler_control.frame_latency import FrameLatency

MS = 1_000_000


def test_first_command_of_each_frame_counts():
    lat = FrameLatency()
    assert lat.summary() == ''
    for stamp, exposure in [(10, 0), (12, 2), (14, 2), (16, 2), (30, 19), (32, 19), (34, 2)]:
        lat.command(stamp * MS, exposure * MS)       # 0: no frame; 2 after 19: an older frame
    assert lat.summary() == 'p50 10.50 p99 10.99 max 11.00 n 2'
