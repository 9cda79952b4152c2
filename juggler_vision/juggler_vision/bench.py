"""Cost of the camera processing and the observer, medians over repeats (`python -m
juggler_vision.bench`).

Stereo pair (640x480 mono8, one ball, synthetic rig at 2 m): window path and full-frame path of
blob detection + pairing + triangulation. Observer: `BallTracker.update`'s CPU time per frame
of a 6 s juggle, plain Kalman updates and, separately, the frames of an impact re-fit (median
and max), vision only and with the striker's joint states (a paddle that meets the ball: the
graph's re-fit, with contact candidates); `states_at` per call, without and with the striker
(the contact search that carries a state through an impact).
Image path (one 640x480 image): a Bayer mosaic demosaiced to grey (image_encoding), the whole
image rectified with cv2.remap against one blob centroid mapped by LensModel (lens_distortion),
and the connected components of a thresholded image with 16-bit and 32-bit labels
(blob_detection). Batched Kalman prediction (flight_batch) of 1 and 32 candidates.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Callable

import cv2
import numpy as np

from juggler_description.striker_surface import Surface
from juggler_interfaces.ballistics import GRAVITY

from . import flight_batch
from .ball_observer import BallTracker
from .image_encoding import mosaic, to_mono8
from .lens_distortion import LensModel
from .stereo_matching import StereoBallDetector
from .striker_contact import BALL_RADIUS, StrikerContact
from .synthetic import bouncing_ball, make_rig, noisy_measurements, render_stereo


def _median_us(fn, repeats: int) -> float:
    fn()  # warm-up (imports, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(times))


def _median_cpu_us(fn, repeats: int) -> float:
    """Median CPU time (us, this process, all threads) of one call: OpenCV spreads an image over
    threads, whose wall time on a loaded machine says more about the load than the call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return 1e6 * float(np.median(times))


PADDLE_Z, PADDLE_E = 0.3, 0.8  # the bench juggle's paddle plane (ball centre at impact), e


def _refitting(tracker: BallTracker) -> bool:
    return any(tr.filt.refitting for tr in tracker._tracks)


def juggle_paddle(apex_z: float, impacts: list[float]) -> tuple[Callable[[np.ndarray], Surface],
                                                                 np.ndarray, np.ndarray]:
    """A horizontal paddle, one joint (its height), that meets the bench juggle's ball at each
    impact moving up at the speed synthetic.bouncing_ball gives it (the periodic juggle: eq. 3
    returns v_z to -v_z) and stands still between impacts: its surface (for StrikerContact) and
    joint states (500 Hz times, heights), which the loop feeds up to each frame as the node
    does."""
    vz = -math.sqrt(2.0 * GRAVITY * (apex_z - PADDLE_Z))
    speed = vz * (1.0 - 2.0 / (1.0 + PADDLE_E))
    face_z = PADDLE_Z - BALL_RADIUS
    axes = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])

    def surface(q) -> Surface:
        return Surface('paddle', np.array([0.0, 0.0, q[0]]), np.array([0.0, 0.0, 1.0]), axes,
                       (0.3, 0.3))

    ticks = np.arange(0.0, 6.0, 0.002)
    hits = np.asarray(impacts)
    s = ticks - hits[np.argmin(np.abs(ticks[:, None] - hits[None, :]), axis=1)]
    return surface, ticks, face_z + speed * np.clip(s, -0.03, 0.03)


def bench(repeats: int = 200, balls: int = 1) -> dict[str, float]:
    rig = make_rig()[0]
    xs = [np.array([0.1 - 0.2 * k, 0.05, 0.8 - 0.1 * k]) for k in range(balls)]
    left, right = render_stereo(rig, xs)
    priors = [(k, x) for k, x in enumerate(xs)]
    det = StereoBallDetector(rig)
    out = {
        'stereo_full_frame_us': _median_us(lambda: det.process(left, right), repeats),
    }

    def window():
        det._frames_since_full = 0  # keep it on the window path for the measurement
        det.process(left, right, priors)

    out['stereo_window_us'] = _median_us(window, repeats)

    # Observer: a 60 Hz juggle, every update's CPU time, split into plain frames and the frames
    # of an impact re-fit (each frame one is open in, its last included); vision only (the
    # re-fit's peak search) and with a paddle the joint states move (the graph's re-fit, whose
    # contact candidates replace the peak search).
    times = np.arange(0.0, 6.0, 1.0 / 60.0)
    p0 = np.array([0.0, 0.0, 0.8])
    truth = bouncing_ball(p0, np.array([0.05, -0.03, 0.0]), times, PADDLE_Z, PADDLE_E)
    meas = noisy_measurements(rig, truth.position, 0.5, np.random.default_rng(0))
    tracker = BallTracker()
    paddle, ticks, heights = juggle_paddle(p0[2], truth.impact_times)
    for label, finder in (('', None), ('_striker', StrikerContact(paddle, 1))):
        trk = BallTracker()
        plain, refit = [], []
        j = 0
        for k, t in enumerate(times):
            while finder is not None and j < len(ticks) and ticks[j] <= t:
                finder.add_joint_state(float(ticks[j]), [float(heights[j])])
                j += 1
            before = _refitting(trk)
            t0 = time.process_time()
            trk.update(t, [meas[k]], finder)
            dt = time.process_time() - t0
            (refit if before or _refitting(trk) else plain).append(dt)
        out[f'observer_update{label}_cpu_us'] = 1e6 * float(np.median(plain))
        for stat, fn in (('', np.median), ('_max', np.max)):
            out[f'observer_update_refit{label}{stat}_cpu_us'] = (
                1e6 * float(fn(refit)) if refit else float('nan'))
        out[f'observer_update{label}_mean_cpu_us'] = 1e6 * float(np.mean(plain + refit))
        if finder is None:
            tracker = trk
    t_last = times[-1]
    out['observer_states_at_us'] = _median_us(lambda: tracker.states_at(t_last + 0.01), repeats)
    # With the striker (the node's default, predict_impacts): the Buehgler paddle's forward
    # kinematics at the ticks the contact search needs, 500 Hz joint states.
    from juggler_description.striker_surface import striker_model
    model = striker_model('buehgler')
    striker = StrikerContact(model.surface, len(model.joint_names))
    for t in np.arange(t_last - 1.0, t_last + 0.002, 0.002):
        striker.add_joint_state(float(t), [0.0, -np.pi / 2, 0.0])
    out['observer_states_at_striker_us'] = _median_us(
        lambda: tracker.states_at(t_last + 0.01, striker), repeats)
    return out


def bench_image_path(repeats: int = 200) -> dict[str, float]:
    """Median CPU cost (us) of the per-image steps that image_encoding, lens_distortion,
    blob_detection and flight_batch compare in their docstrings (see the module doc)."""
    rig = make_rig()[0]
    grey = render_stereo(rig, [np.array([0.1, 0.05, 0.8])])[0]
    h, w = grey.shape
    raw = mosaic(np.dstack([grey, grey // 2, np.zeros_like(grey)]), 'rggb')
    out = {'bayer_rggb8_to_mono8_cpu_us': _median_cpu_us(
        lambda: to_mono8(raw.tobytes(), 'bayer_rggb8', w, h, w), repeats)}
    k = np.array([[500.0, 0.0, (w - 1) / 2], [0.0, 500.0, (h - 1) / 2], [0.0, 0.0, 1.0]])
    d = np.array([-0.25, 0.08, 0.001, -0.001, 0.0])
    lens = LensModel(k.ravel(), d, np.eye(3).ravel(), np.hstack([k, np.zeros((3, 1))]).ravel(),
                     'plumb_bob')
    map1, map2 = cv2.initUndistortRectifyMap(k, d, np.eye(3), k, (w, h), cv2.CV_16SC2)
    out['rectify_image_remap_cpu_us'] = _median_cpu_us(
        lambda: cv2.remap(grey, map1, map2, cv2.INTER_LINEAR), repeats)
    centroid = np.array([[400.3, 100.7]])
    out['rectify_centroid_cpu_us'] = _median_cpu_us(lambda: lens.rectified_pixels(centroid),
                                                    repeats)
    _, binary = cv2.threshold(grey, 128, 255, cv2.THRESH_BINARY)
    for name, ltype in (('labels_16bit_cpu_us', cv2.CV_16U), ('labels_32bit_cpu_us', cv2.CV_32S)):
        out[name] = _median_cpu_us(lambda lt=ltype: cv2.connectedComponentsWithStatsWithAlgorithm(
            binary, 8, lt, cv2.CCL_DEFAULT), repeats)
    for n in (1, 32):
        x, p = np.zeros((n, 6)), np.repeat(np.eye(6)[None], n, axis=0)
        s = np.full(n, 1.0 / 60.0)
        out[f'flight_batch_predict_{n}_cpu_us'] = _median_cpu_us(
            lambda x=x, p=p, s=s: flight_batch.predict(x, p, s, 1e-5), repeats)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeats', type=int, default=200)
    ap.add_argument('--balls', type=int, default=1)
    args = ap.parse_args(argv)
    results = {**bench(args.repeats, args.balls), **bench_image_path(args.repeats)}
    for name, us in results.items():
        print(f'{name:40s} {us:10.1f} us')


if __name__ == '__main__':
    main()
