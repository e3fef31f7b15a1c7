"""The LED as the camera records it: a small bright spot, blurred, smeared and clipped.

Model (linear light, fraction of the sensor's full well per pixel):

- **Size.**  A diffused LED of diameter ``D`` at distance ``z`` covers a disc of radius
  ``r = D/2 * f / z`` pixels; the lens and demosaicing blur it by a Gaussian PSF of ``psf_sigma``.
  The spot is modelled as one Gaussian with the disc's second moment, ``sigma^2 = psf^2 + r^2/4``
  (a 5 mm LED at 2.7 m: r = 1.4 px, sigma = 0.97 px).  Its flux falls as 1/z^2 and with the
  emitter's and the lens's cosines.
- **Bloom.**  Veiling glare of the lens spreads ``bloom_fraction`` of the flux into a wide
  Gaussian halo (``bloom_sigma`` px), the glow seen around any light in dark footage.
- **Saturation.**  ``brightness`` is the peak of a still spot at 3 m in units of full well (10 by
  default: a dark room's auto exposure is set by the dim floor, so the LED clips over a core of
  ~2 px radius, as in real footage).  The sensor clips at 1.
- **Exposure and rolling shutter.**  Row v integrates the moving spot over its own window
  ``[T + readout v/H, T + readout v/H + exposure]``; the integral is the average of the spot at
  ``K`` midpoint times (exact for the centroid of a uniformly moving spot, and smooth when the
  spot moves < 0.3 px between samples).  Each pixel holds the exact integral of the Gaussian
  over its square (differences of error functions), so the centroid is not aliased.
- **Flicker and occlusion.**  The flux is multiplied by a flicker factor and set to zero while
  the LED is hidden, sample by sample, so both act within an exposure as they would.
- **Colour** (:func:`marker_light_model`).  ``colour`` is the LED's relative linear RGB after
  the camera's white balance.  A narrow-band LED still reaches the other two channels through
  the overlap of the Bayer filters' pass bands and demosaicing: a red LED (~625 nm) gives
  (1, 0.18, 0.10), a green one (~525 nm) (0.20, 1, 0.30) -- green's band sits between the
  others, so it leaks both ways --, a blue one (~465 nm) (0.12, 0.25, 1), and a white
  (phosphor) LED is neutral after white balance (1, 1, 1).  A coloured LED's flux is set so its
  *weakest* channel peaks like the white LED's channels (``brightness`` x full well, 10 by
  default): the strongest channel then collects ten times more (a red LED's R is 100 x
  saturation at the centre), so the core clips in all three channels and is white in the video,
  as real footage of bright coloured LEDs shows, while the core's rim (where the weak channels
  fall below saturation first) and the bloom halo, far below saturation, carry the colour.
  4:2:0 chroma then spreads the colour over 2 x 2 pixels.
- **Size.**  A ``large`` light is a 20 mm diffuser emitting 4 x the flux of the ``small``
  (default, 10 mm) one -- the area ratio of the two diffusers at the same surface brightness --
  for monochrome or infrared markers told apart by size.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.special import ndtr

from calib.camera import Camera
from vass_base.errors import InputError


@dataclass(frozen=True)
class LedModel:
    """Optical model of the marker LED.

    Parameters
    ----------
    diameter
        Diameter of the diffused emitter (m); 5 mm is the common through-hole LED.
    psf_sigma
        Standard deviation of the lens + demosaic blur (px).
    brightness
        Peak linear value of a still spot seen from 3 m on the axis (fraction of full well).
    bloom_fraction, bloom_sigma
        Share of the flux in the glare halo, and the halo's standard deviation (px).
    colour
        Relative linear RGB of the LED after white balance ((1, 1, 1): a white LED).
    flux_scale
        Flux relative to what ``brightness`` gives this diameter (4 for a ``large`` marker
        light: a bigger diffuser at the same surface brightness, :func:`marker_light_model`).
    vignetting
        Exponent p of the lens fall-off ``cos(field angle)^p`` on the light's flux (1: the
        dark room's default, :class:`sim.render.dark_room.DarkRoom`).
    """

    diameter: float = 0.010
    psf_sigma: float = 0.7
    brightness: float = 10.0
    bloom_fraction: float = 0.06
    bloom_sigma: float = 6.0
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)
    flux_scale: float = 1.0
    vignetting: float = 1.0

    def __post_init__(self) -> None:
        if not (self.diameter >= 0 and self.psf_sigma > 0 and self.brightness >= 0
                and 0 <= self.bloom_fraction < 1 and self.bloom_sigma > 0
                and self.flux_scale > 0 and self.vignetting >= 0):
            raise InputError("LED model: diameter >= 0, psf_sigma > 0, brightness >= 0, "
                             "0 <= bloom_fraction < 1, bloom_sigma > 0 and flux_scale > 0 are "
                             "required")

    def spot_sigma(self, focal_px: float, distance: np.ndarray) -> np.ndarray:
        """Standard deviation (px) of the spot's core at ``distance`` (m)."""
        radius = 0.5 * self.diameter * focal_px / np.asarray(distance, dtype=float)
        return np.sqrt(self.psf_sigma**2 + 0.25 * radius**2)

    def reach(self) -> float:
        """Half-size (px) of the neighbourhood that holds the spot and its halo."""
        return 4.0 * self.bloom_sigma + 4.0


#: Relative linear RGB after white balance of the marker colours (see the module's notes).
LIGHT_COLOURS: dict[str, tuple[float, float, float]] = {
    "red": (1.0, 0.18, 0.10), "green": (0.20, 1.0, 0.30), "blue": (0.12, 0.25, 1.0),
    "white": (1.0, 1.0, 1.0)}
#: Diffuser diameter (m) and flux relative to the small light, by size class.
LIGHT_SIZES: dict[str, tuple[float, float]] = {"small": (0.010, 1.0), "large": (0.020, 4.0)}


def marker_light_model(colour: str | None = None, size: str | None = None,
                       base: LedModel | None = None, focal_px: float = 1465.57,
                       peak: float | None = None) -> LedModel:
    """The optics of one light of a marker (``marker.json``'s ``colour`` or ``size``).

    Parameters
    ----------
    colour
        ``red``, ``green``, ``blue`` or ``white`` (:data:`LIGHT_COLOURS`), or None.
    size
        ``small`` or ``large`` (:data:`LIGHT_SIZES`), or None (small).
    base
        The white, small light the others are derived from (default :class:`LedModel`): a
        coloured light's brightness is ``base.brightness / min(colour)`` so that its weakest
        channel saturates like the white light's; a large light has twice the diameter and 4 x
        the flux of ``base`` (``flux_scale``; its still peak changes with its wider spot).
    focal_px
        The camera's focal length (px), at which the large light's flux is 4 x the small's
        (``brightness`` is a still peak, and a wider spot of the same peak holds more flux).
    peak
        When given, the light's *strongest* channel peaks at ``peak`` (still, at 3 m; fraction
        of saturation) instead: below ~0.7 the core of a moving light is not clipped and keeps
        the light's colour (a short exposure, :func:`unclipped`).

    Raises
    ------
    InputError
        An unknown colour or size.
    """
    base = base if base is not None else LedModel()
    model = base
    if colour is not None:
        if colour not in LIGHT_COLOURS:
            raise InputError(f"light colour {colour!r} is not one of {', '.join(LIGHT_COLOURS)}")
        rgb = LIGHT_COLOURS[colour]
        model = replace(model, colour=rgb, brightness=base.brightness / min(rgb))
    if peak is not None:
        model = unclipped(model, peak)
    if size is not None:
        if size not in LIGHT_SIZES:
            raise InputError(f"light size {size!r} is not one of {', '.join(LIGHT_SIZES)}")
        small_diameter, small_flux = LIGHT_SIZES["small"]
        diameter, flux = LIGHT_SIZES[size]
        large = replace(model, diameter=diameter * base.diameter / small_diameter)
        at_3m = np.array(3.0)
        spread = (model.spot_sigma(focal_px, at_3m) / large.spot_sigma(focal_px, at_3m)) ** 2
        model = replace(large, flux_scale=float(model.flux_scale * flux / small_flux * spread))
    return model


def unclipped(model: LedModel, peak: float) -> LedModel:
    """``model`` with its strongest channel peaking at ``peak`` (still, at 3 m on the axis;
    fraction of saturation): the colour survives in the core when the sum of the light, its
    bloom and the background stays below 1."""
    if not peak > 0:
        raise InputError(f"a light's peak must be positive (fraction of saturation), got {peak}")
    return replace(model, brightness=peak / max(model.colour))


def _pixel_gauss(edges: np.ndarray, centre: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Integral over pixels of a unit 1-D Gaussian: differences of its CDF at pixel edges.

    ``edges`` (E,) pixel edges; ``centre`` and ``sigma`` (...,); returns (..., E - 1).
    """
    z = (edges - centre[..., None]) / sigma[..., None]
    cdf = ndtr(z)
    return np.diff(cdf, axis=-1)


@dataclass(frozen=True)
class SpotPatch:
    """The LED's linear light over an image window.

    Attributes
    ----------
    u0, v0
        Image position (px) of the window's top-left pixel (even, so chroma planes align).
    light : (h, w) array
        Linear light of the LED alone (fraction of full well, before the colour factor).
    """

    u0: int
    v0: int
    light: np.ndarray


def led_patch(camera: Camera, led_at: Callable[[np.ndarray], np.ndarray], frame_start: float,
              model: LedModel, flux_at: Callable[[np.ndarray], np.ndarray],
              max_step_px: float = 0.3, bloom_samples: int = 8,
              min_samples: int = 4) -> SpotPatch | None:
    """Render the LED's contribution to one frame over the window it touches.

    Parameters
    ----------
    camera
        The camera (geometry, read-out, exposure).
    led_at
        Video time (s, any shape) -> LED position (..., 3) in the floor frame (m).
    frame_start
        The frame's timestamp (video time, s).
    model
        The LED's optics.
    flux_at
        Video time (s, any shape) -> relative flux factor (flicker, occlusion; 1 = steady).
    max_step_px
        Largest motion of the spot between time samples (px).
    bloom_samples
        Time samples of the wide halo (its shape hides finer sampling).
    min_samples
        Fewest time samples per row exposure (raise it when the flux changes within the
        exposure: flicker, the start or end of an occlusion).

    Returns
    -------
    SpotPatch or None
        None when the LED's light misses the image in this frame.
    """
    intr = camera.intrinsics
    width, height = intr.size
    span = intr.readout_time + intr.exposure_time
    # where the spot goes during the frame's whole time span, to size the window
    probe_t = frame_start + np.linspace(0.0, span, 33)
    probe_xyz = led_at(probe_t)
    probe_uv = camera.project(probe_xyz)
    if not np.all(np.isfinite(probe_uv)):
        return None
    reach = model.reach()
    u_lo, v_lo = probe_uv.min(axis=0) - reach
    u_hi, v_hi = probe_uv.max(axis=0) + reach
    u0 = max(0, int(np.floor(u_lo)) & ~1)
    v0 = max(0, int(np.floor(v_lo)) & ~1)
    u1 = min(width, int(np.ceil(u_hi)) + 1)
    v1 = min(height, int(np.ceil(v_hi)) + 1)
    u1 += (u1 - u0) & 1 if u1 < width else 0
    v1 += (v1 - v0) & 1 if v1 < height else 0
    if u1 <= u0 or v1 <= v0:
        return None

    path_px = float(np.sum(np.linalg.norm(np.diff(probe_uv, axis=0), axis=1)))
    exposure_px = path_px * intr.exposure_time / span if span > 0 else 0.0
    samples = int(np.clip(np.ceil(exposure_px / max_step_px), max(1, min_samples), 512))
    rows = np.arange(v0, v1, dtype=float)
    cols_edges = np.arange(u0, u1 + 1, dtype=float) - 0.5
    row_start = frame_start + intr.rolling_shutter_delay(rows)
    light = np.zeros((v1 - v0, u1 - u0))

    for n_samples, sigma_kind, share in ((samples, "core", 1.0 - model.bloom_fraction),
                                         (min(samples, max(bloom_samples, min_samples)), "bloom",
                                          model.bloom_fraction)):
        if share <= 0:
            continue
        tau = (np.arange(n_samples) + 0.5) / n_samples * intr.exposure_time
        times = row_start[:, None] + tau[None, :]  # (rows, K)
        xyz = led_at(times)
        uv = camera.project(xyz.reshape(-1, 3)).reshape(*times.shape, 2)
        rel = xyz - camera.pose.position
        distance = np.linalg.norm(rel, axis=-1)
        axis = camera.pose.rotation[2]
        cos_lens = (rel @ axis) / distance  # field angle: vignetting of the lens
        if model.vignetting != 1.0:
            cos_lens = cos_lens ** model.vignetting
        cos_led = np.clip(-rel[..., 2] / distance, 0.0, 1.0)  # emitter faces up (Lambertian)
        sigma = (model.spot_sigma(intr.fx, distance) if sigma_kind == "core"
                 else np.full(distance.shape, model.bloom_sigma))
        nominal_sigma = model.spot_sigma(intr.fx, np.array(3.0))
        # flux such that a still core at 3 m on the axis peaks at `brightness` (continuous peak)
        flux = (model.brightness * 2 * np.pi * nominal_sigma**2 * (3.0 / distance) ** 2
                * cos_lens * cos_led * flux_at(times) * share * model.flux_scale)
        good = np.isfinite(uv).all(axis=-1)
        flux = np.where(good, flux, 0.0)
        uv = np.where(good[..., None], uv, 0.0)
        gx = _pixel_gauss(cols_edges, uv[..., 0], sigma)  # (rows, K, cols)
        gy = ndtr((rows[:, None] + 0.5 - uv[..., 1]) / sigma) - ndtr(
            (rows[:, None] - 0.5 - uv[..., 1]) / sigma)  # (rows, K)
        light += np.einsum("rk,rkc->rc", gy * flux, gx) / n_samples
    return SpotPatch(u0=u0, v0=v0, light=light)
