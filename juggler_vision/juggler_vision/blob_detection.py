"""Ball blobs in one thresholded mono8 image (Rizzi & Koditschek 1992, sec. 2.3).

The paper's camera processing is "a first order moment computation applied to a small window of
a threshold-sampled (that is, binary valued) image": white balls on a black background, so a
threshold separates them and the centroid of the binary blob is the ball's image.

Two paths:

* window path (`detect_in_window`): a square window around a predicted pixel position, sized from
  the expected blob radius plus the prediction uncertainty. Cheap (tens of microseconds), used for
  every tracked ball every frame.
* full-frame path (`detect_full_frame`): `cv2.connectedComponentsWithStats` over the whole image
  (over the crop that holds every pixel above the threshold, which gives the same components),
  to acquire new balls and re-acquire lost ones (the dearer path: run only when needed).

Both run every candidate through the same area and shape checks, so a spurious blob (a
reflection, a bright arm part, two balls merged in the image) is rejected with a reason instead
of being reported as a ball.

Pixel convention (the one of OpenCV and of sensor_msgs/CameraInfo): the centre of pixel
(row i, column j) is at (u, v) = (j, i); u right, v down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import cv2
import numpy as np

# Fill ratio of an ideal disc in its bounding box (pi r^2 / (2r)^2).
DISC_FILL = math.pi / 4.0


@dataclass(frozen=True)
class BlobConfig:
    """What a ball blob looks like. Defaults: 0.02 m ball, 1-3 m away, fx 500-700 px.

    threshold: grey level above which a pixel is "ball" (mono8).
    min_area, max_area: accepted blob area in pixels; see `from_geometry`.
    max_aspect: largest accepted bounding-box aspect ratio (long side / short side). A disc is 1;
        two merged balls approach 2.
    min_fill, max_fill: accepted area / bounding-box area. A disc fills pi/4 = 0.785 of its box;
        small discs are pixelated so the band is wide; a filled rectangle is 1.0, a ring or a
        thin diagonal streak much less.
    window_margin_px: added to the window half-size beyond the expected blob radius, to cover
        the error of the predicted pixel position.
    weighted: False uses binary first-order moments (the paper); True weights each above-threshold
        pixel by its grey level, which is more precise on antialiased renders but biased by
        shading.
    """

    threshold: int = 128
    min_area: float = 17.0  # = from_geometry() defaults
    max_area: float = 924.0
    max_aspect: float = 1.5
    min_fill: float = 0.55
    max_fill: float = 0.95
    window_margin_px: float = 12.0
    weighted: bool = False

    @staticmethod
    def from_geometry(
        focal_px: tuple[float, float] = (500.0, 700.0),
        distance_m: tuple[float, float] = (1.0, 3.0),
        ball_radius_m: float = 0.02,
        area_slack: float = 0.5,
        **kwargs: float,
    ) -> BlobConfig:
        """Area range from the pinhole model: blob radius r_px = f * R / Z.

        area_slack widens the band (0.5: from half the smallest to 1.5x the largest disc area), for
        thresholding that eats or adds an edge ring and for balls just outside the stated range.
        """
        r_min = min(focal_px) * ball_radius_m / max(distance_m)
        r_max = max(focal_px) * ball_radius_m / min(distance_m)
        return BlobConfig(
            min_area=(1.0 - area_slack) * math.pi * r_min**2,
            max_area=(1.0 + area_slack) * math.pi * r_max**2,
            **kwargs,
        )

    @property
    def max_radius_px(self) -> float:
        return math.sqrt(self.max_area / math.pi)


@dataclass(frozen=True)
class Blob:
    """An accepted ball image: centroid (first-order moments), area and shape."""

    u: float
    v: float
    area: float
    bbox: tuple[int, int, int, int]  # x, y, width, height in full-image pixels
    aspect: float
    fill: float


@dataclass(frozen=True)
class Rejection:
    """A candidate blob that failed a check, with the reason (for diagnostics counters)."""

    u: float
    v: float
    area: float
    reason: str


@dataclass
class Detections:
    blobs: list[Blob] = field(default_factory=list)
    rejected: list[Rejection] = field(default_factory=list)


def _check_image(image: np.ndarray) -> None:
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        got = getattr(image, 'shape', None), getattr(image, 'dtype', type(image).__name__)
        raise ValueError(f'expected a 2-D uint8 (mono8) image, got shape/dtype {got}')


def _classify(
    stats_row: Sequence[int], cfg: BlobConfig
) -> str | None:
    """Area and shape checks on one component's (x, y, w, h, area). None means accepted."""
    x, y, w, h, area = (int(s) for s in stats_row)
    if area < cfg.min_area:
        return f'area {area} px < min {cfg.min_area:.0f}'
    if area > cfg.max_area:
        return f'area {area} px > max {cfg.max_area:.0f}'
    aspect = max(w, h) / min(w, h)
    if aspect > cfg.max_aspect:
        return f'aspect {aspect:.2f} > max {cfg.max_aspect:.2f}'
    fill = area / float(w * h)
    if not cfg.min_fill <= fill <= cfg.max_fill:
        return f'fill {fill:.2f} outside [{cfg.min_fill:.2f}, {cfg.max_fill:.2f}]'
    return None


def _components(
    patch: np.ndarray, x0: int, y0: int, full_shape: tuple[int, int], cfg: BlobConfig,
    exact_offset: bool = False,
) -> Detections:
    """Label the thresholded patch, check every component, centroid the good ones.

    (x0, y0) is the patch's top-left corner in the full image. A component touching the image
    border is rejected: part of the ball is outside the image, so its centroid is biased. A
    component touching only the window border (not the image border) is also rejected, because
    the window cut it; the caller then falls back to a bigger window or the full frame.

    exact_offset: the centroids to the bit as labelling the whole image gives them (the
    full-frame search labels only the crop around the bright pixels): OpenCV's centroid is the
    integer sum of the pixel coordinates over the area, so the crop's sum is recovered exactly
    from its centroid and shifted by area x offset, where adding the offset to the crop's
    centroid would change the last bits.
    """
    _, binary = cv2.threshold(patch, cfg.threshold, 255, cv2.THRESH_BINARY)
    # 16-bit labels are cheaper (docs/results.md, python -m juggler_vision.bench); they hold up
    # to 65535 components, which only noise exceeds.
    ltype = (
        cv2.CV_16U if binary.size < 2 * 65535 or cv2.countNonZero(binary) < 65535 else cv2.CV_32S
    )
    n, labels, stats, cents = cv2.connectedComponentsWithStatsWithAlgorithm(
        binary, 8, ltype, cv2.CCL_DEFAULT
    )
    out = Detections()
    ph, pw = patch.shape
    img_h, img_w = full_shape
    rows = stats.tolist()     # Python ints, once (not one numpy scalar at a time)
    for k in range(1, n):
        x, y, w, h, area = rows[k]
        if exact_offset:
            cu = (round(float(cents[k, 0]) * area) + area * x0) / area
            cv_ = (round(float(cents[k, 1]) * area) + area * y0) / area
        else:
            cu, cv_ = float(cents[k, 0]) + x0, float(cents[k, 1]) + y0
        if x + x0 == 0 or y + y0 == 0 or x + x0 + w == img_w or y + y0 + h == img_h:
            out.rejected.append(Rejection(cu, cv_, area, 'touches image border'))
            continue
        if x == 0 or y == 0 or x + w == pw or y + h == ph:
            out.rejected.append(Rejection(cu, cv_, area, 'cut by window border'))
            continue
        reason = _classify(rows[k], cfg)
        if reason is not None:
            out.rejected.append(Rejection(cu, cv_, area, reason))
            continue
        if cfg.weighted:
            # Grey-weighted first-order moments over this component only (other blobs in the
            # bounding box are masked out).
            roi = np.where(labels[y : y + h, x : x + w] == k, patch[y : y + h, x : x + w], 0)
            m = cv2.moments(roi)
            if exact_offset:      # the whole image's sum: the offset joins the integer first
                cu = m['m10'] / m['m00'] + (x + x0)
                cv_ = m['m01'] / m['m00'] + (y + y0)
            else:
                cu = m['m10'] / m['m00'] + x + x0
                cv_ = m['m01'] / m['m00'] + y + y0
        out.blobs.append(
            Blob(
                cu, cv_, float(area), (x + x0, y + y0, w, h), max(w, h) / min(w, h), area / (w * h)
            )
        )
    return out


def foreground_bounds(image: np.ndarray, threshold: int) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1): the pixels above ``threshold`` with at least one pixel of background
    around them (clipped to the image; x0, y0 even), None when there are none.

    Row maxima, then column maxima of those rows (numpy's reductions: ~30 us a 640 x 480 image,
    where labelling the whole image cost ~0.9 ms, docs/results.md)."""
    rows = np.flatnonzero(image.max(axis=1) > threshold)
    if rows.size == 0:
        return None
    ya, yb = int(rows[0]), int(rows[-1])
    cols = np.flatnonzero(image[ya:yb + 1].max(axis=0) > threshold)
    xa, xb = int(cols[0]), int(cols[-1])
    h, w = image.shape
    # the corner on even pixels: OpenCV labels in 2 x 2 blocks, so the crop's blocks are the
    # whole image's and its components come in the same order
    return max(xa - 1, 0) & ~1, max(ya - 1, 0) & ~1, min(xb + 2, w), min(yb + 2, h)


def detect_full_frame(image: np.ndarray, cfg: BlobConfig = BlobConfig()) -> Detections:
    """All ball blobs in the whole image (acquisition / re-acquisition).

    Only the crop around the pixels above the threshold is labelled: its border is background
    or the image border, so it has the whole image's components, stats and (exact_offset)
    centroids, and no component touches a crop border that is not the image's."""
    _check_image(image)
    bounds = foreground_bounds(image, cfg.threshold) if image.size else None
    if bounds is None:
        return Detections()
    x0, y0, x1, y1 = bounds
    return _components(image[y0:y1, x0:x1], x0, y0, image.shape, cfg, exact_offset=True)


def window_bounds(
    center_uv: tuple[float, float], half_size: int, shape: tuple[int, int]
) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) of a square window clipped to the image, None when fully outside."""
    u, v = center_uv
    if not (math.isfinite(u) and math.isfinite(v)):
        return None
    h, w = shape
    x0, y0 = max(0, int(round(u)) - half_size), max(0, int(round(v)) - half_size)
    x1, y1 = min(w, int(round(u)) + half_size + 1), min(h, int(round(v)) + half_size + 1)
    if x1 <= x0 or y1 <= y0:
        return None
    return x0, y0, x1, y1


def detect_in_window(
    image: np.ndarray,
    center_uv: tuple[float, float],
    cfg: BlobConfig = BlobConfig(),
    radius_px: float | None = None,
    margin_px: float | None = None,
) -> Detections:
    """Ball blobs in a window around a predicted pixel position (the paper's windowed moments).

    The window half-size is the expected blob radius (default: the largest accepted) plus a margin
    for the prediction error (default cfg.window_margin_px). All accepted blobs in the window are
    returned, nearest the prediction first, so the caller can resolve two balls in one window.
    """
    _check_image(image)
    r = cfg.max_radius_px if radius_px is None else radius_px
    m = cfg.window_margin_px if margin_px is None else margin_px
    bounds = window_bounds(center_uv, int(math.ceil(r + m)) + 1, image.shape)
    if bounds is None:
        return Detections()
    x0, y0, x1, y1 = bounds
    det = _components(image[y0:y1, x0:x1], x0, y0, image.shape, cfg)
    u, v = center_uv
    det.blobs.sort(key=lambda b: (b.u - u) ** 2 + (b.v - v) ** 2)
    return det
