"""A ball hidden behind the other in one camera (issue 16): the processor and the observer keep
both tracks, with their identities, through the frames where the left image shows one blob.

Two vertical flights at different depths peak together, the far one exactly behind the near one
on the left camera's ray at the apex: for a few frames the far ball's left disc lies inside the
near one's (one blob of one ball's area, which passes every shape check), then the two discs
overlap (a merged blob, refused) before they part. The right camera sees both throughout.
"""

from __future__ import annotations

import numpy as np

from juggler_vision.ball_observer import BallTracker, Measurement
from juggler_vision.stereo_matching import StereoBallDetector, StereoConfig
from juggler_vision.synthetic import make_rig, render_stereo

FPS = 60.0


def _flights():
    rig, _, _, camera_to_world = make_rig()
    c = camera_to_world[:3, 3]                       # left camera centre (world)
    times = np.arange(0.0, 0.6, 1.0 / FPS)
    t_apex = 0.3
    near_apex = np.array([-0.2, 0.0, 0.70])
    far_apex = c + 1.25 * (near_apex - c)            # on the left ray through the near apex
    drop = np.outer(0.5 * 9.81 * (times - t_apex) ** 2, [0.0, 0.0, 1.0])
    return rig, times, (near_apex - drop, far_apex - drop)


def test_hidden_ball_keeps_both_tracks_and_ids() -> None:
    rig, times, (near, far) = _flights()
    det = StereoBallDetector(rig, cfg=StereoConfig(full_frame_every=1000))
    tracker = BallTracker()
    who: dict[int, str] = {}
    one_blob_frames = 0
    for k, t in enumerate(times):
        left, right = render_stereo(rig, [near[k], far[k]])
        priors = [(s.id, s.position) for s in tracker.states_at(t)]
        frame = det.process(left, right, priors=priors)
        one_blob_frames += len(frame.measurements) < 2
        tracker.update(t, [Measurement(m.position, m.covariance, m.id) for m in frame.measurements])
        states = tracker.states_at(t)
        if k < 10:
            continue
        assert len(states) == 2, f'frame {k}: {len(states)} tracks'
        for s in states:
            d_near, d_far = (np.linalg.norm(s.position - p[k]) for p in (near, far))
            who.setdefault(s.id, 'near' if d_near < d_far else 'far')
            truth = near[k] if who[s.id] == 'near' else far[k]
            assert np.linalg.norm(s.position - truth) < 0.02, f'track {s.id} off at frame {k}'
    assert sorted(who.values()) == ['far', 'near']
    assert one_blob_frames >= 3        # the occlusion happened: frames with one ball measured
