"""The dark arena during a run: what the camera sees when only the LED is bright.

The static part of every frame, computed once: the floor (the same floor, texture and tape as
the lit grid image, so the tape is faintly there, as it is in real footage) under a faint
ambient light, vignetted by the lens; optional static distractors (a reflection on the floor, a
second light); and the per-pixel standard deviations of the sensor noise on that background, in
the code values of each Y'CbCr plane.

Defaults, as a real arena is judged to be: a faint ambient on (no room is black: light from
under a door, monitors, standby lights; here a white surface at 0.8 % of full well, which puts
the concrete ~6 and the tape ~16 code values above the black level of 16), shot and read noise
on, and no reflection, no second light, no occlusion, no flicker (a battery-powered LED does not
flicker).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from calib.camera import Camera
from sim.render.bands import for_each_band
from sim.render.grid import FloorMap, GridScene, floor_map
from sim.render.led import LedModel, led_patch
from sim.render.yuv import noise_sigmas, rgb_to_ycbcr, subsample, transfer
from vass_base.errors import InputError


@dataclass(frozen=True)
class StaticReflection:
    """A soft bright patch on the floor (a lamp or a window reflected by a glossy floor).

    Parameters
    ----------
    x, y
        Its centre on the floor (m).
    radius
        Gaussian radius (standard deviation) on the floor (m).
    level
        Peak linear value (fraction of full well).
    """

    x: float = 1.6
    y: float = 0.9
    radius: float = 0.12
    level: float = 0.08


@dataclass(frozen=True)
class SecondLight:
    """A second small light in view (a charger's or a router's status LED): a static spot.

    Parameters
    ----------
    x, y, z
        Its position in the floor frame (m).
    model
        Its optics (size, brightness, colour).
    """

    x: float = -1.9
    y: float = 1.0
    z: float = 0.05
    model: LedModel = field(default_factory=lambda: LedModel(diameter=0.003, brightness=3.0,
                                                             colour=(0.25, 0.45, 1.0)))


@dataclass(frozen=True)
class DarkRoom:
    """The dark room's light and the sensor's noise.

    Parameters
    ----------
    ambient
        Linear value of a white floor at the image centre (fraction of full well); 0 for a
        black room.
    vignetting
        Exponent of the lens fall-off ``cos(field angle)^p``.
    reflection, second_light
        Optional static distractors.
    noise
        Shot and read noise on.
    full_well, read_noise
        Electrons at saturation and read noise (e-), as for the lit grid image.
    """

    ambient: float = 0.008
    vignetting: float = 1.0
    reflection: StaticReflection | None = None
    second_light: SecondLight | None = None
    noise: bool = True
    full_well: float = 4000.0
    read_noise: float = 2.5

    def __post_init__(self) -> None:
        if not (self.ambient >= 0 and self.full_well > 0 and self.read_noise >= 0):
            raise InputError("dark room: ambient >= 0, full_well > 0 and read_noise >= 0 are "
                             "required")


@dataclass(frozen=True)
class Background:
    """The static frame, ready for per-frame composition.

    Attributes
    ----------
    linear : (H, W, 3) float32
        Linear RGB light (fraction of full well).
    y : (H, W) float32
        Noise-free luma code values.
    cb, cr : (H/2, W/2) float32
        Noise-free chroma code values.
    sigma_y : (H, W) float32
        Noise standard deviation of the luma in code values.
    sigma_cb, sigma_cr : (H/2, W/2) float32
        Noise standard deviations of the chroma in code values (of the 2 x 2 averages).
    """

    linear: np.ndarray
    y: np.ndarray
    cb: np.ndarray
    cr: np.ndarray
    sigma_y: np.ndarray
    sigma_cb: np.ndarray
    sigma_cr: np.ndarray


_BAND_ROWS = 64


def render_background(camera: Camera, room: DarkRoom, floor: GridScene,
                      progress: bool = False, floor_pixels: FloorMap | None = None) -> Background:
    """The static dark frame seen by ``camera``.

    Parameters
    ----------
    camera
        The camera (image size must be even in both directions, as 4:2:0 needs).
    room
        Light, distractors and noise.
    floor
        The floor, its texture and tape (the robot in it is ignored: it moves, and is dark).
    progress
        Show a progress bar on stderr.
    floor_pixels
        A precomputed :func:`sim.render.grid.floor_map` of the same camera and floor.
    """
    width, height = camera.intrinsics.size
    if width % 2 or height % 2:
        raise InputError(f"image size {width}x{height} must be even for 4:2:0 video")
    if floor_pixels is None:
        floor_pixels = floor_map(camera, floor, progress=progress)
    linear = np.empty((height, width, 3), np.float32)

    def light(v0: int) -> None:
        band = slice(v0, v0 + _BAND_ROWS)
        light = room.ambient * floor_pixels.cos_field[band] ** room.vignetting
        value = floor_pixels.albedo[band] * light[..., None]
        if room.reflection is not None:
            r = room.reflection
            xy = floor_pixels.xy[band]
            d2 = (xy[..., 0] - r.x) ** 2 + (xy[..., 1] - r.y) ** 2
            value = value + (r.level * np.exp(-0.5 * d2 / r.radius**2))[..., None]
        linear[band] = value

    for_each_band(light, range(0, height, _BAND_ROWS))
    if room.second_light is not None:
        s = room.second_light
        xyz = np.array([s.x, s.y, s.z])
        patch = led_patch(camera, lambda t: np.broadcast_to(xyz, (*np.shape(t), 3)), 0.0,
                          s.model, lambda t: np.ones(np.shape(t)))
        if patch is not None:
            h, w = patch.light.shape
            linear[patch.v0:patch.v0 + h, patch.u0:patch.u0 + w] += (
                patch.light[..., None] * np.asarray(s.model.colour)).astype(np.float32)
    return background_from_linear(linear, room)


def background_from_linear(linear: np.ndarray, room: DarkRoom) -> Background:
    """Code values and noise maps of a static linear RGB frame (H, W, 3)."""
    height, width = linear.shape[:2]
    y = np.empty((height, width), np.float32)
    cb_full = np.empty((height, width), np.float32)
    cr_full = np.empty((height, width), np.float32)
    sy = np.zeros((height, width), np.float32)
    scb_full = np.zeros((height, width), np.float32)
    scr_full = np.zeros((height, width), np.float32)

    def convert(v0: int) -> None:
        band = linear[v0:v0 + _BAND_ROWS * 4].astype(float)
        yy, cb, cr = rgb_to_ycbcr(transfer(band))
        y[v0:v0 + len(band)], cb_full[v0:v0 + len(band)], cr_full[v0:v0 + len(band)] = yy, cb, cr
        if room.noise:
            s = noise_sigmas(band, room.full_well, room.read_noise)
            sy[v0:v0 + len(band)] = s[0]
            # a 2 x 2 chroma average of independent noise has half the sigma
            scb_full[v0:v0 + len(band)] = 0.5 * s[1]
            scr_full[v0:v0 + len(band)] = 0.5 * s[2]

    for_each_band(convert, range(0, height, _BAND_ROWS * 4))
    # sigma of an average: root-mean-square of the four sigmas (then halved above)
    return Background(linear=linear, y=y, cb=subsample(cb_full).astype(np.float32),
                      cr=subsample(cr_full).astype(np.float32), sigma_y=sy,
                      sigma_cb=np.sqrt(subsample(scb_full**2)).astype(np.float32),
                      sigma_cr=np.sqrt(subsample(scr_full**2)).astype(np.float32))
