"""Pair ball blobs between the left and right images, and keep identities through crossings.

Rectified stereo (CameraInfo P with equal rows): a ball's two images lie on the same row, so
|v_l - v_r| is small, and its disparity u_l - u_r = fx B / Z is positive and bounded by the
working depths. With several balls more than one pairing can satisfy that (two balls on one
row), and in one image two balls can pass each other. The prior resolves both: each track's
3-D prediction (from the observer, eq. 2) projected into both images gives a predicted
(u_l, v_l, u_r, v_r); tracks take the pairs nearest their prediction, each blob used once.
Blobs no track claims are paired among themselves by the epipolar cost and reported with id -1.

`StereoBallDetector` runs one stereo frame: windowed detection around every prior (the cheap
path), full-frame detection when a window misses, when there is no prior, and every
`full_frame_every` frames (to acquire new balls). With lens models (lens_distortion.py) the blobs
are found in the raw (distorted) images and only their centroids are mapped to the rectified
images that P describes; the windows are placed at the prior's raw-image pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .blob_detection import Blob, BlobConfig, Detections, detect_full_frame, detect_in_window
from .lens_distortion import LensModel
from .track_association import assign
from .triangulation import StereoRig

BALL_RADIUS = 0.02  # m, ping-pong ball (docs/architecture.md)


@dataclass(frozen=True)
class StereoConfig:
    """max_dv_px: epipolar tolerance |v_l - v_r| (rectification residual + centroid noise).
    depth_range: working depths (m) -> accepted disparity range fx B / Z.
    sigma_px: centroid noise per coordinate (px), propagated into the 3-D covariance.
    max_reprojection_px: a pair whose triangulation reprojects worse than this is rejected
        (the check that replaces the row test for a non-rectified rig).
    prior_gate_px: largest distance (px, over the four coordinates) of a pair from a track's
        predicted pixels for the track to claim it.
    full_frame_every: run the full-frame search at least every this many frames (acquisition).
    area_ratio_range: accepted blob area / expected area pi (fx R / Z)^2 at the triangulated depth.
        Two balls overlapping in one image pass the shape checks at some overlaps but have about
        twice the area; a partly hidden ball has less.
    """

    max_dv_px: float = 2.0
    depth_range: tuple[float, float] = (0.5, 5.0)
    sigma_px: float = 0.5
    max_reprojection_px: float = 2.0
    prior_gate_px: float = 25.0
    full_frame_every: int = 10
    area_ratio_range: tuple[float, float] = (0.4, 1.6)


@dataclass(frozen=True)
class StereoMeasurement:
    id: int  # track id of the prior that claimed the pair, -1 if none
    position: np.ndarray  # (3,) m, rig output frame (world when the rig has a pose)
    covariance: np.ndarray  # (3, 3) m^2
    left: Blob
    right: Blob
    reprojection_error: float  # px RMS


@dataclass
class StereoFrame:
    measurements: list[StereoMeasurement] = field(default_factory=list)
    rejected: list[str] = field(default_factory=list)  # one reason per rejected blob or pair
    full_frame: bool = False  # the full-frame path ran this frame


def _epipolar_cost(rig: StereoRig, bl: Blob, br: Blob, cfg: StereoConfig, d_range) -> float:
    """dv^2 for an admissible pair, inf otherwise."""
    if not rig.rectified:
        return 0.0  # checked after triangulation by the reprojection error
    dv = bl.v - br.v
    d = bl.u - br.u
    if abs(dv) > cfg.max_dv_px or not d_range[0] <= d <= d_range[1]:
        return math.inf
    return dv * dv


def _claim(costs: np.ndarray, pairs: list[tuple[int, int]], miss: float) -> list[int]:
    """Tracks choose pairs (index into pairs or -1), no blob used twice, minimum total cost."""
    n = costs.shape[0]
    best_total, best = math.inf, [-1] * n
    choice, used_l, used_r = [-1] * n, set(), set()

    def search(k: int, total: float) -> None:
        nonlocal best_total, best
        if total >= best_total:
            return
        if k == n:
            best_total, best = total, choice.copy()
            return
        for p, (i, j) in enumerate(pairs):
            c = costs[k, p]
            if math.isfinite(c) and i not in used_l and j not in used_r:
                used_l.add(i), used_r.add(j)
                choice[k] = p
                search(k + 1, total + c)
                used_l.discard(i), used_r.discard(j)
        choice[k] = -1
        search(k + 1, total + miss)

    search(0, 0.0)
    return best


def pair_blobs(
    rig: StereoRig,
    left: list[Blob],
    right: list[Blob],
    cfg: StereoConfig = StereoConfig(),
    priors: list[tuple[int, np.ndarray]] = (),
) -> StereoFrame:
    """Stereo measurements from the blobs of one frame, ids from the priors (id, 3-D position)."""
    out = StereoFrame()
    d_range = rig.disparity_range(cfg.depth_range[0], cfg.depth_range[1]) if rig.rectified else None
    epi = np.array(
        [[_epipolar_cost(rig, bl, br, cfg, d_range) for br in right] for bl in left]
    ).reshape(len(left), len(right))
    pairs = [
        (i, j) for i in range(len(left)) for j in range(len(right)) if math.isfinite(epi[i, j])
    ]
    claimed: list[tuple[int, int, int]] = []  # (track id, i, j)
    if priors and pairs:
        gate2 = cfg.prior_gate_px**2
        costs = np.full((len(priors), len(pairs)), np.inf)
        for k, (_, x) in enumerate(priors):
            ul, vl, ur, vr, _, _ = rig.project_floats(float(x[0]), float(x[1]), float(x[2]))
            for p, (i, j) in enumerate(pairs):
                d2 = (left[i].u - ul) ** 2 + (left[i].v - vl) ** 2
                d2 += (right[j].u - ur) ** 2 + (right[j].v - vr) ** 2
                if d2 <= gate2:
                    costs[k, p] = d2
        for (tid, _), p in zip(priors, _claim(costs, pairs, 2.0 * gate2)):
            if p >= 0:
                claimed.append((tid, *pairs[p]))
    used_l = {i for _, i, _ in claimed}
    used_r = {j for _, _, j in claimed}
    rest_l = [i for i in range(len(left)) if i not in used_l]
    rest_r = [j for j in range(len(right)) if j not in used_r]
    sub = epi[np.ix_(rest_l, rest_r)] if rest_l and rest_r else np.zeros((len(rest_l), 0))
    for a, b in enumerate(assign(sub, miss_cost=4.0 * cfg.max_dv_px**2 + 1.0)):
        if b >= 0:
            claimed.append((-1, rest_l[a], rest_r[b]))
        else:
            bl = left[rest_l[a]]
            out.rejected.append(
                f"left blob ({bl.u:.1f}, {bl.v:.1f}): no right blob on its row within the "
                f"disparity range"
            )
    paired_r = {j for _, _, j in claimed}
    for j in rest_r:
        if j not in paired_r:
            out.rejected.append(f'right blob ({right[j].u:.1f}, {right[j].v:.1f}): no left partner')
    for tid, i, j in claimed:
        try:
            sp = rig.triangulate((left[i].u, left[i].v), (right[j].u, right[j].v), cfg.sigma_px)
        except ValueError as err:
            out.rejected.append(f'pair ({i}, {j}): {err}')
            continue
        if sp.reprojection_error > cfg.max_reprojection_px:
            out.rejected.append(
                f"pair ({i}, {j}): reprojection {sp.reprojection_error:.2f} px > "
                f"{cfg.max_reprojection_px}"
            )
            continue
        # Third homogeneous coordinate of K [R | t] X: the depth in the left camera (K[2] = 0 0 1).
        c0, c1, c2, c3 = rig.p_left_rows[2]
        x0, x1, x2 = sp.position.tolist()
        depth = c0 * x0 + c1 * x1 + c2 * x2 + c3
        expected = math.pi * (rig.fx * BALL_RADIUS / depth) ** 2 if depth > 0 else math.nan
        ratios = (left[i].area / expected, right[j].area / expected)
        lo, hi = cfg.area_ratio_range
        if not all(lo <= q <= hi for q in ratios):
            out.rejected.append(
                f"pair ({i}, {j}): areas {left[i].area:.0f}, {right[j].area:.0f} px vs "
                f"{expected:.0f} expected "
                f"at depth {depth:.2f} m (merged or partly hidden blob)"
            )
            continue
        out.measurements.append(
            StereoMeasurement(
                tid, sp.position, sp.covariance, left[i], right[j], sp.reprojection_error
            )
        )
    return out


def _dedupe(blobs: list[Blob]) -> list[Blob]:
    seen, out = set(), []
    for b in blobs:
        if b.bbox not in seen:
            seen.add(b.bbox)
            out.append(b)
    return out


class StereoBallDetector:
    """One stereo frame -> ball measurements: window path around priors, full frame otherwise."""

    def __init__(
        self,
        rig: StereoRig,
        blob_cfg: BlobConfig = BlobConfig(),
        cfg: StereoConfig = StereoConfig(),
        lenses: tuple[LensModel, LensModel] | None = None,
    ) -> None:
        """lenses: (left, right) raw -> rectified mappings; None: the images are rectified."""
        self.rig, self.blob_cfg, self.cfg = rig, blob_cfg, cfg
        self.lenses = lenses if lenses and not all(lens.identity for lens in lenses) else None
        self._frames_since_full = math.inf
        self._balls_seen = 0

    def _rectified(self, blobs: list[Blob], side: int) -> list[Blob]:
        """Blobs with their raw-image centroids mapped to the rectified image (bbox stays raw)."""
        if self.lenses is None or not blobs:
            return blobs
        uv = self.lenses[side].rectified_pixels(np.array([(b.u, b.v) for b in blobs]))
        return [replace(b, u=float(p[0]), v=float(p[1])) for b, p in zip(blobs, uv)]

    def _windows(
        self, image: np.ndarray, projected: list[tuple[float, ...]], side: int
    ) -> tuple[list[Blob], list[str], bool]:
        """projected: each prior's `StereoRig.project_floats` (u, v and depth of both cameras)."""
        blobs, rejected, all_found = [], [], True
        for pixels in projected:
            u, v, depth = pixels[2 * side], pixels[2 * side + 1], pixels[4 + side]
            if depth <= 0:
                all_found = False
                continue
            centre = (u, v)
            if self.lenses is not None:
                centre = self.lenses[side].raw_pixel(centre)
                if centre is None:
                    all_found = False
                    continue
            det: Detections = detect_in_window(
                image, centre, self.blob_cfg, self.rig.fx * BALL_RADIUS / depth
            )
            all_found &= bool(det.blobs)
            blobs += det.blobs
            rejected += [f'{r.reason} at ({r.u:.1f}, {r.v:.1f})' for r in det.rejected]
        return _dedupe(blobs), rejected, all_found

    def process(
        self, left: np.ndarray, right: np.ndarray, priors: list[tuple[int, np.ndarray]] = ()
    ) -> StereoFrame:
        """priors: (track id, predicted 3-D position at this frame's exposure time)."""
        rej: list[str] = []
        full = (not priors or self._frames_since_full + 1 >= self.cfg.full_frame_every
                or len(priors) < self._balls_seen)
        if not full:
            projected = [self.rig.project_floats(float(x[0]), float(x[1]), float(x[2]))
                         for _, x in priors]
            bl, rl, ok_l = self._windows(left, projected, 0)
            br, rr, ok_r = self._windows(right, projected, 1)
            rej = rl + rr
            full = not (ok_l and ok_r)  # a window missed: the ball moved (impact) or is new
        if full:
            dl, dr = detect_full_frame(left, self.blob_cfg), detect_full_frame(right, self.blob_cfg)
            bl, br = dl.blobs, dr.blobs
            rej = [f'{r.reason} at ({r.u:.1f}, {r.v:.1f})' for r in dl.rejected + dr.rejected]
            self._frames_since_full = 0
        else:
            self._frames_since_full += 1
        frame = pair_blobs(
            self.rig, self._rectified(bl, 0), self._rectified(br, 1), self.cfg, priors
        )
        if full:
            # Balls the last full frame saw: while fewer priors come (a new ball has no confirmed
            # track yet), search the full frame every frame, so the observer gets the consecutive
            # measurements it needs to confirm the new track (birth_hits).
            self._balls_seen = len(frame.measurements)
        frame.rejected = rej + frame.rejected
        frame.full_frame = full
        return frame
