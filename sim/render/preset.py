"""``--realism``: every effect of real footage at once, at plausible values.

:func:`realistic_options` is what ``vass render --realism`` (and a demo on realistic footage)
applies to a :class:`sim.render.footage.RenderOptions`.  The values, and why (see also
``docs/renderer.md``):

- **Companion light**: a blue status LED 15 mm behind and 10 mm left of the marker light
  (~10 px at 2.7K from 2.7 m), blinking at 1 Hz, 50 % duty -- the indicator every robot base
  has, placed where the issue's real footage had it.
- **Unclipped colour**: the marker light's strongest channel peaks at 0.6 of saturation (a short
  exposure), so a coloured light's core keeps its colour.
- **Glossy floor**: 5 % of each light's flux in a mirror image blurred over 30 mm (sealed
  concrete or vinyl seen near normal incidence).
- **Static lights**: two reference LEDs near opposite corners of the view, 2 cm above the floor.
- **Camera bump** at 40 % of the video: 0.04 deg about the camera's x axis and -0.02 deg about y
  (1.14 px at 2.7K, 2.1 mm on the LED's plane) -- the knocked tripod of the issue.  No sag and
  no stabilisation jitter: a stabilised recording is to be refused (``--stabilised`` renders
  one), and a sag is a separate option (``--sag``).
- **In-camera processing**: unsharp mask 0.6 at 1 px (GoPro's default sharpening is visibly
  strong) and temporal noise reduction 0.4 below 6 code values.
- **Vignetting**: cos^2 of the field angle (~50 % in the corners) on the floor and the lights.
- **Hand-laid tape**: lines off by 0.8 mm and wiggling by 0.8 mm (a chalk line followed by hand),
  width +-6 %, a gap every ~7 m of tape, dirt of 15 %; one of the four ceiling lamps out
  (uneven light); a chair's seat over part of the grid, outside the robots' arena; three stray
  bits of tape.
"""

from __future__ import annotations

from dataclasses import replace

from sim.render.footage import RenderOptions
from sim.render.grid import GridScene, HandLaidTape, Occluder
from sim.render.realism import (
    CameraMotion,
    CompanionLight,
    GlossyFloor,
    ImageProcessing,
    Realism,
    StaticLight,
)
from vass_base.errors import InputError

#: Plausible values of ``--realism`` (see the module's notes).
COMPANION = CompanionLight(offset=(-0.015, 0.010, 0.0), colour="blue", peak=2.0, period=1.0,
                           duty=0.5)
LED_PEAK = 0.6
GLOSSY = GlossyFloor(reflectance=0.05, blur=0.03)
STATIC_LIGHTS = (StaticLight(x=-2.3, y=-1.2), StaticLight(x=2.0, y=1.0))
BUMP_ROTATION_DEG = (0.04, -0.02, 0.0)
BUMP_AT = 0.4
PROCESSING = ImageProcessing(sharpen=0.6, sharpen_sigma=1.0, denoise=0.4, denoise_threshold=6.0)
VIGNETTING = 2.0
#: A chair's seat seen from above (m, floor frame): in view, outside the paper's circles.
CHAIR = Occluder(polygon=((1.60, 0.30), (2.05, 0.30), (2.05, 0.75), (1.60, 0.75)),
                 albedo=(0.05, 0.05, 0.06))
STRAY_TAPE = tuple(Occluder(polygon=((x, y), (x + 0.06, y + 0.01), (x + 0.055, y + 0.029),
                                     (x - 0.005, y + 0.019)), albedo=(0.80, 0.78, 0.72))
                   for x, y in ((-0.55, 0.45), (0.33, -0.72), (-1.47, -0.33)))


def realistic_floor(floor: GridScene, *, seed: int = 0) -> GridScene:
    """The floor with hand-laid tape, uneven light, a chair and stray tape (``--realism``)."""
    lighting = replace(floor.lighting, lamps=floor.lighting.lamps[:3],
                       ambient=0.25, vignetting=VIGNETTING)
    return replace(floor, hand_laid=HandLaidTape(seed=seed), lighting=lighting,
                   occluders=floor.occluders + (CHAIR, *STRAY_TAPE))


def realistic_realism(duration: float, *, seed: int = 0) -> Realism:
    """The ``--realism`` effects of :mod:`sim.render.realism` for a video of ``duration`` s."""
    if not duration > 0:
        raise InputError(f"the video's duration must be positive, got {duration} s")
    return Realism(companions=(COMPANION,), static_lights=STATIC_LIGHTS, glossy=GLOSSY,
                   motion=CameraMotion(bump_time=BUMP_AT * duration,
                                       bump_rotation=BUMP_ROTATION_DEG, seed=seed),
                   processing=PROCESSING)


def realistic_options(options: RenderOptions, duration: float) -> RenderOptions:
    """``options`` with every effect of ``--realism`` on (for ``vass render --realism`` and a
    demo on realistic footage).

    Parameters
    ----------
    options
        The render's options otherwise (clock, encoder, seed...).
    duration
        The video's length (s): the camera is bumped at 40 % of it.

    Returns
    -------
    RenderOptions
        With the companion light, unclipped colour, glossy floor, static lights, bump,
        sharpening, noise reduction, vignetting and the hand-laid floor.
    """
    room = replace(options.room, vignetting=VIGNETTING)
    led = replace(options.led, vignetting=VIGNETTING)
    return replace(options, room=room, led=led, led_peak=LED_PEAK,
                   floor=realistic_floor(options.floor, seed=options.seed),
                   realism=realistic_realism(duration, seed=options.seed))
