"""A second ball entering while the first is tracked: the detector keeps the full-frame search on
until the observer reports a track (a prior) for it, so the new track can be confirmed."""

from __future__ import annotations

import numpy as np

from juggler_vision.stereo_matching import StereoBallDetector
from juggler_vision.synthetic import make_rig, render_stereo


def test_new_ball_keeps_full_frame_search_until_it_has_a_prior() -> None:
    rig = make_rig()[0]
    a, b = np.array([0.1, 0.05, 0.8]), np.array([-0.15, 0.0, 0.9])
    det = StereoBallDetector(rig)
    left, right = render_stereo(rig, [a])
    det.process(left, right)
    f = det.process(left, right, priors=[(0, a)])
    assert not f.full_frame                                  # one ball, one prior: windows
    left, right = render_stereo(rig, [a, b])                  # the second ball appears
    for _ in range(12):                                       # > full_frame_every
        f = det.process(left, right, priors=[(0, a)])
        if f.full_frame:
            break
    assert f.full_frame and sorted(m.id for m in f.measurements) == [-1, 0]
    for _ in range(3):                                        # birth_hits consecutive frames
        f = det.process(left, right, priors=[(0, a)])
        assert f.full_frame and len(f.measurements) == 2
    f = det.process(left, right, priors=[(0, a), (1, b)])     # confirmed: windows again
    assert not f.full_frame and sorted(m.id for m in f.measurements) == [0, 1]
