"""Stereo pairing and the window / full-frame detector on rendered stereo frames."""

from __future__ import annotations

import numpy as np

from juggler_vision.blob_detection import detect_full_frame
from juggler_vision.stereo_matching import StereoBallDetector, StereoConfig, pair_blobs
from juggler_vision.synthetic import make_rig, render_stereo


def test_single_ball_full_frame_then_window():
    rig = make_rig()[0]
    x = np.array([0.1, 0.05, 0.8])
    left, right = render_stereo(rig, [x])
    det = StereoBallDetector(rig)
    f1 = det.process(left, right)
    assert f1.full_frame and len(f1.measurements) == 1
    np.testing.assert_allclose(f1.measurements[0].position, x, atol=5e-3)  # depth: 12 mm/px at 2 m
    f2 = det.process(left, right, priors=[(7, x + [0.01, 0.0, -0.01])])
    assert not f2.full_frame and [m.id for m in f2.measurements] == [7]
    np.testing.assert_allclose(f2.measurements[0].position, f1.measurements[0].position)


def test_window_miss_falls_back_to_full_frame():
    rig = make_rig()[0]
    x = np.array([0.1, 0.05, 0.8])
    left, right = render_stereo(rig, [x])
    det = StereoBallDetector(rig)
    det.process(left, right)
    f = det.process(
        left, right, priors=[(0, x + [0.0, 0.0, 0.3])]
    )  # prior 30 cm off: a missed impact
    assert f.full_frame and len(f.measurements) == 1 and f.measurements[0].id == -1


def test_two_balls_same_row_resolved_by_priors():
    """Two balls at one height: both pairings satisfy the row test; the priors pick the right
    one."""
    rig = make_rig()[0]
    a, b = np.array([-0.05, 0.6, 0.5]), np.array([0.15, -0.3, 0.5])
    left, right = render_stereo(rig, [a, b])
    bl, br = detect_full_frame(left).blobs, detect_full_frame(right).blobs
    frame = pair_blobs(rig, bl, br, StereoConfig(), priors=[(1, a), (2, b)])
    got = {m.id: m.position for m in frame.measurements}
    assert set(got) == {1, 2}
    np.testing.assert_allclose(got[1], a, atol=0.01)
    np.testing.assert_allclose(got[2], b, atol=0.01)


def test_crossing_in_image_keeps_ids():
    """Two balls pass each other in the left image (different depths): ids follow the priors."""
    rig = make_rig()[0]
    det = StereoBallDetector(rig, cfg=StereoConfig(full_frame_every=1000))
    ts = np.linspace(0.0, 1.0, 31)
    pa = [np.array([-0.3 + 0.6 * t, 0.4, 0.52]) for t in ts]
    pb = [np.array([0.25 - 0.6 * t, -0.2, 0.5]) for t in ts]
    frame = det.process(*render_stereo(rig, [pa[0], pb[0]]))
    assert len(frame.measurements) == 2
    for k in range(1, len(ts)):
        frame = det.process(*render_stereo(rig, [pa[k], pb[k]]), priors=[(0, pa[k]), (1, pb[k])])
        for m in frame.measurements:  # a merged blob is rejected (shape), never given the wrong id
            if m.id >= 0:
                truth = pa[k] if m.id == 0 else pb[k]
                assert np.linalg.norm(m.position - truth) < 0.03, (k, m.id)
    assert len(frame.measurements) == 2


def test_unpaired_blob_reported():
    rig = make_rig()[0]
    left, right = render_stereo(rig, [np.array([0.0, 0.0, 0.8])])
    right[:] = 0
    frame = StereoBallDetector(rig).process(left, right)
    assert frame.measurements == [] and any('no right blob' in r for r in frame.rejected)
