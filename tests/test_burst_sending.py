"""A burst's first points leave before the rest are computed; nothing is lost or repeated; a
real-time reader takes the newest burst's parts together."""

import pytest

from juggler_interfaces.burst_sending import send_first_ahead
from juggler_interfaces.pending import newest_burst_parts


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


MS = 1_000_000


def _burst_spans(frame: int, first: int = 2, ticks: int = 12) -> list[tuple[int, int]]:
    """A frame's burst (16 ms after the one before, 12 ticks of 2 ms: its horizon reaches
    past the next frame's first tick) as its two parts' (first, last) tick stamps."""
    t0 = 16 * MS * frame
    return [(t0, t0 + 2 * MS * (first - 1)), (t0 + 2 * MS * first, t0 + 2 * MS * (ticks - 1))]


@pytest.mark.parametrize('spans, parts', [
    ([], []),
    ([None], []),                                          # no ticks at all
    ([(0, 2 * MS)], [0]),                                  # one message, one burst
    (_burst_spans(0), [0, 1]),                             # both parts of one burst
    (_burst_spans(0) + _burst_spans(1), [2, 3]),           # the older burst overlaps: left out
    (_burst_spans(0) + _burst_spans(1)[:1], [2]),          # the newest burst's first part only
    (_burst_spans(0)[1:] + _burst_spans(1), [1, 2]),       # an older part that ends before it
    (_burst_spans(0) + [None], [0, 1]),                    # an empty message after the burst
    ([_burst_spans(0)[0], None, _burst_spans(0)[1]], [0, 2]),
])
def test_the_newest_burst_is_its_parts(spans, parts):
    assert newest_burst_parts(spans) == parts
