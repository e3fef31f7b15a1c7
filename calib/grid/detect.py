"""Find the floor grid in a lit image: tape crossings, their lattice indices, sub-pixel positions.

Steps (each in its own module):

1. grey levels, exposure check (:mod:`calib.grid.image`);
2. on a copy downsampled to ~700 px across, local contrast normalisation, the tape's polarity
   and width from the scale of the strongest ridges, and candidate crossings where both
   Hessian eigenvalues have the ridge's sign (:mod:`calib.grid.ridges`,
   :mod:`calib.grid.crossings`);
3. lattice indexing of the candidates in undistorted pixels (:mod:`calib.grid.lattice`);
4. tape centres along every grid line at full resolution and a local straight-line fit on
   each side of every site, intersected (:mod:`calib.grid.intersections`).

The camera's lens (its profile) is used only to straighten the lines; a profile that is a
little off (a unit's focal length and centre differ by ~1 % and ~10 px) bends a line by far
less than a hundredth of a pixel over the one-cell reach of a local fit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.camera import Intrinsics
from calib.grid.crossings import crossing_candidates
from calib.grid.homography import apply_homography
from calib.grid.image import as_gray, check_exposure, downsample, normalise_contrast
from calib.grid.intersections import (
    Intersections,
    TapeSamples,
    intersect_lines,
    sample_tape_lines,
)
from calib.grid.lattice import Lattice, index_lattice, orient_lattice
from calib.grid.ridges import (
    crossing_strength,
    estimate_tape_appearance,
    hessian_eigenvalues,
    refine_tape_scale,
)
from calib.grid.tape import CENTRE_METHODS
from calib.grid.undistort import distort_pixels, undistort_pixels
from vass_base.errors import InputError

# The coarse analysis runs on a copy about this many pixels across.
COARSE_SIZE = 700
# Gaussian scale of the crossing detector, in units of the tape's ridge scale.
CROSSING_SCALE = 2.0
# Fewest lattice sites that make a grid.
MIN_SITES = 12


@dataclass(frozen=True)
class GridDetectionConfig:
    """Options of :func:`detect_grid`.

    Parameters
    ----------
    centre_method
        Tape-centre estimator on the profiles, ``"edges"`` (default, the most precise measured)
        or ``"centroid"``.
    smoothing
        Gaussian smoothing of the full-resolution image before profiles are taken (px);
        None: from the tape's width (see :func:`calib.grid.intersections.default_smoothing`).
    profile_step
        Spacing of the profiles along each line (px).
    """

    centre_method: str = "edges"
    smoothing: float | None = None
    profile_step: float = 3.0

    def __post_init__(self) -> None:
        if self.centre_method not in CENTRE_METHODS:
            raise InputError(f"unknown tape-centre method {self.centre_method!r}; use one of "
                             f"{', '.join(CENTRE_METHODS)}")


@dataclass(frozen=True)
class GridDetection:
    """The grid found in an image.

    Attributes
    ----------
    indices : (N, 2) int array
        Lattice index (i, j) of each intersection; i along the line family closest to image +u,
        j towards the top of the image, (0, 0) the bottom-left corner of the detected lattice.
    uv : (N, 2) array
        Sub-pixel intersection positions (distorted px).
    sigma : (N,) array
        Their standard deviation per coordinate from the line fits (px).
    candidates : (M, 2) array
        All candidate crossings of the coarse stage (px), for diagnostics.
    lattice : Lattice
        The coarse lattice (homography in undistorted px of the given intrinsics).
    samples : TapeSamples
        The tape-centre measurements.
    polarity : int
        +1 bright tape on a darker floor, -1 dark tape.
    tape_width_px : float
        Median measured tape width (px).
    image_size : tuple of int
        (width, height) of the image (px).
    """

    indices: np.ndarray
    uv: np.ndarray
    sigma: np.ndarray
    candidates: np.ndarray
    lattice: Lattice
    samples: TapeSamples
    polarity: int
    tape_width_px: float
    image_size: tuple[int, int]

    @property
    def cell_px(self) -> float:
        """Median grid cell size (px)."""
        return self.lattice.cell_px


def _image_box(intrinsics: Intrinsics) -> tuple[float, float, float, float]:
    w, h = intrinsics.width, intrinsics.height
    border = np.array([[u, v] for u in np.linspace(0, w - 1, 9) for v in (0, h - 1)]
                      + [[u, v] for v in np.linspace(0, h - 1, 9) for u in (0, w - 1)], float)
    und = undistort_pixels(intrinsics, border)
    und = und[np.all(np.isfinite(und), axis=1)]
    return (float(und[:, 0].min()), float(und[:, 1].min()), float(und[:, 0].max()),
            float(und[:, 1].max()))


def detect_grid(image: np.ndarray, intrinsics: Intrinsics,
                config: GridDetectionConfig | None = None,
                what: str = "the image") -> GridDetection:
    """Detect the taped floor grid and measure its intersections.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) array
        The lit grid (uint8, uint16 or float in [0, 1]; colour as RGB).
    intrinsics
        The camera profile (its lens straightens the lines; its size must match the image).
    config
        Options (:class:`GridDetectionConfig`).
    what
        How to name the image in error messages.

    Raises
    ------
    InputError
        Wrong image size, blank or saturated image, no grid found.
    """
    config = config or GridDetectionConfig()
    gray = as_gray(image)
    height, width = gray.shape
    intrinsics.check_image_size(width, height, what)
    check_exposure(gray, what)

    factor = max(1, int(round(max(width, height) / COARSE_SIZE)))
    small = downsample(gray, factor)
    normalised = normalise_contrast(small, small.shape[1] / 15.0)
    # (The ridge response itself does not tell a grid from a textured floor once the contrast
    # is normalised - 0.9-1.0 for the rendered grids, 0.84 for a mottled floor: whether there
    # is a grid is decided by the lattice below.)
    appearance = refine_tape_scale(normalised, estimate_tape_appearance(normalised))
    # At the tape's own scale the middle of a crossing is flat (both tapes cover it) and the
    # noise along a single tape makes weak maxima; at twice that scale (sigma = tape width)
    # a crossing is a blob and the single tapes' response is an order of magnitude lower.
    crossing_sigma = CROSSING_SCALE * appearance.sigma
    l1, l2 = hessian_eigenvalues(normalised, crossing_sigma)
    response = crossing_strength(l1, l2, appearance.polarity)
    coarse, _ = crossing_candidates(response, max(2, int(round(1.5 * crossing_sigma))))
    candidates = coarse * factor + 0.5 * (factor - 1)
    if len(candidates) < MIN_SITES:
        raise InputError(f"no floor grid found in {what}: only {len(candidates)} possible tape "
                         "crossings; give a lit frame with the grid in view")
    undistorted = undistort_pixels(intrinsics, candidates)
    finite = np.all(np.isfinite(undistorted), axis=1)
    try:
        lattice = index_lattice(undistorted[finite], _image_box(intrinsics))
    except InputError as exc:
        raise InputError(f"no floor grid found in {what}: {exc}") from None
    if len(lattice.indices) < MIN_SITES:
        raise InputError(f"no floor grid found in {what}: only {len(lattice.indices)} crossings "
                         "lie on a regular lattice; give a lit frame with the grid in view")
    lattice = orient_lattice(lattice)

    tape_width = appearance.width * factor
    lo = lattice.indices.min(axis=0) - 1
    hi = lattice.indices.max(axis=0) + 1
    samples = sample_tape_lines(gray, lattice.homography, intrinsics,
                                (int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])), tape_width,
                                appearance.polarity, method=config.centre_method,
                                smoothing=config.smoothing, step=config.profile_step)
    ii, jj = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    sites = np.column_stack([ii.ravel(), jj.ravel()])
    found = intersect_lines(samples, sites, intrinsics, lattice.cell_px)
    found = _keep_consistent(found, lattice, intrinsics, width, height)
    if len(found.indices) < MIN_SITES:
        raise InputError(f"no floor grid found in {what}: only {len(found.indices)} "
                         "intersections could be measured along the tape lines")
    # Re-base the indices so that (0, 0) is the bottom-left of what was measured.
    shift = found.indices.min(axis=0)
    m = np.eye(3)
    m[:2, 2] = shift
    lattice = Lattice(indices=lattice.indices - shift, points=lattice.points,
                      candidates=lattice.candidates, homography=lattice.homography @ m,
                      cell_px=lattice.cell_px, residual_px=lattice.residual_px)
    samples = TapeSamples(family=samples.family,
                          line=samples.line - np.where(samples.family == 0, shift[0], shift[1]),
                          t=samples.t - np.where(samples.family == 0, shift[1], shift[0]),
                          uv=samples.uv, undistorted=samples.undistorted, width=samples.width,
                          valid=samples.valid)
    widths = samples.width[samples.valid]
    return GridDetection(indices=found.indices - shift, uv=found.uv, sigma=found.sigma,
                         candidates=candidates, lattice=lattice, samples=samples,
                         polarity=appearance.polarity,
                         tape_width_px=float(np.median(widths)) if widths.size else tape_width,
                         image_size=(width, height))


def _keep_consistent(found: Intersections, lattice: Lattice, intrinsics: Intrinsics,
                     width: int, height: int) -> Intersections:
    """Drop intersections outside the image or far (> 1/4 cell) from the lattice's prediction."""
    if len(found.indices) == 0:
        return found
    predicted = distort_pixels(intrinsics,
                               apply_homography(lattice.homography, found.indices.astype(float)))
    near = np.linalg.norm(found.uv - predicted, axis=1) < 0.25 * lattice.cell_px
    inside = ((found.uv[:, 0] >= 0) & (found.uv[:, 1] >= 0) & (found.uv[:, 0] <= width - 1)
              & (found.uv[:, 1] <= height - 1))
    keep = near & inside & np.all(np.isfinite(found.uv), axis=1)
    return Intersections(indices=found.indices[keep], uv=found.uv[keep], sigma=found.sigma[keep],
                         n_samples=found.n_samples[keep])
