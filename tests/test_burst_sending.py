"""A burst's first points leave before the rest are computed; nothing is lost or repeated."""

import pytest

from juggler_interfaces.burst_sending import send_first_ahead


def test_the_first_points_are_sent_before_the_rest_is_computed():
    events = []

    def computed():
        for k in range(6):
            events.append(('computed', k))
            yield None if k == 1 else k      # tick 1 has no point (e.g. refused)

    sent = send_first_ahead(computed(), lambda points: events.append(('sent', list(points))), 2)
    assert sent == [0, 2, 3, 4, 5]
    assert events == [('computed', 0), ('computed', 1), ('computed', 2), ('sent', [0, 2]),
                      ('computed', 3), ('computed', 4), ('computed', 5), ('sent', [3, 4, 5])]


@pytest.mark.parametrize('points, first, messages', [
    ([0, 1, 2], 0, [[0, 1, 2]]),          # 0: one message a burst
    ([0, 1], 2, [[0, 1]]),                # no rest: no second message
    ([0], 2, [[0]]),                      # fewer points than first: one message
    ([None, None], 2, []),                # no point: nothing sent
    ([], 0, []),
])
def test_messages_of_a_burst(points, first, messages):
    out = []
    assert send_first_ahead(iter(points), out.append, first) == [p for p in points
                                                                 if p is not None]
    assert out == messages


def test_a_negative_count_is_refused():
    with pytest.raises(ValueError, match='first must be >= 0'):
        send_first_ahead([], print, -1)
