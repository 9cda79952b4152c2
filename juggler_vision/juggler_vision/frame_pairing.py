"""Assemble stereo frames from the four camera topics (images and camera_info of both cameras).

DDS keeps order within a topic, not across topics, so the four messages of a frame arrive in
any order. :class:`FrameAssembler` collects them by stamp and hands complete frames on in stamp
order; a frame still incomplete when a later one completes can no longer be completed, and is
reported as rejected with what it lacked. No rclpy here: messages are duck-typed
``sensor_msgs/Image`` and ``sensor_msgs/CameraInfo``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

_PARTS = ('left_image', 'right_image', 'left_info', 'right_info')
#: frames kept waiting for their missing parts (a few frame periods)
MAX_PENDING = 8


def _stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@dataclass
class StereoInputs:
    """The four messages of one frame."""

    stamp_ns: int
    left_image: Any = None
    right_image: Any = None
    left_info: Any = None
    right_info: Any = None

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
                 on_reject: Callable[[str, str], None]) -> None:
        self._on_frame, self._on_reject = on_frame, on_reject
        self._pending: dict[int, StereoInputs] = {}
        self._last_done = -1

    def add(self, side: str, kind: str, msg: Any) -> None:
        stamp = _stamp_ns(msg)
        if stamp <= self._last_done:
            self._on_reject('late_message', f'{side} {kind} stamped {stamp * 1e-9:.4f} s arrived '
                            f'after a later frame was processed; expected stamps > '
                            f'{self._last_done * 1e-9:.4f} s')
            return
        frame = self._pending.setdefault(stamp, StereoInputs(stamp))
        setattr(frame, f'{side}_{kind}', msg)
        if frame.complete():
            self._flush_until(stamp)
        elif len(self._pending) > MAX_PENDING:
            oldest = min(self._pending)
            self._give_up(self._pending.pop(oldest))

    def _give_up(self, frame: StereoInputs) -> None:
        self._on_reject('incomplete_frame', f'frame {frame.stamp_ns * 1e-9:.4f} s never got '
                        f'{", ".join(frame.missing())} (an image needs its camera_info and the '
                        f'other camera\'s pair with the identical stamp)')

    def _flush_until(self, stamp: int) -> None:
        for s in sorted(k for k in self._pending if k <= stamp):
            frame = self._pending.pop(s)
            if frame.complete():
                self._last_done = s
                self._on_frame(frame)
            else:
                self._give_up(frame)


def _image_array(image: Any, info: Any, side: str) -> np.ndarray:
    if image.encoding != 'mono8':
        raise ValueError(f'{side} image encoding is {image.encoding!r}, expected mono8')
    if (image.width, image.height) != (info.width, info.height):
        raise ValueError(f'{side} image is {image.width}x{image.height} but its camera_info '
                         f'says {info.width}x{info.height}')
    if image.step < image.width or len(image.data) != image.step * image.height:
        raise ValueError(f'{side} image data has {len(image.data)} bytes, expected step '
                         f'{image.step} x height {image.height} with step >= width {image.width}')
    pixels = np.frombuffer(bytes(image.data) if not isinstance(image.data, (bytes, bytearray))
                           else image.data, np.uint8)
    return pixels.reshape(image.height, image.step)[:, :image.width]


def _check_projection(info: Any, side: str) -> None:
    p = np.asarray(info.p, float)
    if p.size != 12 or not np.all(np.isfinite(p)) or not np.any(p[:3] != 0) or p[10] == 0:
        raise ValueError(f'{side} camera_info P is missing or zero ({p.tolist()}); expected the '
                         f'3x4 projection [fx 0 cx Tx; 0 fy cy 0; 0 0 1 0] of a calibrated camera')


def validate_frame(frame: StereoInputs) -> tuple[np.ndarray, np.ndarray]:
    """The two images as (H, W) uint8 arrays, or ValueError naming what does not fit."""
    _check_projection(frame.left_info, 'left')
    _check_projection(frame.right_info, 'right')
    return (_image_array(frame.left_image, frame.left_info, 'left'),
            _image_array(frame.right_image, frame.right_info, 'right'))
