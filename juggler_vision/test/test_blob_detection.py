"""Blob detection on synthetic antialiased discs with known sub-pixel centres."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_vision.blob_detection import (
    BlobConfig,
    _components,
    detect_full_frame,
    detect_in_window,
)
from juggler_vision.synthetic import render_discs


@pytest.mark.parametrize('radius', [4.0, 8.0, 14.0])
def test_centroid_subpixel_accuracy(radius):
    rng = np.random.default_rng(int(radius))
    errs, errs_w = [], []
    for _ in range(40):
        u, v = rng.uniform(50, 590), rng.uniform(50, 430)
        img = render_discs([(u, v)], [radius])
        (b,) = detect_full_frame(img).blobs
        (bw,) = detect_full_frame(img, BlobConfig(weighted=True)).blobs
        errs.append(np.hypot(b.u - u, b.v - v))
        errs_w.append(np.hypot(bw.u - u, bw.v - v))
        assert abs(b.area - np.pi * radius**2) < 2.0 * np.pi * radius  # within one edge ring
    print(f'r={radius}: binary max {max(errs):.3f} px, grey-weighted max {max(errs_w):.3f} px')
    # Binary moments quantise the edge: RMS well under the 0.5 px noise the observer assumes.
    assert np.sqrt(np.mean(np.square(errs))) < 0.1 and max(errs) < 0.2
    assert np.sqrt(np.mean(np.square(errs_w))) < 0.06 and max(errs_w) < 0.12


@pytest.mark.parametrize('weighted', [False, True])
def test_full_frame_crop_is_the_whole_image_labelled(weighted):
    """The full-frame search labels only the crop around the bright pixels: the same blobs and
    rejections, centroids to the bit, as labelling the whole image; balls at the image border,
    bright specks, overlapping and cut discs, an empty image."""
    rng = np.random.default_rng(7)
    cfg = BlobConfig(weighted=weighted)
    for case in range(300):
        n = int(rng.integers(0, 5))
        centres = [(rng.uniform(-5, 645), rng.uniform(-5, 485)) for _ in range(n)]
        img = render_discs(centres, list(rng.uniform(3, 15, n)))
        for _ in range(int(rng.integers(0, 4))):      # specks: rejected by area or shape
            y, x = int(rng.integers(0, 480)), int(rng.integers(0, 640))
            img[y:y + int(rng.integers(1, 4)), x:x + int(rng.integers(1, 30))] = 255
        whole = _components(img, 0, 0, img.shape, cfg)
        crop = detect_full_frame(img, cfg)
        assert crop.blobs == whole.blobs and crop.rejected == whole.rejected, case
    assert detect_full_frame(np.zeros((480, 640), np.uint8)).blobs == []


def test_window_matches_full_frame():
    img = render_discs([(200.3, 150.7), (400.6, 300.2)], [6.0, 9.0])
    full = detect_full_frame(img).blobs
    for b in full:
        (w, *_) = detect_in_window(img, (b.u + 5.0, b.v - 4.0)).blobs
        assert (w.u, w.v, w.area) == pytest.approx((b.u, b.v, b.area))


def test_window_returns_nearest_first_and_cut_blob_rejected():
    img = render_discs([(300.0, 200.0), (318.0, 200.0)], [5.0, 5.0])
    det = detect_in_window(img, (317.0, 200.0), radius_px=5.0, margin_px=20.0)
    assert [round(b.u) for b in det.blobs] == [318, 300]
    det = detect_in_window(img, (300.0, 200.0), radius_px=3.0, margin_px=10.0)  # cuts the neighbour
    assert len(det.blobs) == 1 and any('window border' in r.reason for r in det.rejected)


def test_window_outside_image_is_empty():
    img = render_discs([(100.0, 100.0)], [5.0])
    assert detect_in_window(img, (-500.0, 100.0)).blobs == []
    assert detect_in_window(img, (float('nan'), 100.0)).blobs == []


def test_spurious_blobs_rejected_with_reasons():
    img = render_discs([(320.0, 240.0)], [8.0])  # the ball
    img[50:70, 50:70] = 255  # a square reflection: fill 1.0
    img[100:103, 300:360] = 255  # a streak: aspect 20
    img[400:402, 500:502] = 255  # a speck: area 4
    img[300:400, 50:150] = 255  # a big bright part: area 10000
    img[0:10, 600:610] = 255  # touches the image border
    merged = render_discs([(500.0, 100.0), (512.0, 100.0)], [7.0, 7.0])  # two balls in one blob
    img = np.maximum(img, merged)
    det = detect_full_frame(img)
    assert [(round(b.u), round(b.v)) for b in det.blobs] == [(320, 240)]
    reasons = ' | '.join(r.reason for r in det.rejected)
    for word in ('fill', 'aspect', '< min', '> max', 'image border'):
        assert word in reasons, reasons
    assert len(det.rejected) == 6


def test_area_range_from_geometry():
    cfg = BlobConfig.from_geometry(focal_px=(600.0, 600.0), distance_m=(1.0, 3.0))
    r_far, r_near = 600 * 0.02 / 3.0, 600 * 0.02 / 1.0
    assert cfg.min_area < np.pi * r_far**2 < np.pi * r_near**2 < cfg.max_area
    default = BlobConfig.from_geometry()
    assert (default.min_area, default.max_area) == pytest.approx(
        (BlobConfig().min_area, BlobConfig().max_area), abs=1.0
    )


@pytest.mark.parametrize(
    "bad", [np.zeros((480, 640), np.float32), np.zeros((480, 640, 3), np.uint8), [[0]]]
)
def test_bad_image_rejected(bad):
    with pytest.raises(ValueError, match='mono8'):
        detect_full_frame(bad)
