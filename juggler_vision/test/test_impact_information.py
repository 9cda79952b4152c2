"""What the frames after an impact can tell about the post-impact velocity (known answers).

Positions z_k = p(t_k) + noise, isotropic sigma, 60 Hz, a long pre-impact flight, an impact by
eq. (3) along z (a horizontal paddle) at a uniformly random phase between two frames.

* Normal (vertical) speed. Position continuity ties the post-impact line to the pre-impact
  parabola at t_i, but t_i is unknown: every post-impact line meets that parabola somewhere
  (|v+ - v-| ~ 6.6 m/s makes the crossing sharp), so the constraint only moves t_i and leaves
  the two vertical unknowns (position, speed) to the n post-impact frames. The best estimate
  is then the free straight-line fit: var(v_z) = sigma^2 / sum (t_k - mean t)^2, i.e.
  sigma * 60 / sqrt(2) after 3 frames. Only a *known* impact time (the striker's pose at
  contact) anchors the line at the impact point: var = sigma^2 / sum (t_k - t_i)^2, ~half the
  RMS. The stereo frames alone cannot supply it.
* Tangential speed: eq. (3) leaves it unchanged, so the whole pre-impact flight carries it.
"""

from __future__ import annotations

import numpy as np

from juggler_vision.ball_filter import BallFilter
from juggler_vision.synthetic import bouncing_ball

FPS = 60.0
SIGMA = 1.5e-3  # m, per axis: the simulator rig's vertical noise once x is known (docs/results.md)
PRE_FRAMES = 30


def _post_impact_errors(seed: int, impacts: int, frames: tuple[int, ...]) -> dict[int, np.ndarray]:
    """Velocity error (3,) after n post-impact frames, per n, over `impacts` random phases."""
    rng = np.random.default_rng(seed)
    out: dict[int, list[np.ndarray]] = {n: [] for n in frames}
    cov = SIGMA**2 * np.eye(3)
    for _ in range(impacts):
        phase = rng.uniform(0.0, 1.0 / FPS)
        # apex 0.55 m above the paddle: falls at 3.28 m/s onto z = 0, returns to the same apex
        t_fall = np.sqrt(2 * 0.55 / 9.81)
        times = t_fall - phase - np.arange(PRE_FRAMES, 0, -1) / FPS
        times = np.concatenate([times, t_fall - phase + np.arange(1, max(frames) + 1) / FPS])
        t0 = times[0]  # the state at the first frame, on the parabola through the apex at t = 0
        p0 = np.array([0.05 * t0, -0.03 * t0, 0.55 - 0.5 * 9.81 * t0 * t0])
        truth = bouncing_ball(p0, np.array([0.05, -0.03, -9.81 * t0]), times, paddle_z=0.0)
        assert len(truth.impact_times) == 1
        z = truth.position + rng.normal(0.0, SIGMA, truth.position.shape)
        f = BallFilter(truth.t[0], z[0], cov)
        for k in range(1, len(truth.t)):
            f.update(truth.t[k], z[k], cov)
            n = int(np.sum(truth.t[: k + 1] > truth.impact_times[0]))
            if n in out:
                out[n].append(f.x[3:] - truth.velocity[k])
    return {n: np.array(e) for n, e in out.items()}


def _free_fit_rms(n: int) -> float:
    k = np.arange(n) / FPS
    return SIGMA / np.sqrt(np.sum((k - k.mean()) ** 2))


def _known_time_rms(n: int) -> float:
    """RMS over a uniform impact phase of sigma / sqrt(sum (t_k - t_i)^2) (line through the impact
    point)."""
    phases = (np.arange(200) + 0.5) / 200 / FPS
    var = [SIGMA**2 / np.sum((phase + np.arange(n) / FPS) ** 2) for phase in phases]
    return float(np.sqrt(np.mean(var)))


def test_post_impact_normal_speed_is_the_free_fit_bound():
    errs = _post_impact_errors(seed=7, impacts=160, frames=(3, 4, 5))
    for n, e in errs.items():
        rms_z = float(np.sqrt(np.mean(e[:, 2] ** 2)))
        rms_h = float(np.sqrt(np.mean(np.sum(e[:, :2] ** 2, axis=1))))
        free, known = _free_fit_rms(n), _known_time_rms(n)
        print(
            f"{n} frames: v_z RMS {1e2 * rms_z:.2f} cm/s; free fit {1e2 * free:.2f}, known t_i "
            f"{1e2 * known:.2f}; "
            f"tangential {1e2 * rms_h:.2f} cm/s (free fit {1e2 * free * np.sqrt(2):.2f})"
        )
        # the filter reaches the vision-only bound (within Monte-Carlo scatter, ~8 % here) ...
        assert 0.8 * free < rms_z < 1.2 * free
        # ... which a known impact time would roughly halve
        assert known < 0.6 * free
        # continuity of the tangential velocity (eq. 3) keeps it far better than a free fit
        assert rms_h < 0.4 * free * np.sqrt(2)
