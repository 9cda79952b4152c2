"""The camera topics read from their CDR bytes (``raw=True`` subscriptions): an Image's pixels in
place, a CameraInfo decoded once while its calibration is unchanged.

Why: rclpy builds a typed ``sensor_msgs/Image`` field by field and copies its 300 KB of pixels
into an ``array.array`` (~55 us an image), and a typed ``CameraInfo`` costs ~30 us to build,
four of them each frame, although a real camera's camera_info is the same calibration in every
message but its stamp (docs/results.md, issue 11).

* :class:`ImageView`: the fields the processor reads (``header``, ``height``, ``width``,
  ``encoding``, ``is_bigendian``, ``step``) and ``data`` as a uint8 numpy view of the bytes
  (no copy);
* :class:`CameraInfoCache`: per camera, the bytes after the stamp (frame_id, size, distortion,
  K, R, P, binning, ROI, and the encapsulation header) compared with the last message's; while
  they are equal the message decoded then is reused (``calibration``: the same object, so the
  processor knows its checks and its rig still hold), and only the stamp is read. A changed
  calibration is decoded again, by the ``deserialize`` it is given (rclpy's: the typed message,
  exactly what a typed subscription would have delivered).

Bytes that do not decode raise ``ValueError``. The CDR reading is
:mod:`juggler_interfaces.cdr_views`'s. No ROS import here.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from juggler_interfaces.cdr_views import CdrReader, Header

#: CDR encapsulation (4 bytes), then the header's stamp (sec, nanosec: 8 bytes)
_STAMP_END = 12


class ImageView:
    """``sensor_msgs/Image`` as the stereo processor reads it, ``data`` in place."""

    __slots__ = ('header', 'height', 'width', 'encoding', 'is_bigendian', 'step', 'data')

    def __init__(self, data: bytes) -> None:
        r = CdrReader(data)
        self.header = r.header()
        self.height = r.uint32()
        self.width = r.uint32()
        self.encoding = r.string()
        self.is_bigendian = r.uint8()
        self.step = r.uint32()
        n = r.uint32()
        if r.pos + n > r.end:
            raise ValueError(f'CDR image data ends at byte {r.end}, its {n} bytes need '
                             f'{r.pos + n}')
        self.data = np.frombuffer(data, np.uint8, n, r.pos)


class CameraInfoView:
    """One CameraInfo message: its own ``header``, every other field from ``calibration``
    (the message decoded when this calibration first came)."""

    __slots__ = ('header', 'calibration')

    def __init__(self, header: Header, calibration: Any) -> None:
        self.header, self.calibration = header, calibration

    def __getattr__(self, name: str) -> Any:
        return getattr(self.calibration, name)


class CameraInfoCache:
    """CameraInfo bytes -> :class:`CameraInfoView`, one camera's calibration decoded once."""

    def __init__(self, deserialize: Callable[[bytes], Any]) -> None:
        """deserialize: CDR bytes -> the typed message (ValueError for bytes that do not decode)."""
        self._deserialize = deserialize
        self._key: tuple[bytes, bytes] | None = None
        self._calibration: Any = None
        self.decoded = 0    # how many times the calibration was decoded (changed)

    def view(self, data: bytes) -> CameraInfoView:
        header = CdrReader(data).header()
        key = (data[:4], data[_STAMP_END:])
        if key != self._key:
            self._calibration = self._deserialize(data)
            self._key = key
            self.decoded += 1
        return CameraInfoView(header, self._calibration)
