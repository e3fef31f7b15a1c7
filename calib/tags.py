"""The camera from floor tags: the corners of AprilTags at measured places on the floor.

Each floor tag's four corners have known floor-frame positions (its ``[x, y, yaw]`` and size,
``tags.json``), so the tags do what a grid's intersections do: the same robust fit
(:func:`calib.grid.fit.fit_camera_to_points`, the same priors on the intrinsics and the same
statistics), in the floor frame the tags define.  What they constrain:

- **pose**: two tags (8 corners) fix the six pose parameters with the lens profile's
  intrinsics held (:data:`MIN_POSE_TAGS`);
- **intrinsics**: focal length and principal point are refined (each under its prior) from
  :data:`MIN_INTRINSICS_TAGS` tags on, and the distortion too when the tags reach
  :data:`DISTORTION_REACH` of the way from the image's centre to its corners; how well
  depends on how far they spread over the image (the fit's coverage and its predicted error
  say it).  With fewer, the lens profile's intrinsics are kept and said to be.

  Why the distortion needs the tags' reach: a few tags near the middle cannot tell the
  distortion's shape from the pose; what they give it is their noise and the priors.
  Measured (``benchmarks/bench_tags.py``, five 15 cm tags within 46 % of the way to the
  corners, 2.7K, the renderer's own lens profile), the plane 0.3 m up: everything refined
  0.14 mm (a still) to 0.30 mm (the video's lit frames) RMS off, the focal length and
  principal point alone 0.16 to 0.19 mm, the pose alone 0.01 mm; with the AprilTag quad fit's
  noisier corners, everything refined was 1.65 mm off.
  An explicit ``refine`` (``--refine``) is taken as given.

Geometry only: the corners come in as pixels (the detection is :mod:`vass.tags.detect`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from calib.camera import Intrinsics
from calib.grid.fit import CameraFit, FitConfig, PointLabels, fit_camera_to_points
from vass_base.errors import InputError

#: Tags that fix the camera's pose (the intrinsics held at the lens profile's).
MIN_POSE_TAGS = 2
#: Tags from which the intrinsics are refined too.
MIN_INTRINSICS_TAGS = 4
#: Part of the way from the image's centre to its corners (the farthest tag corner's) from
#: which the floor tags refine the distortion as well as the focal length and principal
#: point (see the module).
DISTORTION_REACH = 0.6
#: The pinhole's parameters, refined from :data:`MIN_INTRINSICS_TAGS` tags on.
PINHOLE = ("fx", "fy", "cx", "cy")
#: A tag's corners closer than this to the image edge are not used (px): the lens profile is
#: least certain there and a partly cut tag is refused by the detector anyway.
EDGE_MARGIN_PX = 4.0
LABELS = PointLabels(points="floor tag corners", few_points=4 * MIN_INTRINSICS_TAGS,
                     coverage="the floor tags cover", scale="floor tags' places and sizes")


def image_reach(uv: np.ndarray, intrinsics: Intrinsics) -> float:
    """How far (0 at the principal point, 1 at the image's corners) the farthest of the
    pixels ``uv`` (N, 2) lies."""
    centre = np.array([intrinsics.cx, intrinsics.cy])
    corners = np.array([[0.0, 0.0], [intrinsics.width, 0.0], [0.0, intrinsics.height],
                        [intrinsics.width, intrinsics.height]])
    half_diagonal = float(np.max(np.linalg.norm(corners - centre, axis=1)))
    return float(np.max(np.linalg.norm(np.asarray(uv, dtype=float) - centre, axis=1))
                 / half_diagonal)


def tag_corner_points(corners: list[tuple[tuple[float, float], ...]]) -> np.ndarray:
    """(4 N, 3) floor points (m, z = 0) of N tags' corners (each four (x, y))."""
    xy = np.asarray(corners, dtype=float).reshape(-1, 2)
    return np.column_stack([xy, np.zeros(len(xy))])


def fit_camera_to_tags(floor_corners: np.ndarray, uv: np.ndarray, intrinsics: Intrinsics,
                       config: FitConfig | None = None) -> tuple[CameraFit, str]:
    """Fit the camera to floor tags' corners.

    Parameters
    ----------
    floor_corners : (4 N, 3) array
        The corners' floor positions (m), four per tag, in the detector's order.
    uv : (4 N, 2) array
        Their refined pixels.
    intrinsics
        The lens profile to start from.
    config
        The fit's options; its ``refine`` is replaced by the pose only with fewer than
        :data:`MIN_INTRINSICS_TAGS` tags, and (when None) by the pinhole's parameters only if
        the tags do not reach :data:`DISTORTION_REACH` of the way to the image's corners.

    Returns
    -------
    CameraFit, str
        The fit, and a sentence saying what the tags determined.

    Raises
    ------
    InputError
        Fewer than :data:`MIN_POSE_TAGS` tags.
    """
    config = config or FitConfig()
    floor_corners = np.asarray(floor_corners, dtype=float).reshape(-1, 3)
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    n_tags = len(uv) // 4
    if n_tags < MIN_POSE_TAGS:
        raise InputError(f"{n_tags} floor tag(s) seen; the camera's pose needs at least "
                         f"{MIN_POSE_TAGS} floor tags of the tags file in view (its intrinsics "
                         f"{MIN_INTRINSICS_TAGS} or more, spread over the image)")
    if n_tags < MIN_INTRINSICS_TAGS:
        config = replace(config, refine=())
        said = (f"{n_tags} floor tags: the pose only, the intrinsics held at the lens profile "
                f"(refining them needs {MIN_INTRINSICS_TAGS} or more tags spread over the image)")
    else:
        said = (f"{n_tags} floor tags: the pose and the intrinsics (each under its prior; "
                "the coverage and the predicted error say how well)")
        reach = image_reach(uv, intrinsics)
        if config.refine is None and reach < DISTORTION_REACH:
            config = replace(config, refine=PINHOLE)
            said = (f"{n_tags} floor tags: the pose and the intrinsics, focal length and "
                    f"principal point (each under its prior), the distortion held at the lens "
                    f"profile's: the tags reach {100 * reach:.0f} % of the way to the image's "
                    f"corners, refining it needs {100 * DISTORTION_REACH:.0f} % (or --refine)")
        if config.refine == ():
            said = f"{n_tags} floor tags: the pose only (as asked)"
    fit = fit_camera_to_points(floor_corners, uv, intrinsics, config, labels=LABELS)
    return fit, said
