"""The picture under an action shot: the lit grid image, read and checked against the video."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vass_base.errors import InputError


def read_background(path: str | os.PathLike[str], size: tuple[int, int]) -> np.ndarray:
    """An RGB (or grey) image of the video's size, for the action shots.

    Parameters
    ----------
    path
        PNG or JPEG (e.g. the renderer's ``grid.png``, or a lit frame exported from the video).
    size
        The video's (width, height) (px).

    Raises
    ------
    InputError
        Missing, unreadable, or of another size.
    """
    import cv2

    from vass_base.native_output import native_stderr_captured

    path = Path(path)
    if not path.is_file():
        raise InputError(f"background image {str(path)!r} does not exist")
    with native_stderr_captured():  # libpng's own "Read Error" line on a truncated file
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"background image {str(path)!r} cannot be read; give a PNG or JPEG")
    if image.shape[1] != size[0] or image.shape[0] != size[1]:
        raise InputError(f"background image {str(path)!r} is {image.shape[1]}x{image.shape[0]} "
                         f"but the video is {size[0]}x{size[1]}")
    if image.ndim == 3:
        image = cv2.cvtColor(image[:, :, :3], cv2.COLOR_BGR2RGB)
    return np.ascontiguousarray(image)
