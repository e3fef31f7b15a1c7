"""Camera motion during a run, found and undone from the lights that stay put.

A knocked tripod or a sagging mount turns the camera by a few hundredths of a degree: the image
moves by a pixel or two and every position after it is wrong by millimetres.  Lights that never
move (equipment LEDs, or small reference LEDs placed at the arena's corners) show it.

1. **Static lights** (:class:`StaticLightMonitor`): a whole-frame search every
   :attr:`StaticLightConfig.survey_s` seconds finds the lights; one seen within
   :attr:`StaticLightConfig.still_px` of the same place for :attr:`StaticLightConfig.still_s`
   seconds is static.  Each light is then measured every frame in a small window around its
   place (cheap: a few hundred pixels per light).  At the end a light counts as static only if
   it was found in its window in most frames from its first sighting on (a robot that waited
   at the start and then left is dropped).
2. **Steps** (:func:`find_steps`): the median of each light's positions over the
   :attr:`StaticLightConfig.step_window_s` before and after every frame; their difference
   against its own robust scatter over the run (so correlated noise, in-camera noise
   reduction or H.264's key frames, sets its own threshold).  A bump is where the lights'
   combined step is far above that scatter and above :attr:`StaticLightConfig.min_step_px`.
3. **Rotation** (:func:`fit_rotation`): a small turn of the camera about its optical centre maps
   every pixel's ray by one rotation R, whatever the depth of what it sees (``K R K^-1`` in
   pinhole terms, distortion undone first).  Two static lights determine R; the residual of
   the fit says whether the lights moved as one rotation (a light nudged by hand does not).
   With one light the rotation cannot be separated from the light's own motion: its step is
   reported in px and left uncorrected.
4. **Correction** (:func:`undo_rotation`): a pixel seen after the event is taken back to the
   calibration's camera (ray, R^-1, distortion), so the calibration maps it to the floor again.

A slow sag (a drift of the lights between steps) is fitted as a line per light over 1 s bins
and reported when its slope is far above the bins' own scatter and its change above
:attr:`StaticLightConfig.min_step_px`; it is not corrected.  A shift of the camera (not a
turn) moves near and far points differently, and is corrected only as the rotation that best
explains the static lights.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from calib.calibration import Calibration
from calib.camera import Intrinsics
from vass.detection import DetectionConfig, FrameLevels, find_spots, frame_levels

#: The tracker's bound on a centre's bias from H.264 and pixel locking (px, per axis:
#: :attr:`vass.tracking.track_video.TrackOptions.pixel_sigma_floor`).
CENTRE_BIAS_PX = 0.028


@dataclass(frozen=True)
class StaticLightConfig:
    """How static lights are found and watched, and when their motion is a step.

    Parameters
    ----------
    survey_s
        Period of the whole-frame search for lights (s).
    still_px
        A light found again within this distance (px) of its first place is still.
    still_s
        A light still over this long (s) is taken as static.
    window_px
        Half-size of the window it is measured in every frame (px).
    accept_px
        A spot in the window counts as the light within this distance (px) of its recent
        place (the median of its last :attr:`recent_frames` positions).
    recent_frames
        How many of its last positions make its recent place.
    min_coverage
        A static light must have been found in at least this share of the frames from its
        first sighting to the end.
    max_lights
        At most this many static lights are watched (the brightest).
    step_window_s
        Length of the windows before and after a frame whose medians are compared (s).
    step_sigmas
        A step is a combined step above this many times its robust scatter.  The combined
        step is the RMS over the lights of each light's step divided by its own scatter per
        axis: for noise alone its square is a chi-square of 2N degrees of freedom over N, and
        above 6^2 = 36 it has a probability below 1e-7 per window for N = 1 (less for more
        lights).
    min_step_px
        And above this RMS size (px): 3 times the tracker's per-centre bias bound, below which
        a correction could not be told from the centres' own bias.
    fit_sigmas
        The static lights moved as one rotation when the fit's RMS residual is below this many
        times the medians' noise (or :attr:`min_step_px`, whichever is larger).
    drift_min_s
        A steady drift is sought between steps at least this long (s).
    drift_bin_s
        It is fitted to the lights' medians over bins of this length (s): a line per light
        and axis whose slope, over its standard error from the bins' own scatter about it,
        must exceed :attr:`step_sigmas`, and whose change over the stretch must exceed
        :attr:`min_step_px` (RMS over the lights).
    """

    survey_s: float = 1.0
    still_px: float = 2.0
    still_s: float = 2.0
    window_px: int = 8
    accept_px: float = 4.0
    recent_frames: int = 15
    min_coverage: float = 0.8
    max_lights: int = 16
    step_window_s: float = 0.5
    step_sigmas: float = 6.0
    min_step_px: float = 3.0 * CENTRE_BIAS_PX
    fit_sigmas: float = 4.0
    drift_min_s: float = 10.0
    drift_bin_s: float = 1.0


@dataclass
class _Watched:
    """A light being watched: its first sightings and its per-frame positions."""

    first_frame: int
    sightings: list[tuple[int, float, float]]  # (frame, u, v) of the whole-frame surveys
    confirmed: bool = False
    frames: list[int] = field(default_factory=list)
    u: list[float] = field(default_factory=list)
    v: list[float] = field(default_factory=list)

    place: np.ndarray | None = None

    def recent(self, count: int) -> np.ndarray:
        """The median of its last ``count`` positions (its last sighting before any),
        recomputed every ``count // 2`` positions (a light moves by steps, not every frame)."""
        if not self.u:
            return np.array(self.sightings[-1][1:])
        if self.place is None or len(self.u) % max(1, count // 2) == 0:
            self.place = np.array([np.median(self.u[-count:]), np.median(self.v[-count:])])
        return self.place


@dataclass(frozen=True)
class StaticSeries:
    """Per-frame positions of the static lights.

    Attributes
    ----------
    frames
        (F,) the frame indices (every frame the monitor saw).
    positions
        (F, N, 2) each light's centre (px), NaN where it was not found.
    """

    frames: np.ndarray
    positions: np.ndarray

    @property
    def lights(self) -> int:
        return int(self.positions.shape[1])


class StaticLightMonitor:
    """Finds the lights that never move and measures each of them every frame.

    Parameters
    ----------
    size
        The frame's (width, height) (px).
    fps
        The video's frame rate (for the periods in seconds); None: 29.97.
    detection
        Detection settings (threshold, minimum area) as the tracker's.
    luma_max, full_range
        The video's luma range.
    config
        The monitor's settings.
    """

    def __init__(self, size: tuple[int, int], fps: float | None, detection: DetectionConfig,
                 luma_max: int = 255, full_range: bool = True,
                 config: StaticLightConfig | None = None) -> None:
        self.size = size
        self.fps = float(fps) if fps else 30000 / 1001
        self.detection = detection
        self._survey_detection = dataclasses.replace(detection, method="weighted")
        self.luma_max, self.full_range = luma_max, full_range
        self.config = config or StaticLightConfig()
        self.survey_every = max(1, round(self.config.survey_s * self.fps))
        self.lights: list[_Watched] = []
        self.frames: list[int] = []
        self._levels: FrameLevels | None = None
        self._scratch: np.ndarray | None = None
        self._count = 0

    def add(self, index: int, luma: np.ndarray) -> None:
        """Watch one frame (``index`` its number in the video)."""
        if self._count % self.survey_every == 0 or self._levels is None:
            self._levels = frame_levels(luma, self.detection, self.luma_max, self.full_range)
            if not self._levels.lit:
                self._survey(index, luma, self._levels)
        self._count += 1
        self.frames.append(index)
        levels = self._levels
        half = self.config.window_px
        for light in self.lights:
            centre = light.recent(self.config.recent_frames)
            u0, v0 = int(round(centre[0])) - half, int(round(centre[1])) - half
            best = None if levels.lit else window_centre(luma, u0, v0, 2 * half + 1,
                                                          levels.threshold)
            if best is not None and np.hypot(best[0] - centre[0], best[1] - centre[1]) \
                    > self.config.accept_px:
                best = None
            if best is not None:  # the recent place rests on measured positions only
                light.frames.append(index)
                light.u.append(best[0])
                light.v.append(best[1])

    def _survey(self, index: int, luma: np.ndarray, levels: FrameLevels) -> None:
        if self._scratch is None or self._scratch.shape != luma.shape:
            self._scratch = np.empty(luma.shape, np.uint8)
        # a place to within a tenth of a pixel is all a survey needs: no band-pass centre
        spots, _ = find_spots(luma, levels, self._survey_detection, self._scratch)
        config = self.config
        seen = set()
        for spot in spots:
            here = np.array([spot.u, spot.v])
            match = None
            for k, light in enumerate(self.lights):
                if k not in seen and np.hypot(*(light.recent(config.recent_frames) - here)) \
                        <= config.accept_px:
                    match = k
                    break
            if match is None:
                if len(self.lights) < 4 * config.max_lights:
                    self.lights.append(_Watched(index, [(index, spot.u, spot.v)]))
                    seen.add(len(self.lights) - 1)
                continue
            seen.add(match)
            light = self.lights[match]
            first = np.array(light.sightings[0][1:])
            if np.hypot(*(first - here)) <= config.still_px:
                light.sightings.append((index, spot.u, spot.v))
                if (index - light.sightings[0][0]) / self.fps >= config.still_s - 1e-9:
                    light.confirmed = True
        # a light not confirmed that a survey missed, or that wandered, is no static light
        self.lights = [light for k, light in enumerate(self.lights)
                       if light.confirmed or (k in seen and np.hypot(
                           *(np.array(light.sightings[0][1:]) - light.recent(
                               config.recent_frames))) <= config.still_px)]

    def series(self) -> StaticSeries:
        """The static lights' per-frame positions (lights found in their window in at least
        :attr:`StaticLightConfig.min_coverage` of the frames from their first sighting)."""
        frames = np.asarray(self.frames, dtype=np.int64)
        position = {int(f): n for n, f in enumerate(frames)}
        kept = []
        for light in self.lights:
            if not light.confirmed:
                continue
            span = int(np.sum(frames >= light.first_frame))
            if span == 0 or len(light.frames) < self.config.min_coverage * span:
                continue
            kept.append(light)
        kept.sort(key=lambda light: -len(light.frames))
        kept = kept[:self.config.max_lights]
        out = np.full((len(frames), len(kept), 2), np.nan)
        for j, light in enumerate(kept):
            rows = [position[f] for f in light.frames]
            out[rows, j, 0] = light.u
            out[rows, j, 1] = light.v
        return StaticSeries(frames, out)


def window_centre(luma: np.ndarray, u0: int, v0: int, size: int, threshold: float
                  ) -> tuple[float, float] | None:
    """The centre (px) of the one light in a square window of the frame, or None.

    The light is the pixels above ``threshold`` grown by one pixel (its wings), weighted by
    their level above the window border's mean (the local background).  None when nothing
    is above the threshold, when the bright pixels touch the window's border (the light is not
    whole in it, or another light passes), or when the window leaves the frame.  A few
    microseconds: no labelling, no band-pass (the tracker's centre is for moving lights; a
    still light's bias is the same before and after a step of a pixel or two, to the
    0.028 px bound of :data:`CENTRE_BIAS_PX`).
    """
    height, width = luma.shape
    if u0 < 0 or v0 < 0 or u0 + size > width or v0 + size > height:
        return None
    patch = luma[v0:v0 + size, u0:u0 + size]
    bright = patch > threshold
    if not bright.any():
        return None
    if bright[0].any() or bright[-1].any() or bright[:, 0].any() or bright[:, -1].any():
        return None
    values = patch.astype(np.float32)
    border = np.concatenate([values[0], values[-1], values[1:-1, 0], values[1:-1, -1]])
    grown = bright.copy()
    grown[1:] |= bright[:-1]
    grown[:-1] |= bright[1:]
    grown[:, 1:] |= grown[:, :-1].copy()
    grown[:, :-1] |= grown[:, 1:].copy()
    weight = np.where(grown, values - np.float32(border.mean()), 0.0)
    total = float(weight.sum())
    if total <= 0:
        return None
    index = np.arange(size, dtype=np.float32)
    return (u0 + float(weight.sum(axis=0) @ index) / total,
            v0 + float(weight.sum(axis=1) @ index) / total)


def merge_series(parts: list[StaticSeries], frames: int, reach: float = 4.0) -> StaticSeries:
    """One series of a recording's frames ``0 .. frames - 1`` from the series of its chunks
    (a track in chunks: each chunk watched its own frames): lights whose median places are
    within ``reach`` px are one light; a frame two chunks both saw keeps the first's value."""
    places: list[np.ndarray] = []
    columns: list[np.ndarray] = []
    for part in parts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            medians = np.nanmedian(part.positions, axis=0) if len(part.frames) else \
                np.zeros((0, 2))
        inside = (part.frames >= 0) & (part.frames < frames)
        for j, place in enumerate(medians):
            if not np.all(np.isfinite(place)):
                continue
            match = next((k for k, other in enumerate(places)
                          if np.hypot(*(other - place)) <= reach), None)
            if match is None:
                places.append(place)
                columns.append(np.full((frames, 2), np.nan))
                match = len(places) - 1
            target = columns[match]
            rows = part.frames[inside]
            values = part.positions[inside, j]
            empty = ~np.all(np.isfinite(target[rows]), axis=1)
            target[rows[empty]] = values[empty]
    positions = np.stack(columns, axis=1) if columns else np.zeros((frames, 0, 2))
    return StaticSeries(np.arange(frames, dtype=np.int64), positions)


def _nearest(spots: list[Any], centre: np.ndarray, reach: float) -> tuple[float, float] | None:
    best, distance = None, reach
    for spot in spots:
        d = float(np.hypot(spot.u - centre[0], spot.v - centre[1]))
        if d <= distance:
            best, distance = (float(spot.u), float(spot.v)), d
    return best


# -- steps ---------------------------------------------------------------------------------

def robust_sigma(values: np.ndarray, axis: int = 0) -> np.ndarray:
    """Standard deviation from the median absolute deviation (NaN ignored)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        median = np.nanmedian(values, axis=axis, keepdims=True)
        return 1.4826 * np.nanmedian(np.abs(values - median), axis=axis)


def _window_medians(series: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Median (F - width + 1, 2) of each run of ``width`` positions and how many were seen."""
    view = np.lib.stride_tricks.sliding_window_view(series, width, axis=0)  # (K, 2, W)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        medians = np.nanmedian(view, axis=-1)
    return medians, np.sum(np.isfinite(view[:, 0, :]), axis=-1)


@dataclass(frozen=True)
class Step:
    """A step of the static lights.

    Attributes
    ----------
    index
        The first frame (position in the series) after the step.
    score
        The combined step over its robust scatter (see :attr:`StaticLightConfig.step_sigmas`).
    size_px
        RMS over the lights of each light's step (px).
    """

    index: int
    score: float
    size_px: float


def step_scores(positions: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Per frame, the combined step score and its RMS size (px) (see module docs).

    Parameters
    ----------
    positions
        (F, N, 2) the static lights' positions (px), NaN where not seen.
    width
        Frames in each of the windows before and after.

    Returns
    -------
    score, size : (F,) arrays
        NaN where either window has fewer than half its frames.
    """
    frames, lights, _ = positions.shape
    score = np.full(frames, np.nan)
    size = np.full(frames, np.nan)
    if frames < 2 * width or lights == 0:
        return score, size
    z2 = np.zeros(frames - 2 * width + 1)
    d2 = np.zeros_like(z2)
    count = np.zeros_like(z2)
    for j in range(lights):
        medians, seen = _window_medians(positions[:, j], width)
        before, after = medians[:-width], medians[width:]
        good = (seen[:-width] >= width / 2) & (seen[width:] >= width / 2)
        step = np.where(good[:, None], after - before, np.nan)
        # the step's scatter: its own over the run (steps are rare, the median ignores them),
        # never below what the frame-to-frame noise gives for a difference of two medians
        noise = robust_sigma(np.diff(positions[:, j], axis=0)) / np.sqrt(2.0)
        floor = noise * np.sqrt(np.pi / width)
        scatter = np.maximum(robust_sigma(step), floor)
        scatter = np.maximum(np.nan_to_num(scatter, nan=np.inf), 1e-4)
        z2 += np.where(good, np.sum((step / scatter) ** 2, axis=1), 0.0)
        d2 += np.where(good, np.sum(step ** 2, axis=1), 0.0)
        count += good
    with np.errstate(invalid="ignore", divide="ignore"):
        score[width:frames - width + 1] = np.sqrt(z2 / count)
        size[width:frames - width + 1] = np.sqrt(d2 / count)
    return score, size


def find_steps(positions: np.ndarray, width: int, config: StaticLightConfig) -> list[Step]:
    """The steps of the static lights (see module docs): frames where the combined step score
    exceeds :attr:`~StaticLightConfig.step_sigmas` with an RMS size above
    :attr:`~StaticLightConfig.min_step_px`, each placed at the split that fits two levels
    best."""
    score, size = step_scores(positions, width)
    above = (score > config.step_sigmas) & (size > config.min_step_px)
    steps: list[Step] = []
    index = np.flatnonzero(above)
    if not len(index):
        return steps
    groups = np.split(index, np.flatnonzero(np.diff(index) > 1) + 1)
    for group in groups:
        peak = int(group[np.nanargmax(score[group])])
        best = _best_split(positions, peak, width)
        if steps and best - steps[-1].index < width:
            continue
        steps.append(Step(best, float(score[peak]), float(size[peak])))
    return steps


def _best_split(positions: np.ndarray, around: int, width: int) -> int:
    """The split near ``around`` that leaves the least squared residual about the medians of
    the ``width`` frames on each side."""
    frames = positions.shape[0]
    best, cost = around, np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for split in range(max(1, around - width // 2), min(frames - 1, around + width // 2) + 1):
            before = positions[max(0, split - width):split]
            after = positions[split:split + width]
            total = np.nansum((before - np.nanmedian(before, axis=0)) ** 2) + np.nansum(
                (after - np.nanmedian(after, axis=0)) ** 2)
            if total < cost:
                best, cost = split, total
    return best


# -- rotation --------------------------------------------------------------------------------

def rotation_between(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """The rotation R (3 x 3) with ``after ~ R before`` in least squares (Kabsch).

    Parameters
    ----------
    before, after
        (N, 3) ray directions (any length; normalised here), N >= 2 not all parallel.
    """
    a = before / np.linalg.norm(before, axis=1, keepdims=True)
    b = after / np.linalg.norm(after, axis=1, keepdims=True)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    return vt.T @ np.diag([1.0, 1.0, d]) @ u.T


def fit_rotation(intrinsics: Intrinsics, before_px: np.ndarray, after_px: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The camera's rotation from the static lights' pixels before and after it moved.

    Parameters
    ----------
    intrinsics
        The calibrated camera (its distortion undone to rays).
    before_px, after_px
        (N, 2) the same N >= 2 lights' pixels (px).

    Returns
    -------
    rotation : (3, 3) array
        R in the camera's frame: a ray ``r`` before is ``R r`` after.
    residual_px : (N,) array
        Each light's distance (px) from where R puts it.
    """
    before = intrinsics.pixels_to_rays(before_px)
    after = intrinsics.pixels_to_rays(after_px)
    rotation = rotation_between(before, after)
    predicted = intrinsics.rays_to_pixels(before @ rotation.T)
    return rotation, np.linalg.norm(predicted - after_px, axis=1)


def undo_rotation(intrinsics: Intrinsics, uv: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Pixels seen by the turned camera, taken back to the calibration's camera.

    Parameters
    ----------
    intrinsics
        The calibrated camera.
    uv
        (N, 2) pixels (px), NaN allowed.
    rotation
        The camera's rotation (:func:`fit_rotation`).

    Returns
    -------
    (N, 2) array
        Where the calibration's camera saw the same rays (px).
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    out = np.full(uv.shape, np.nan)
    finite = np.all(np.isfinite(uv), axis=1)
    if finite.any():
        rays = intrinsics.pixels_to_rays(uv[finite])
        out[finite] = intrinsics.rays_to_pixels(rays @ rotation)  # R^T applied to each row
    return out


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    """The rotation vector (rad) of a rotation matrix."""
    import cv2

    return cv2.Rodrigues(np.asarray(rotation, dtype=float))[0].ravel()


# -- the whole check ----------------------------------------------------------------------

@dataclass(frozen=True)
class MotionEvent:
    """A camera motion found in a run.

    Attributes
    ----------
    frame
        The first frame after it (the video's frame number).
    time_s
        That frame's time (s, video clock).
    image_motion_px
        RMS over the static lights of their motion (px).
    plane_motion_mm
        RMS over the static lights' pixels of what that motion moves a point on the LED's
        plane by (mm): the error of every position after it, uncorrected.
    lights
        How many static lights saw it.
    rotation_mrad
        The camera's rotation from the calibration's pose after it (rotation vector in the
        camera's frame, mrad); None with fewer than two lights.
    residual_px
        RMS distance of the lights from where that rotation puts them (px); None without it.
    corrected
        Whether the positions after it were corrected.
    note
        Why not, when not.
    kind
        ``"bump"`` (a step: a knock) or ``"drift"`` (a slow move: a sagging mount, a warming
        lens; reported, not corrected).
    end_s
        When a drift ended (s, video clock); None for a bump.
    """

    frame: int
    time_s: float
    image_motion_px: float
    plane_motion_mm: float
    lights: int
    rotation_mrad: tuple[float, float, float] | None
    residual_px: float | None
    corrected: bool
    note: str | None = None
    kind: str = "bump"
    end_s: float | None = None

    def to_json(self) -> dict[str, Any]:
        out = {"kind": self.kind, "time_s": self.time_s, "frame": self.frame,
                "image_motion_px": self.image_motion_px,
                "plane_motion_mm": self.plane_motion_mm, "static_lights": self.lights,
                "rotation_mrad": None if self.rotation_mrad is None
                else list(self.rotation_mrad),
                "residual_px": self.residual_px, "corrected": self.corrected,
                "note": self.note}
        if self.kind == "drift":
            out["end_s"] = self.end_s
        return out

    def describe(self) -> str:
        """The warning's text."""
        return describe_event(self.to_json())


def describe_event(event: dict[str, Any]) -> str:
    """The warning of an event of ``camera_motion`` (:meth:`MotionEvent.to_json`)."""
    fix = ("positions after it were corrected from the static lights" if event["corrected"]
           else f"positions after it are NOT corrected ({event['note']})")
    if event.get("kind") == "drift":
        return (f"the camera drifted from {event['time_s']:.1f} s to {event['end_s']:.1f} s: "
                f"the static lights moved steadily by {event['image_motion_px']:.2f} px, "
                f"{event['plane_motion_mm']:.1f} mm on the LED's plane (a sagging mount or a "
                f"warming lens); positions in it are NOT corrected")
    return (f"the camera moved at {event['time_s']:.2f} s (frame {event['frame']}): the "
            f"static lights moved by {event['image_motion_px']:.2f} px, "
            f"{event['plane_motion_mm']:.1f} mm on the LED's plane; {fix}")


@dataclass(frozen=True)
class CameraCheck:
    """What the static lights say about the camera.

    Attributes
    ----------
    checked
        False when no static light was found (the camera could not be checked).
    events
        The motions found, in time order.
    rotations
        Per segment between events (the first one before any), the rotation from the
        calibration's camera (None: not corrected).
    starts
        Per segment, its first frame (the video's frame numbers).
    series
        The static lights' positions.
    noise_px
        Per light, its centre's frame-to-frame noise (px, per axis).
    """

    checked: bool
    events: tuple[MotionEvent, ...]
    rotations: tuple[np.ndarray | None, ...]
    starts: tuple[int, ...]
    series: StaticSeries
    noise_px: np.ndarray

    @property
    def corrects(self) -> bool:
        return any(r is not None for r in self.rotations[1:])

    def correct(self, frames: np.ndarray, uv: np.ndarray, intrinsics: Intrinsics
                ) -> np.ndarray:
        """Pixels ``uv`` (N, 2) of frames ``frames`` (N,) taken back to the calibration's
        camera (unchanged before the first event and in segments not corrected)."""
        frames = np.asarray(frames)
        out = np.array(uv, dtype=float, copy=True).reshape(-1, 2)
        segment = np.searchsorted(np.asarray(self.starts), frames, side="right") - 1
        for s, rotation in enumerate(self.rotations):
            if s == 0 or rotation is None:
                continue
            mine = segment == s
            if mine.any():
                out[mine] = undo_rotation(intrinsics, out[mine], rotation)
        return out

    def record(self) -> list[dict[str, Any]] | None:
        """``track.json``'s ``camera_motion``: the events, [] when still, None unchecked."""
        return [e.to_json() for e in self.events] if self.checked else None


def check_camera(series: StaticSeries, frame_times: np.ndarray, calibration: Calibration,
                 height: float, config: StaticLightConfig | None = None,
                 fps: float | None = None) -> CameraCheck:
    """Find the camera's motion in the static lights' series and the rotations that undo it.

    Parameters
    ----------
    series
        The static lights' positions (:meth:`StaticLightMonitor.series`).
    frame_times
        (F,) the series' frames' times (s, video clock).
    calibration
        The camera.
    height
        The LED's plane above the floor (m), for the motion's size in mm.
    config
        The settings (steps and fit).
    fps
        The frame rate (for the step windows); None: from the frame times.
    """
    config = config or StaticLightConfig()
    frame_times = np.asarray(frame_times, dtype=float)
    positions = series.positions
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        noise = (np.nanmean(robust_sigma(np.diff(positions, axis=0)), axis=-1) / np.sqrt(2.0)
                 if len(positions) > 1 else np.full(series.lights, np.nan))
    if series.lights == 0:
        return CameraCheck(False, (), (None,), (0,), series, noise)
    if fps is None:
        steps_dt = np.diff(frame_times)
        fps = 1.0 / float(np.median(steps_dt)) if len(steps_dt) else 30000 / 1001
    width = max(3, int(round(config.step_window_s * fps)))
    steps = find_steps(positions, width, config)
    bounds = [0] + [s.index for s in steps] + [len(series.frames)]
    levels = [_segment_level(positions, bounds[k], bounds[k + 1]) for k in range(len(steps) + 1)]
    spread = [_segment_spread(positions, bounds[k], bounds[k + 1], noise)
              for k in range(len(steps) + 1)]
    intrinsics = calibration.intrinsics
    rotations: list[np.ndarray | None] = [None]
    events = []
    for k, step in enumerate(steps, start=1):
        before, after = levels[k - 1], levels[k]
        both = np.all(np.isfinite(before), axis=1) & np.all(np.isfinite(after), axis=1)
        moved_px = np.linalg.norm(after[both] - before[both], axis=1)
        on_plane = (calibration.to_floor(after[both], height)
                    - calibration.to_floor(before[both], height)) if both.any() else np.zeros(
                        (0, 2))
        fitted, residual, note = _segment_rotation(intrinsics, levels[0], after, spread[k],
                                                   config)
        rotation = fitted if note is None else None
        rotations.append(rotation)
        frame = int(series.frames[step.index])
        events.append(MotionEvent(
            frame=frame, time_s=float(frame_times[step.index]),
            image_motion_px=float(np.sqrt(np.mean(moved_px ** 2))) if len(moved_px) else 0.0,
            plane_motion_mm=float(1e3 * np.sqrt(np.mean(np.sum(on_plane ** 2, axis=1))))
            if len(on_plane) else 0.0,
            lights=int(both.sum()),
            rotation_mrad=None if fitted is None else tuple(
                float(x) for x in 1e3 * rotation_vector(fitted)),
            residual_px=residual, corrected=rotation is not None, note=note))
    for k in range(len(bounds) - 1):
        drift = _drift(positions, frame_times, bounds[k], bounds[k + 1], calibration, height,
                       config)
        if drift is not None:
            events.append(dataclasses.replace(drift, frame=int(series.frames[drift.frame])))
    events.sort(key=lambda e: e.time_s)
    starts = tuple(int(series.frames[b]) for b in bounds[:-1])
    return CameraCheck(True, tuple(events), tuple(rotations), starts, series, noise)


def _drift(positions: np.ndarray, times: np.ndarray, start: int, end: int,
           calibration: Calibration, height: float, config: StaticLightConfig
           ) -> MotionEvent | None:
    """A steady drift of the static lights between two steps (see
    :attr:`StaticLightConfig.drift_bin_s`), as an uncorrected event (``frame`` the stretch's
    first position in the series), or None."""
    t = times[start:end]
    if len(t) < 2 or t[-1] - t[0] < config.drift_min_s:
        return None
    bins = np.floor((t - t[0]) / config.drift_bin_s).astype(int)
    count = int(bins.max()) + 1
    if count < 5:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        centres = np.array([np.mean(t[bins == b]) for b in range(count)])
        levels = np.stack([np.nanmedian(positions[start:end][bins == b], axis=0)
                           for b in range(count)])  # (B, N, 2)
    z2, moved, seen = [], [], []
    for j in range(levels.shape[1]):
        good = np.all(np.isfinite(levels[:, j]), axis=1)
        if good.sum() < 5:
            continue
        x = centres[good] - centres[good].mean()
        sxx = float(np.sum(x ** 2))
        slope = (x @ (levels[good, j] - levels[good, j].mean(axis=0))) / sxx
        fitted = levels[good, j].mean(axis=0) + np.outer(x, slope)
        scatter = np.sqrt(np.sum((levels[good, j] - fitted) ** 2, axis=0) / (good.sum() - 2))
        error = np.maximum(scatter / np.sqrt(sxx), 1e-9)
        z2.append(float(np.mean((slope / error) ** 2)))
        moved.append(slope * (t[-1] - t[0]))
        seen.append(j)
    if not seen:
        return None
    moved = np.array(moved)
    size = float(np.sqrt(np.mean(np.sum(moved ** 2, axis=1))))
    if np.sqrt(np.mean(z2)) <= config.step_sigmas or size <= config.min_step_px:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        first = np.nanmedian(positions[start:end][bins == 0], axis=0)[seen]
    on_plane = calibration.to_floor(first + moved, height) - calibration.to_floor(first, height)
    return MotionEvent(
        frame=start, time_s=float(t[0]), image_motion_px=size,
        plane_motion_mm=float(1e3 * np.sqrt(np.nanmean(np.sum(on_plane ** 2, axis=1)))),
        lights=len(seen), rotation_mrad=None, residual_px=None, corrected=False,
        note="a slow drift is reported, not corrected", kind="drift", end_s=float(t[-1]))


def _segment_level(positions: np.ndarray, start: int, end: int) -> np.ndarray:
    """Each light's median position (N, 2) between two steps (a few frames at each end left
    out: a step can land within a frame's read-out)."""
    margin = min(2, max(0, (end - start - 1) // 4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(positions[start + margin:end - margin], axis=0)


def _segment_spread(positions: np.ndarray, start: int, end: int, noise: np.ndarray
                    ) -> np.ndarray:
    """The noise (px) of each light's median between two steps: its per-axis noise over the
    square root of its frames, times sqrt(pi/2) for a median."""
    seen = np.sum(np.all(np.isfinite(positions[start:end]), axis=-1), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return noise * np.sqrt(np.pi / 2.0 / seen)


def _segment_rotation(intrinsics: Intrinsics, reference: np.ndarray, after: np.ndarray,
                      spread: np.ndarray, config: StaticLightConfig
                      ) -> tuple[np.ndarray | None, float | None, str | None]:
    """The rotation of a segment from the calibration's camera (the first segment's lights),
    its RMS residual (px), and why it cannot correct the segment (None: it can)."""
    common = np.all(np.isfinite(reference), axis=1) & np.all(np.isfinite(after), axis=1)
    if common.sum() < 2:
        seen = int(np.sum(np.all(np.isfinite(after), axis=1)))
        if seen < 2:
            return None, None, ("one static light cannot separate the camera's rotation from "
                                "its own motion: at least two are needed")
        return None, None, "fewer than two static lights were seen both before and after"
    rotation, residual = fit_rotation(intrinsics, reference[common], after[common])
    rms = float(np.sqrt(np.mean(residual ** 2)))
    # the residual of medians: each level's noise, before and after, in quadrature
    finite = spread[common][np.isfinite(spread[common])]
    noise = float(np.sqrt(np.mean(finite ** 2))) if len(finite) else 0.0
    bound = max(config.fit_sigmas * noise * np.sqrt(2.0), config.min_step_px)
    if rms > bound:
        return rotation, rms, (f"the static lights did not move as one rotation of the "
                               f"camera (residual {rms:.2f} px): a light may have been moved")
    return rotation, rms, None


# -- stabilisation ---------------------------------------------------------------------------

def _ray_angle(intrinsics: Intrinsics, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (rad) between the rays of pixels ``a`` and ``b`` (N, 2)."""
    ra = intrinsics.pixels_to_rays(a)
    rb = intrinsics.pixels_to_rays(b)
    cross = np.linalg.norm(np.cross(ra, rb), axis=-1)
    return np.arctan2(cross, np.sum(ra * rb, axis=-1))


def pair_noise_px(intrinsics: Intrinsics, positions: np.ndarray) -> float | None:
    """The static lights' centroid noise (px, per axis) from the angles between their rays.

    Any rotation of the camera, a per-frame stabilisation warp included, leaves the angle
    between two lights' rays unchanged, so its frame-to-frame change is the centroid noise
    alone: with ``g_i`` the angle's gradient in light i's pixel (rad/px, where the lights
    are), the change between two frames has the variance ``2 sigma^2 (|g_i|^2 + |g_j|^2)``.

    Parameters
    ----------
    intrinsics
        The calibrated camera.
    positions
        (F, N, 2) the static lights' positions (px), N >= 2.

    Returns
    -------
    float or None
        The median over the pairs; None with fewer than two lights or frames.
    """
    frames, lights, _ = positions.shape
    if lights < 2 or frames < 2:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        places = np.nanmedian(positions, axis=0)
    steps = 0.5 * np.eye(2)
    scatter = []
    for i in range(lights):
        for j in range(i + 1, lights):
            if not np.all(np.isfinite(places[[i, j]])):
                continue
            angle = np.full(frames, np.nan)
            seen = np.all(np.isfinite(positions[:, [i, j]]), axis=(1, 2))
            if seen.sum() < 2:
                continue
            angle[seen] = _ray_angle(intrinsics, positions[seen, i], positions[seen, j])
            pi, pj = np.repeat(places[[i]], 2, 0), np.repeat(places[[j]], 2, 0)
            gi = (_ray_angle(intrinsics, pi + steps, pj) - _ray_angle(intrinsics, pi - steps,
                                                                      pj)) / 1.0
            gj = (_ray_angle(intrinsics, pi, pj + steps) - _ray_angle(intrinsics, pi,
                                                                      pj - steps)) / 1.0
            gradient = np.sqrt(np.sum(gi ** 2) + np.sum(gj ** 2))
            if gradient > 0:
                scatter.append(float(robust_sigma(np.diff(angle))) / (np.sqrt(2.0) * gradient))
    finite = [s for s in scatter if np.isfinite(s)]
    return float(np.median(finite)) if finite else None
