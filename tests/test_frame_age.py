"""A frame's age at one point of the chain: the first arrival of each frame counts."""

from juggler_interfaces.frame_age import FrameAge

MS = 1_000_000


def test_first_arrival_of_each_frame_counts():
    age = FrameAge()
    assert age.summary() == ''
    for now, exposure in [(10, 0), (12, 2), (14, 2), (16, 2), (30, 19), (32, 19), (34, 2)]:
        age.at(now * MS, exposure * MS)       # 0: no frame; 2 after 19: an older frame
    assert age.summary() == 'p50 10.50 p99 10.99 max 11.00 n 2'
