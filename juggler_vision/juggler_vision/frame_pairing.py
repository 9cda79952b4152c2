"""Assemble stereo frames from the four camera topics (images and camera_info of both cameras).

DDS keeps order within a topic, not across topics, so the four messages of a frame arrive in
any order. :class:`FrameAssembler` works in two steps:

1. per camera, an image and its camera_info with the identical stamp (every driver stamps the
   two alike) make a camera frame;
2. a left and a right camera frame make a stereo frame: by identical stamps (``tolerance_ns``
   0, the default: a synchronized pair, as ``stereo_image_proc`` pairs by default), or by the
   nearest stamps at most ``tolerance_ns`` apart (free-running cameras, stereo_image_proc's
   ``approximate_sync``). The tolerance must stay under half the frame period, so a camera frame
   has at most one partner and can be paired the moment it arrives.

Stereo frames go on in stamp order, stamped with the mean of the two exposure times and carrying
both (the observer accounts for the ball's motion between them, triangulation.velocity_sensitivity).
A camera frame older than the newest paired one on its side can no longer be paired (each topic
arrives in order), and is reported as rejected with what it lacked. No rclpy here: messages are
duck-typed ``sensor_msgs/Image`` and ``sensor_msgs/CameraInfo``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .image_encoding import to_mono8

_PARTS = ('left_image', 'right_image', 'left_info', 'right_info')
_SIDES = ('left', 'right')
#: camera frames kept waiting, per side, for their missing part or partner (a few frame periods)
MAX_PENDING = 8


def _stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@dataclass
class CameraFrame:
    """One camera's image and camera_info of one exposure."""

    stamp_ns: int
    image: Any = None
    info: Any = None

    def missing(self) -> list[str]:
        return [kind for kind in ('image', 'info') if getattr(self, kind) is None]


@dataclass
class StereoInputs:
    """The four messages of one stereo frame; ``stamp_ns`` is the mean of the two exposures."""

    stamp_ns: int
    left_image: Any = None
    right_image: Any = None
    left_info: Any = None
    right_info: Any = None
    left_stamp_ns: int | None = None
    right_stamp_ns: int | None = None

    def __post_init__(self) -> None:
        if self.left_stamp_ns is None:
            self.left_stamp_ns = self.stamp_ns
        if self.right_stamp_ns is None:
            self.right_stamp_ns = self.stamp_ns

    def complete(self) -> bool:
        return all(getattr(self, part) is not None for part in _PARTS)

    def missing(self) -> list[str]:
        return [part for part in _PARTS if getattr(self, part) is None]

    @property
    def dropped(self) -> bool:
        """The camera fired but lost the frame: it sent empty (0 x 0) images."""
        return self.left_image.width == 0 or self.right_image.width == 0


class FrameAssembler:
    def __init__(self, on_frame: Callable[[StereoInputs], None],
                 on_reject: Callable[[str, str], None], tolerance_ns: int = 0) -> None:
        if tolerance_ns < 0:
            raise ValueError(f'pairing tolerance must be >= 0 ns, got {tolerance_ns}')
        self._on_frame, self._on_reject = on_frame, on_reject
        self.tolerance_ns = int(tolerance_ns)
        self._pending: dict[str, dict[int, CameraFrame]] = {s: {} for s in _SIDES}
        self._last_done = {s: -1 for s in _SIDES}

    def add(self, side: str, kind: str, msg: Any) -> None:
        stamp = _stamp_ns(msg)
        if stamp <= self._last_done[side]:
            self._on_reject('late_message', f'{side} {kind} stamped {stamp * 1e-9:.4f} s arrived '
                            f'after a later frame was processed; expected stamps > '
                            f'{self._last_done[side] * 1e-9:.4f} s')
            return
        pending = self._pending[side]
        frame = pending.setdefault(stamp, CameraFrame(stamp))
        setattr(frame, kind, msg)
        if not frame.missing():
            self._pair(side, frame)
        if len(pending) > MAX_PENDING:
            self._give_up(side, pending.pop(min(pending)))

    def _pair(self, side: str, frame: CameraFrame) -> None:
        other = 'right' if side == 'left' else 'left'
        partners = [f for f in self._pending[other].values()
                    if not f.missing() and abs(f.stamp_ns - frame.stamp_ns) <= self.tolerance_ns]
        if not partners:
            return
        partner = min(partners, key=lambda f: abs(f.stamp_ns - frame.stamp_ns))
        left, right = (frame, partner) if side == 'left' else (partner, frame)
        for s, cam in (('left', left), ('right', right)):
            for stamp in sorted(k for k in self._pending[s] if k < cam.stamp_ns):
                self._give_up(s, self._pending[s].pop(stamp))
            del self._pending[s][cam.stamp_ns]
            self._last_done[s] = cam.stamp_ns
        self._on_frame(StereoInputs((left.stamp_ns + right.stamp_ns) // 2, left.image,
                                    right.image, left.info, right.info, left.stamp_ns,
                                    right.stamp_ns))

    def _give_up(self, side: str, frame: CameraFrame) -> None:
        if frame.missing():
            self._on_reject('incomplete_frame', f'{side} frame {frame.stamp_ns * 1e-9:.4f} s '
                            f'never got its {" and ".join(frame.missing())} (an image needs its '
                            'camera_info with the identical stamp)')
        else:
            match = ('the identical stamp' if self.tolerance_ns == 0 else
                     f'a stamp within {self.tolerance_ns * 1e-6:.3f} ms')
            self._on_reject('unpaired_frame', f'{side} frame {frame.stamp_ns * 1e-9:.4f} s got '
                            f'no partner from the other camera with {match} (free-running '
                            'cameras: raise the pair_tolerance parameter)')


def _image_array(image: Any, info: Any, side: str) -> np.ndarray:
    """The image as (H, W) mono8; UnsupportedEncoding or ValueError naming the side."""
    if (image.width, image.height) != (info.width, info.height):
        raise ValueError(f'{side} image is {image.width}x{image.height} but its camera_info '
                         f'says {info.width}x{info.height}')
    data = image.data
    if not isinstance(data, (bytes, bytearray, np.ndarray)):
        # rclpy's array.array('B'): read in place (bytes(data) copied the whole image); a plain
        # sequence (a message built by hand) is converted
        try:
            data = np.frombuffer(memoryview(data).cast('B'), np.uint8)
        except TypeError:
            data = bytes(data)
    try:
        return to_mono8(data, image.encoding, image.width, image.height, image.step,
                        bool(image.is_bigendian))
    except ValueError as exc:
        raise type(exc)(f'{side} {exc}') from exc


def _check_projection(info: Any, side: str) -> None:
    p = np.asarray(info.p, float)
    if p.size != 12 or not np.all(np.isfinite(p)) or not np.any(p[:3] != 0) or p[10] == 0:
        raise ValueError(f'{side} camera_info P is missing or zero ({p.tolist()}); expected the '
                         f'3x4 projection [fx 0 cx Tx; 0 fy cy 0; 0 0 1 0] of a calibrated camera')


def validate_frame(frame: StereoInputs, check_projections: bool = True
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The two images as (H, W) mono8 arrays, or ValueError naming what does not fit
    (image_encoding.UnsupportedEncoding for an encoding it cannot read).

    check_projections: False when both camera_info are ones whose P passed before (the
    processor's cached calibration)."""
    if check_projections:
        _check_projection(frame.left_info, 'left')
        _check_projection(frame.right_info, 'right')
    return (_image_array(frame.left_image, frame.left_info, 'left'),
            _image_array(frame.right_image, frame.right_info, 'right'))
