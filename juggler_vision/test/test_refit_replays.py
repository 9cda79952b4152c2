"""The impact re-fit's replays carried from frame to frame equal the replays from the base.

impact_refit keeps a re-fit's replays (`_Progress`) and carries them on by each new record,
starts the peak search's batches from the base flight kept once, computes the not-yet-jumped
candidates as two rows, and replays the committed explanation's records (the next look-back)
only when a re-fit takes them. Each is an arrangement of the same arithmetic, so the filter
must come out bit for bit as from a re-fit run from its base at every frame.
"""

from __future__ import annotations

import copy
from collections import deque

import numpy as np
from test_striker_contact import SIGMA, paddle_finder, struck_flight

from juggler_vision import flight_batch
from juggler_vision.ball_filter import BallFilter, FilterConfig
from juggler_vision.impact_refit import KEPT


def _same(a: BallFilter, b: BallFilter) -> bool:
    return np.array_equal(a.x, b.x) and np.array_equal(a.p, b.p) and a.t == b.t


def _flights(seed: int, n: int, striker: bool):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        times, pos, _, _, _ = struck_flight(rng, 1e-3)
        yield times, pos + rng.normal(0.0, SIGMA, pos.shape), (
            paddle_finder(times[-1]) if striker else None)


def test_carried_replays_equal_replays_from_the_base():
    """Every re-fit frame, with the striker (contact candidates) and without (vision only,
    the peak search): the filter carried on equals a copy whose re-fit starts afresh."""
    cov = SIGMA**2 * np.eye(3)
    refit_frames = 0
    for striker in (True, False):
        for times, z, finder in _flights(3, 6, striker):
            f = BallFilter(times[0], z[0], cov)
            for k in range(1, len(times)):
                fresh = None
                if f.refitting:
                    fresh = copy.deepcopy(f)
                    fresh._progress = None  # its replays run from the re-fit's base
                res = f.update(times[k], z[k], cov, finder)
                if fresh is not None:
                    res_fresh = fresh.update(times[k], z[k], cov, finder)
                    assert _same(f, fresh)
                    a, b = res.impact, res_fresh.impact
                    assert (a.hypothesis, a.probability) == (b.hypothesis, b.probability)
                    assert np.array_equal(a.time, b.time, equal_nan=True)
                    assert np.array_equal(a.velocity_after, b.velocity_after)
                    refit_frames += 1
    assert refit_frames >= 24  # 12 impacts, 3 carried frames each at least


def test_kept_records_replayed_late_equal_the_eager_ones():
    """A re-fit opened one frame after a commit takes the committed explanation's records:
    replayed then (`look_back`), they give what replaying them at the commit gave."""
    cov = SIGMA**2 * np.eye(3)
    cfg = FilterConfig()
    opened_on_kept = 0
    for times, z, finder in _flights(5, 4, True):
        lazy = BallFilter(times[0], z[0], cov, cfg)
        eager = None
        for k in range(1, len(times)):
            res = lazy.update(times[k], z[k], cov, finder)
            if eager is not None:
                eager.update(times[k], z[k], cov, finder)
            elif res.impact_committed:
                assert list(lazy._history) == [KEPT] * cfg.impact_lookback
                eager = copy.deepcopy(lazy)
                eager._history = deque(eager._replay_kept()[-cfg.impact_lookback:],
                                       maxlen=cfg.impact_lookback)
                # half a frame later a frame 5 cm off: its re-fit looks back on the kept ones
                t_next = times[k] + 0.5 / 60.0
                z_next = lazy.predict(t_next)[0][:3] + np.array([0.0, 0.0, 0.05])
                for filt in (lazy, eager):
                    assert filt.update(t_next, z_next, cov, finder).impact_suspected
                assert all(np.array_equal(a.x_before, b.x_before)
                           and np.array_equal(a.p_before, b.p_before) and a.t == b.t
                           for a, b in zip(lazy._refit, eager._refit, strict=True))
                opened_on_kept += 1
        if eager is not None:
            assert _same(lazy, eager)
    assert opened_on_kept >= 3


def test_a_row_gets_the_same_bits_in_any_batch_of_two_or_more():
    """What the re-fit's two-row stand-ins rest on: flight_batch's steps give a candidate the
    same bits in a batch of 2 as in one of 40 (numpy's stacked matrix products; a batch of one
    takes another path, so the K = 1 replays are left alone)."""
    rng = np.random.default_rng(0)
    k = 40
    x = rng.normal(size=(k, 6))
    m = rng.normal(size=(k, 6, 6))
    p = m @ m.transpose(0, 2, 1) + np.eye(6)
    s = rng.uniform(0.0, 0.02, k)
    z, r, b = rng.normal(size=3), 1e-4 * np.eye(3), 1e-3 * rng.normal(size=(3, 3))
    n = np.array([0.1, 0.2, 0.97]) / np.linalg.norm([0.1, 0.2, 0.97])
    steps = [lambda x, p, s: flight_batch.predict(x, p, s, 1e-5),
             lambda x, p, s: flight_batch.update(x, p, z, r),
             lambda x, p, s: flight_batch.update(x, p, z, r, b),
             lambda x, p, s: flight_batch.plane_update(x, p, n, s, 1e-6),
             lambda x, p, s: flight_batch.restitution_jump(x, p, n, 0.8, 0.3, 1e-4)]
    for step in steps:
        full = step(x, p, s)
        for i in (0, 17, 38):
            pair = step(x[i:i + 2], p[i:i + 2], s[i:i + 2])
            for a, c in zip(full, pair, strict=True):
                assert np.array_equal(a[i:i + 2], c)
