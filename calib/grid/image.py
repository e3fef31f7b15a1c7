"""Image preparation for grid detection: grey levels, exposure checks, scale pyramid, contrast.

Functions on arrays only (no file I/O).  Grey levels are float32 in [0, 1].
"""

from __future__ import annotations

import cv2
import numpy as np

from vass_base.errors import InputError

# A lit frame of a taped floor has tape/floor contrast of tens of grey levels; below this
# standard deviation (in [0, 1] units, about 1.5 grey levels of 8 bits) the frame is blank.
BLANK_STD = 0.006
# Fraction of clipped pixels above which the exposure has destroyed the tape edges.
SATURATED_FRACTION = 0.5


def as_gray(image: np.ndarray) -> np.ndarray:
    """Grey levels (H, W) float32 in [0, 1] of an image (H, W), (H, W, 3) or (H, W, 4).

    Colour images are taken as RGB and weighted as ITU-R BT.601 luma (the Y that video codecs
    store); uint8, uint16 and float images in [0, 1] are accepted.
    """
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] in (3, 4):
        image = image[:, :, :3]
    elif image.ndim != 2:
        raise InputError(f"expected a grey or RGB image, got an array of shape {image.shape}")
    if image.dtype == np.uint8:
        scale = 1.0 / 255.0
    elif image.dtype == np.uint16:
        scale = 1.0 / 65535.0
    elif np.issubdtype(image.dtype, np.floating):
        scale = 1.0
    else:
        raise InputError(f"unsupported image pixel type {image.dtype}; use 8- or 16-bit images")
    gray = image.astype(np.float32) * np.float32(scale)
    if gray.ndim == 3:
        gray = gray @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
    return np.ascontiguousarray(gray)


def check_exposure(gray: np.ndarray, what: str = "the image") -> None:
    """Raise :class:`InputError` if ``gray`` is mostly saturated or blank (no contrast)."""
    if not np.all(np.isfinite(gray)):
        raise InputError(f"{what} contains non-finite pixel values")
    step = max(1, int(np.sqrt(gray.size / 250_000)))
    sample = gray[::step, ::step]
    clipped = float(np.mean(sample >= 0.995))
    if clipped > SATURATED_FRACTION:
        raise InputError(f"{what} is saturated ({100 * clipped:.0f} % of pixels clipped white): "
                         "lower the exposure or the lighting and film the grid again")
    if float(sample.std()) < BLANK_STD:
        level = float(sample.mean()) * 255
        kind = "dark" if level < 40 else "uniform"
        raise InputError(f"{what} is blank ({kind}, mean level {level:.0f}/255, no contrast): "
                         "give a frame of the floor grid filmed with the lights on")


def downsample(gray: np.ndarray, factor: int) -> np.ndarray:
    """Area-average ``gray`` by an integer ``factor`` (pixel (0, 0) of the result covers
    pixels 0..factor-1 of the input; its centre is at input coordinate (factor - 1) / 2)."""
    if factor <= 1:
        return gray
    height, width = gray.shape
    return cv2.resize(gray, (width // factor, height // factor), interpolation=cv2.INTER_AREA)


def normalise_contrast(gray: np.ndarray, sigma: float) -> np.ndarray:
    """Local zero-mean, unit-contrast image: ``(I - mean) / std`` over a Gaussian window.

    Removes uneven lighting (vignetting, lamp fall-off) before ridge detection, so that one
    threshold holds over the whole frame.  ``sigma`` (px) should span a few grid cells.
    """
    mean = cv2.GaussianBlur(gray, (0, 0), sigma)
    deviation = gray - mean
    spread = np.sqrt(cv2.GaussianBlur(deviation * deviation, (0, 0), sigma))
    floor = max(float(np.median(spread)) * 0.05, 1e-4)
    return deviation / (spread + floor)
