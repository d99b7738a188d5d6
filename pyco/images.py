"""Image files (ground textures) checked and read: a regular file, not empty, a size range.

:func:`read_image` is the one reader of image files: the file is read bounded (not a FIFO or a
device), a PNG's declared size is checked before it is decoded (a small file can declare a
gigapixel image), and the decoded image must have sides of :data:`MIN_SIDE` to
:data:`MAX_SIDE` pixels.  Every problem is a one-line ``ValueError`` naming the file; the
scenario check (:meth:`pyco.components.options.Observer.problems`) calls it before any run, so
a bad texture is a refusal, not a failed run or sweep point.
"""

from __future__ import annotations

import os
import struct

import numpy as np

from .errors import printable

#: an image file is at most this large
MAX_IMAGE_BYTES = 256 * 1024 * 1024
#: the sides of an image, in pixels
MIN_SIDE, MAX_SIDE = 2, 16384
_PNG = b"\x89PNG\r\n\x1a\n"


def _expected() -> str:
    return f"expected an image file (PNG, JPEG, ...) of {MIN_SIDE} to {MAX_SIDE} pixels a side"


def _check_sides(width: int, height: int, where: str) -> None:
    if not (MIN_SIDE <= width <= MAX_SIDE and MIN_SIDE <= height <= MAX_SIDE):
        raise ValueError(f"{where}: an image of {width}x{height} pixels, {_expected()}")


def read_image(path) -> np.ndarray:
    """The image file ``path`` in grey levels (``uint8``, ``(height, width)``); else a one-line ValueError."""
    import cv2

    from .safeio import UnreadableFile, read_bytes

    where = printable(os.fspath(path))
    try:
        data = read_bytes(path, limit=MAX_IMAGE_BYTES, what="image file")
    except UnreadableFile as exc:
        raise ValueError(printable(str(exc))) from None
    if not data:
        raise ValueError(f"{where}: an empty file, {_expected()}")
    if data[:8] == _PNG and len(data) >= 24:  # the size the header declares, before decoding
        width, height = struct.unpack(">II", data[16:24])
        _check_sides(width, height, where)
    log = cv2.utils.logging
    level = log.getLogLevel()
    log.setLogLevel(log.LOG_LEVEL_SILENT)  # OpenCV's own "[ERROR:0@...]" lines: pyco says it in one line
    try:
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE)
    except cv2.error:
        img = None
    finally:
        log.setLogLevel(level)
    if img is None or img.ndim != 2:
        raise ValueError(f"{where}: cannot be read as an image, {_expected()}")
    _check_sides(img.shape[1], img.shape[0], where)
    return img


def image_problem(path) -> str | None:
    """What is wrong with the image file ``path`` (one line), or None."""
    try:
        read_image(path)
    except ValueError as exc:
        return str(exc)
    return None
