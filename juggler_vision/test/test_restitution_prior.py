"""Eq. (3)'s restitution as a prior on the post-impact normal speed (known answers).

The synthetic impacts of test_striker_contact.py (a tilted paddle moving at U along its normal,
eq. 3 with e = 0.8, the turn 0..1 ms after the touch, 60 Hz, 1.5 mm noise): the contact re-fit
with the restitution prior (e and its sigma as stated) against the same re-fit without it
(restitution_sigma 0), and with an assumed e that is off by 2 sigma or far off.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_striker_contact import (
    ALPHA,
    NORMAL,
    U,
    paddle_finder,
    post_impact_errors,
    rms,
    struck_flight,
)

from juggler_interfaces.ballistics import impact_velocity
from juggler_vision import flight_batch
from juggler_vision.ball_filter import FilterConfig

E_SIGMA = FilterConfig().restitution_sigma


def errors(cfg: FilterConfig, seed: int = 7, impacts: int = 100):
    """Velocity error (3,) after 1..5 post-impact frames, and the committed impacts' hypotheses."""
    names: list[str] = []
    return post_impact_errors(seed, impacts, True, cfg=cfg, hypotheses=names), names


def with_e(e: float, sigma: float = E_SIGMA) -> FilterConfig:
    return replace(FilterConfig(), restitution=(('paddle', e),), restitution_sigma=sigma)


def median1(e: dict[int, np.ndarray]) -> float:
    """Median |dv| after 1 frame: its RMS is the few impacts just before an exposure, whose
    first post-impact frame moved too little to open the re-fit (the jump, ~6 m/s, is
    then still in the estimate until the next frame), with or without a prior."""
    return float(np.median(np.linalg.norm(e[1], axis=1)))


def _line(label: str, e: dict[int, np.ndarray]) -> str:
    return (f'{label}: ' + ', '.join(f'{1e2 * rms(e[n]):.2f}' for n in (1, 2, 3, 4, 5))
            + f' cm/s RMS after 1..5 frames (median after 1: {1e2 * median1(e):.2f})')


def test_restitution_jump_is_eq3():
    """flight_batch's linear map gives impact_model.impact_velocity, its covariance M P M^T."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4, 6))
    a = rng.normal(size=(4, 6, 6))
    p = a @ a.transpose(0, 2, 1)
    xs, ps = flight_batch.restitution_jump(x, p, NORMAL, ALPHA, U, 0.0)
    for k in range(4):
        np.testing.assert_allclose(xs[k, 3:], impact_velocity(x[k, 3:], U * NORMAL, NORMAL, ALPHA))
        np.testing.assert_allclose(xs[k, :3], x[k, :3])
    m = np.eye(6)
    m[3:, 3:] -= (1 + ALPHA) * np.outer(NORMAL, NORMAL)
    np.testing.assert_allclose(ps, m @ p @ m.T)


def test_contact_face_speed():
    """The contact's face normal speed from the FK of the ticks around the touch is U."""
    rng = np.random.default_rng(1)
    times, pos, vel, _, _ = struck_flight(rng, 0.0)
    c = paddle_finder(times[-1]).first_contact(
        np.concatenate([pos[0], vel[0]]), times[0], times[0], times[-1]
    )
    assert c is not None and c.surface_speed == pytest.approx(U, abs=1e-9)


def test_restitution_prior_beats_the_anchor_alone_and_degrades_gracefully():
    right, names = errors(with_e(ALPHA))
    none, _ = errors(with_e(ALPHA, 0.0))
    high, names_high = errors(with_e(ALPHA + 2 * E_SIGMA))
    low, _ = errors(with_e(ALPHA - 2 * E_SIGMA))
    far, names_far = errors(with_e(0.5))
    print()
    for label, e in (('prior, e right', right), ('no prior', none), ('prior, e + 2 sigma', high),
                     ('prior, e - 2 sigma', low), ('prior, e = 0.5', far)):
        print(_line(label, e))
    print(f'hypotheses committed: e right {sum(n.startswith("contact_e3") for n in names)}/100 '
          f'contact_e3, e + 2 sigma {sum(n.startswith("contact_e3") for n in names_high)}/100, '
          f'e = 0.5 {sum(n.startswith("contact_e3") for n in names_far)}/100')
    # The prior's spread on v_n+ is 0.01 x ~3.7 m/s = 3.7 cm/s; with the ~5.8 cm/s of 3 frames
    # that is ~3.1 cm/s, and from 1 frame on the jump is known.
    assert rms(right[3]) < 0.04 and rms(right[3]) < 0.7 * rms(none[3])
    for n in (1, 2, 4, 5):
        assert rms(right[n]) < rms(none[n])
    assert median1(right) < 0.05 and median1(right) < 0.3 * median1(none)
    # 2 sigma off: biased by ~2 sigma x the data's weight, but not broken.
    for e in (high, low):
        assert rms(e[3]) < 1.3 * rms(none[3])
        assert median1(e) < 0.15
    # Far off: the flat contact hypothesis takes over (the data reject the law).
    assert sum(n.startswith('contact_e3') for n in names_far) < 10
    assert rms(far[3]) < 1.2 * rms(none[3])
