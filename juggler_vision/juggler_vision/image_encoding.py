"""Camera images in the encodings real drivers publish -> the mono8 grey image the blob finder
takes.

The paper's camera processing thresholds a grey image (sec. 2.3); real drivers (camera_ros,
spinnaker, usb_cam, v4l2_camera) publish ``sensor_msgs/Image`` in one of these encodings
(names of ``sensor_msgs/image_encodings.hpp``):

* ``mono8``: used as is (no copy);
* ``mono16``: the high byte (``>> 8``), so a 16-bit white is 8-bit white and the grey-level
  ``threshold`` keeps its meaning; ``is_bigendian`` is honoured;
* ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``: luma (ITU-R BT.601, ``cv2.cvtColor`` to grey). A white
  ball is 255, an orange one (255, 128, 0) is 151, both above the default threshold 128;
* ``bayer_rggb8``, ``bayer_bggr8``, ``bayer_gbrg8``, ``bayer_grbg8`` and their ``16`` versions:
  demosaiced straight to grey by ``cv2.cvtColor`` (its cost per image: docs/results.md,
  ``python -m juggler_vision.bench``). Thresholding the raw mosaic would skip that step but
  gives a checkerboard for any ball that is not white (each pixel sees one colour), so the
  blob's shape checks would fail on an orange ball.

OpenCV names a Bayer pattern by the second row's first two pixels (its historical convention);
ROS names it by the first row's. So ROS ``bayer_rggb8`` is OpenCV ``BayerBG`` (cv_bridge does the
same); the test mosaics a known colour image in each pattern and checks the grey comes back.

An encoding outside this list raises :class:`UnsupportedEncoding` (a ValueError naming the
encoding and the supported ones); the node counts it as ``unsupported_encoding``.
No ROS import: the image arrives as its fields.
"""

from __future__ import annotations

import cv2
import numpy as np

_COLOUR = {
    'rgb8': (3, cv2.COLOR_RGB2GRAY),
    'bgr8': (3, cv2.COLOR_BGR2GRAY),
    'rgba8': (4, cv2.COLOR_RGBA2GRAY),
    'bgra8': (4, cv2.COLOR_BGRA2GRAY),
}
#: ROS Bayer pattern (first row) -> OpenCV demosaic code to grey (named by the second row)
_BAYER = {
    'rggb': cv2.COLOR_BayerBG2GRAY,
    'bggr': cv2.COLOR_BayerRG2GRAY,
    'gbrg': cv2.COLOR_BayerGR2GRAY,
    'grbg': cv2.COLOR_BayerGB2GRAY,
}
BAYER_ENCODINGS = tuple(f'bayer_{p}{bits}' for bits in (8, 16) for p in _BAYER)
SUPPORTED_ENCODINGS = ('mono8', 'mono16', *_COLOUR, *BAYER_ENCODINGS)


class UnsupportedEncoding(ValueError):
    """The image's encoding is not one the stereo processor can read."""


def bytes_per_pixel(encoding: str) -> int:
    """Bytes of one pixel in ``encoding``; UnsupportedEncoding for an unknown one."""
    if encoding == 'mono8' or encoding in BAYER_ENCODINGS[:4]:
        return 1
    if encoding == 'mono16' or encoding in BAYER_ENCODINGS[4:]:
        return 2
    if encoding in _COLOUR:
        return _COLOUR[encoding][0]
    raise UnsupportedEncoding(f'image encoding {encoding!r} is not supported; expected one of '
                              f'{", ".join(SUPPORTED_ENCODINGS)}')


def _rows(data: bytes | bytearray | memoryview | np.ndarray, height: int, step: int) -> np.ndarray:
    buf = data if isinstance(data, np.ndarray) else np.frombuffer(data, np.uint8)
    return buf.reshape(height, step)


def to_mono8(data, encoding: str, width: int, height: int, step: int,
             is_bigendian: bool = False) -> np.ndarray:
    """(height, width) uint8 grey image from an Image's fields.

    Raises UnsupportedEncoding for an unknown encoding and ValueError when the data does not fit
    width, height and step.
    """
    bpp = bytes_per_pixel(encoding)
    if step < width * bpp or len(data) != step * height:
        raise ValueError(f'{encoding} image data has {len(data)} bytes, expected step {step} x '
                         f'height {height} with step >= width {width} x {bpp} bytes per pixel')
    rows = _rows(data, height, step)[:, :width * bpp]
    if bpp == 2:
        words = rows.view('>u2' if is_bigendian else '<u2')
        grey8 = (words >> 8).astype(np.uint8)
        if encoding == 'mono16':
            return grey8
        return cv2.cvtColor(grey8, _BAYER[encoding[6:10]])
    if encoding == 'mono8':
        return rows
    if encoding in _COLOUR:
        channels, code = _COLOUR[encoding]
        return cv2.cvtColor(np.ascontiguousarray(rows).reshape(height, width, channels), code)
    return cv2.cvtColor(np.ascontiguousarray(rows), _BAYER[encoding[6:10]])


def mosaic(rgb: np.ndarray, pattern: str) -> np.ndarray:
    """The raw Bayer image a sensor with ``pattern`` (ROS naming: 'rggb', ...) takes of ``rgb``.

    For tests and the second driver's cameras: each pixel keeps the one colour its filter passes.
    """
    if pattern not in _BAYER:
        raise ValueError(f'Bayer pattern {pattern!r} unknown; expected one of {", ".join(_BAYER)}')
    index = {'r': 0, 'g': 1, 'b': 2}
    out = np.empty(rgb.shape[:2], rgb.dtype)
    for k, colour in enumerate(pattern):
        dy, dx = divmod(k, 2)
        out[dy::2, dx::2] = rgb[dy::2, dx::2, index[colour]]
    return out
