"""What real camera drivers send: encodings, lens distortion, free-running stereo stamps."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from juggler_vision.ball_observer import BallTracker, Measurement
from juggler_vision.blob_detection import detect_full_frame
from juggler_vision.frame_pairing import FrameAssembler
from juggler_vision.image_encoding import (
    BAYER_ENCODINGS,
    SUPPORTED_ENCODINGS,
    UnsupportedEncoding,
    mosaic,
    to_mono8,
)
from juggler_vision.lens_distortion import LensModel
from juggler_vision.stereo_matching import StereoBallDetector
from juggler_vision.synthetic import make_rig, render_discs

BALL_UV, BALL_R = (301.37, 187.62), 9.0


def _encode(rgb: np.ndarray, encoding: str, pad: int = 0, bigendian: bool = False) -> tuple:
    """(data, step) of an 8-bit RGB image in ``encoding``, rows padded by ``pad`` bytes."""
    if encoding in ('rgb8', 'bgr8', 'rgba8', 'bgra8'):
        order = {'r': 0, 'g': 1, 'b': 2}
        chans = [rgb[..., order[c]] if c in order else np.full(rgb.shape[:2], 255, np.uint8)
                 for c in encoding[:-1]]
        pix = np.stack(chans, axis=-1).reshape(rgb.shape[0], -1)
    elif encoding.startswith('bayer_'):
        pix = mosaic(rgb, encoding[6:10])
    else:
        pix = (rgb.astype(float) @ [0.299, 0.587, 0.114]).round().astype(np.uint8)
    if encoding.endswith('16'):
        pix = (pix.astype(np.uint16) * 257).astype('>u2' if bigendian else '<u2')
        pix = pix.view(np.uint8).reshape(rgb.shape[0], -1)
    pix = np.hstack([pix, np.zeros((pix.shape[0], pad), np.uint8)])
    return pix.tobytes(), pix.shape[1]


@pytest.mark.parametrize('encoding', SUPPORTED_ENCODINGS)
@pytest.mark.parametrize('colour', [(255, 255, 255), (255, 140, 0)], ids=['white', 'orange'])
def test_the_ball_is_found_in_every_encoding(encoding, colour):
    cover = render_discs([BALL_UV], [BALL_R]).astype(float) / 255.0
    rgb = (cover[..., None] * np.array(colour, float)).round().astype(np.uint8)
    data, step = _encode(rgb, encoding, pad=6)
    grey = to_mono8(data, encoding, 640, 480, step)
    assert grey.shape == (480, 640) and grey.dtype == np.uint8
    blobs = detect_full_frame(grey).blobs
    assert len(blobs) == 1, encoding
    # binary moments of a thresholded 9 px disc are ~0.1 px off; demosaicing adds a little
    tol = 0.3 if encoding in BAYER_ENCODINGS else 0.2
    assert np.hypot(blobs[0].u - BALL_UV[0], blobs[0].v - BALL_UV[1]) < tol


@pytest.mark.parametrize('pattern', ['rggb', 'bggr', 'gbrg', 'grbg'])
def test_bayer_patterns_follow_the_ros_names(pattern):
    """A flat colour demosaics to its luma only when the ROS -> OpenCV pattern mapping is right
    (with R and B swapped the grey is 96, not 124)."""
    rgb = np.empty((32, 32, 3), np.uint8)
    rgb[...] = (200, 100, 50)
    grey = to_mono8(mosaic(rgb, pattern).tobytes(), f'bayer_{pattern}8', 32, 32, 32)
    assert abs(float(grey[8:24, 8:24].mean()) - (0.299 * 200 + 0.587 * 100 + 0.114 * 50)) < 2.0


def test_mono16_big_endian_and_bad_sizes():
    rgb = np.zeros((4, 6, 3), np.uint8)
    rgb[1, 2] = 255
    data, step = _encode(rgb, 'mono16', bigendian=True)
    assert to_mono8(data, 'mono16', 6, 4, step, is_bigendian=True)[1, 2] == 255
    assert to_mono8(data, 'mono16', 6, 4, step, is_bigendian=False)[1, 2] == 255  # 0xffff
    rgb[1, 2] = (0, 1, 0)  # 257 in 16 bits: high byte 1
    data, step = _encode(rgb, 'mono16', bigendian=True)
    assert to_mono8(data, 'mono16', 6, 4, step, is_bigendian=True)[1, 2] == 1
    with pytest.raises(ValueError, match='bytes'):
        to_mono8(data[:-1], 'mono16', 6, 4, step)


def test_unknown_encoding_is_named():
    with pytest.raises(UnsupportedEncoding, match="'yuv422'.*mono8"):
        to_mono8(bytes(8), 'yuv422', 2, 2, 4)


# --- lens distortion -----------------------------------------------------------------------
K = [610.0, 0.0, 322.5, 0.0, 608.0, 241.0, 0.0, 0.0, 1.0]
PLUMB_BOB = [-0.28, 0.09, 0.0012, -0.0008, -0.012]
RATIONAL = [0.9, -0.6, 0.0012, -0.0008, 0.1, 1.2, -0.5, 0.2]


def _lens(model: str, d, r=np.eye(3), p=None) -> LensModel:
    p = np.hstack([np.array(K).reshape(3, 3), np.zeros((3, 1))]) if p is None else p
    return LensModel(K, d, np.asarray(r).ravel(), np.asarray(p).ravel(), model)


@pytest.mark.parametrize('model,d', [('plumb_bob', PLUMB_BOB), ('rational_polynomial', RATIONAL)])
def test_raw_and_rectified_pixels_round_trip(model, d):
    angle = 0.02
    r = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    p = np.array([[600.0, 0, 320, -120.0], [0, 600.0, 240, 0], [0, 0, 1, 0]])
    lens = _lens(model, d, r, p)
    assert not lens.identity
    grid = np.array([(u, v) for u in np.linspace(30, 610, 9) for v in np.linspace(30, 450, 7)])
    raw = np.array([lens.raw_pixel(uv) for uv in grid])
    np.testing.assert_allclose(lens.rectified_pixels(raw), grid, atol=1e-3)
    assert np.max(np.abs(raw - grid)) > 5.0  # the lens really distorts


def test_lens_model_checks_its_inputs():
    assert _lens('plumb_bob', [0.0] * 5).identity
    assert LensModel([0.0] * 9, [], [0.0] * 9, [600.0, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0],
                     '').identity  # an uncalibrated driver: K and R zero, no D
    with pytest.raises(ValueError, match="'equidistant' is not supported"):
        _lens('equidistant', [0.1, 0, 0, 0])
    with pytest.raises(ValueError, match='D has 5 coefficients, rational_polynomial needs 8'):
        _lens('rational_polynomial', PLUMB_BOB)
    with pytest.raises(ValueError, match='not a rotation'):
        _lens('plumb_bob', PLUMB_BOB, r=2 * np.eye(3))


@pytest.mark.parametrize('model,d', [('plumb_bob', PLUMB_BOB), ('rational_polynomial', RATIONAL)])
def test_undistorted_centroids_land_on_the_projection(model, d):
    """Balls near the image corners, rendered through the lens: the raw centroid is pixels off,
    the undistorted one within 0.25 px of where P projects the ball (the binary moments of an
    8 px disc alone are ~0.1 px off)."""
    lens = _lens(model, d)
    truth = [(80.0, 70.0), (560.0, 420.0), (330.0, 250.0), (600.0, 60.0), (50.0, 400.0)]
    raw_err, undist_err = [], []
    for uv in truth:
        img = render_discs([uv], [8.0], lens=lens)
        blob = detect_full_frame(img).blobs
        assert len(blob) == 1
        raw_uv = np.array([blob[0].u, blob[0].v])
        raw_err.append(np.hypot(*(raw_uv - uv)))
        undist_err.append(np.hypot(*(lens.rectified_pixels(raw_uv)[0] - uv)))
    assert max(undist_err) < 0.25, undist_err
    assert max(raw_err) > 20.0, raw_err


def test_stereo_detector_triangulates_through_distorting_lenses():
    rig, p_left, p_right, _ = make_rig(fx=610.0)
    lenses = tuple(LensModel(K, PLUMB_BOB, np.eye(3).ravel(), p.ravel(), 'plumb_bob')
                   for p in (p_left, p_right))
    k_rect = p_left[:, :3]  # the raw K differs from the rectified P, as after calibration
    xs = [np.array([0.45, 0.3, 0.95]), np.array([-0.25, -0.2, 0.2]), np.array([0.1, 0.4, 0.6])]
    err_lens, err_none = [], []
    for x in xs:
        imgs = []
        for pmat, lens in zip((rig.p_left, rig.p_right), lenses):
            h = pmat[:, :3] @ x + pmat[:, 3]
            imgs.append(render_discs([(h[0] / h[2], h[1] / h[2])],
                                     [k_rect[0, 0] * 0.02 / h[2]], lens=lens))
        with_lens = StereoBallDetector(rig, lenses=lenses).process(*imgs)
        without = StereoBallDetector(rig).process(*imgs)
        assert len(with_lens.measurements) == 1
        err_lens.append(np.linalg.norm(with_lens.measurements[0].position - x))
        err_none += [np.linalg.norm(m.position - x) for m in without.measurements] or [np.inf]
    assert max(err_lens) < 0.004, err_lens  # depth: ~7 mm per px of disparity at 2 m
    assert max(err_none) > 0.04 and np.mean(err_none) > 0.02, err_none


# --- free-running cameras ------------------------------------------------------------------
def _msg(stamp_ns: int, tag: str):
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(
        sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)), tag=tag, width=1)


def _feed(assembler: FrameAssembler, events) -> None:
    for side, kind, stamp in events:
        assembler.add(side, kind, _msg(stamp, f'{side}{kind}{stamp}'))


def test_identical_stamps_pair_by_default_and_offsets_are_unpaired():
    frames, rejected = [], []
    a = FrameAssembler(frames.append, lambda r, d: rejected.append(r))
    _feed(a, [('right', 'info', 10), ('left', 'image', 10), ('right', 'image', 10),
              ('left', 'info', 10),
              ('left', 'image', 20), ('left', 'info', 20), ('right', 'image', 23),
              ('right', 'info', 23),
              ('left', 'image', 30), ('left', 'info', 30), ('right', 'info', 30),
              ('right', 'image', 30)])
    assert [(f.stamp_ns, f.left_stamp_ns, f.right_stamp_ns) for f in frames] == \
        [(10, 10, 10), (30, 30, 30)]
    assert sorted(rejected) == ['unpaired_frame', 'unpaired_frame']


def test_free_running_cameras_pair_by_nearest_stamp_within_tolerance():
    """Left at 60 Hz, right 3.1 ms later with 0.2 ms jitter, messages shuffled within a frame."""
    rng = np.random.default_rng(4)
    period, events = 16_666_667, []
    for k in range(40):
        tl = k * period
        tr = tl + 3_100_000 + int(rng.normal(0.0, 200_000))
        batch = [('left', 'image', tl), ('left', 'info', tl), ('right', 'image', tr),
                 ('right', 'info', tr)]
        if k == 17:
            batch = batch[:3]  # the right camera_info of frame 17 is lost
        events += [batch[i] for i in rng.permutation(len(batch))]
    frames, rejected = [], []
    a = FrameAssembler(frames.append, lambda r, d: rejected.append(r), tolerance_ns=5_000_000)
    _feed(a, events)
    assert len(frames) == 39 and sorted(rejected) == ['incomplete_frame', 'unpaired_frame']
    for f in frames:
        assert f.left_image.tag == f'leftimage{f.left_stamp_ns}'
        assert f.right_info.tag == f'rightinfo{f.right_stamp_ns}'
        assert 2_000_000 < f.right_stamp_ns - f.left_stamp_ns < 4_000_000
        assert f.stamp_ns == (f.left_stamp_ns + f.right_stamp_ns) // 2
    assert [f.stamp_ns for f in frames] == sorted(f.stamp_ns for f in frames)
    with pytest.raises(ValueError):
        FrameAssembler(frames.append, print, tolerance_ns=-1)


def _offset_exposures(rig, x_mid, v, dt):
    """Pixels of a ball moving at v seen by the left camera dt/2 early and the right dt/2 late."""
    uvl = rig.project(x_mid - v * dt / 2)[0]
    uvr = rig.project(x_mid + v * dt / 2)[1]
    return uvl, uvr


def test_velocity_sensitivity_removes_the_exposure_offset_bias():
    rig = make_rig()[0]
    x, v, dt = np.array([0.1, 0.05, 0.8]), np.array([1.5, -0.5, 3.0]), 0.004
    sp = rig.triangulate(*_offset_exposures(rig, x, v, dt), sigma_px=0.5)
    b = rig.velocity_sensitivity(sp.position, -dt / 2, dt / 2)
    raw_error = np.linalg.norm(sp.position - x)
    fixed_error = np.linalg.norm(sp.position - b @ v - x)
    assert raw_error > 0.02  # 1.5 m/s across, 4 ms apart: centimetres in depth
    assert fixed_error < 2e-4, (raw_error, fixed_error)
    np.testing.assert_allclose(rig.velocity_sensitivity(x, 0.0, 0.0), 0.0)


def test_observer_uses_each_cameras_exposure_time():
    """A ballistic flight seen by free-running cameras 4 ms apart: with the velocity sensitivity
    the tracked position error is the synchronized one; without it, centimetres."""
    rig = make_rig()[0]
    rng = np.random.default_rng(1)
    g, dt, rate = np.array([0.0, 0.0, -9.81]), 0.004, 60.0
    p0, v0 = np.array([-0.4, 0.1, 0.6]), np.array([1.6, 0.0, 3.2])
    errors = {}
    for compensate in (True, False):
        tracker, err = BallTracker(), []
        for k in range(30):
            t = k / rate
            x, v = p0 + v0 * t + 0.5 * g * t * t, v0 + g * t
            uvl, uvr = _offset_exposures(rig, x, v, dt)
            sp = rig.triangulate(uvl + rng.normal(0, 0.3, 2), uvr + rng.normal(0, 0.3, 2), 0.3)
            b = rig.velocity_sensitivity(sp.position, -dt / 2, dt / 2) if compensate else None
            tracker.update(t, [Measurement(sp.position, sp.covariance, -1, b)])
            if k >= 10:
                (state,) = tracker.states_at(t)
                err.append(np.linalg.norm(state.position - x))
        errors[compensate] = float(np.median(err))
    assert errors[True] < 0.003, errors
    assert errors[False] > 3 * errors[True], errors
