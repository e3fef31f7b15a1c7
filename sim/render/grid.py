"""The lit floor grid through a known camera: what ``grid.png`` is, and where its lattice lies.

A taped 20 cm grid on a concrete floor, photographed with the room lights on by the same camera
that films the run.  The image is physically built: each pixel integrates the floor's reflected
light over its own footprint (exact box filtering of the straight tape edges, see
:mod:`sim.render.footprint`), so the sub-pixel position of every tape line is faithful; lighting
falls off from ceiling lamps, the lens vignettes, the sensor adds shot and read noise, and the
values are sRGB-encoded to 8 bits.  Optional: the robot standing on the grid (an opaque box that
hides the tape behind it in perspective), cables lying across the floor, and floor polygons that
hide the tape (mats, boxes).

Grid frame: lines lie at integer multiples of ``spacing`` in the grid frame, which is the floor
frame (the simulator's world frame and ``truth.csv``'s) moved by ``offset`` and turned by
``rotation``; both are zero by default.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from calib.camera import Camera
from sim.render.bands import for_each_band
from sim.render.footprint import Footprint, interval_coverage, plane_footprint
from sim.render.robot_body import RobotBox
from sim.render.sensor import add_sensor_noise, srgb_encode
from sim.render.texture import make_floor_texture
from vass_base.errors import InputError
from vass_base.progress import progress_bar

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Cable:
    """A cable lying on the floor.

    Parameters
    ----------
    points
        Its polyline (floor frame, m).
    width
        Its width (m).
    albedo
        Its reflectance (linear RGB, 0-1).
    """

    points: tuple[tuple[float, float], ...]
    width: float = 0.008
    albedo: RGB = (0.03, 0.03, 0.03)


@dataclass(frozen=True)
class Occluder:
    """A flat thing on the floor that hides the tape (a mat, a sheet).

    Parameters
    ----------
    polygon
        Its outline (floor frame, m).
    albedo
        Its reflectance (linear RGB, 0-1).
    """

    polygon: tuple[tuple[float, float], ...]
    albedo: RGB = (0.10, 0.12, 0.16)


@dataclass(frozen=True)
class HandLaidTape:
    """Tape laid by hand: each line a little off, wiggling, of varying width, with gaps and dirt.

    Line k of a family (x = k s, or y = k s, in the grid frame) has its centre at
    ``k s + offset_k + sum_m a_km sin(2 pi along / L_km + phi_km)`` (three sinusoids of
    wavelengths ``L`` drawn in ``wavelengths``, amplitudes making the wiggle's standard
    deviation ``wiggle``), its width ``tape_width (1 + width_variation w_k(along))`` (w_k of
    unit standard deviation, as smooth), and gaps (a torn or lifted piece) at random places.
    Every parameter of line k is drawn from ``(seed, family, k)``, so the truth
    (:func:`grid_intersections`, the true crossing of the two tape centre lines) is exact.

    Parameters
    ----------
    wiggle
        Standard deviation of a line's centre about its own mean (m).
    offset
        Standard deviation of each line's constant offset from the lattice (m).
    wavelengths
        Range of the wiggle's wavelengths (m).
    width_variation
        Relative standard deviation of the tape's width.
    gaps_per_m
        Mean number of gaps per metre of line.
    gap_length
        Range of a gap's length (m).
    dirt
        Relative standard deviation of the tape's albedo (dirt, scuffs; 0: clean).
    seed
        Seed of it all.
    """

    wiggle: float = 0.0008
    offset: float = 0.0008
    wavelengths: tuple[float, float] = (0.25, 2.0)
    width_variation: float = 0.06
    gaps_per_m: float = 0.15
    gap_length: tuple[float, float] = (0.005, 0.04)
    dirt: float = 0.15
    seed: int = 0

    def __post_init__(self) -> None:
        lo, hi = self.wavelengths
        glo, ghi = self.gap_length
        if not (self.wiggle >= 0 and self.offset >= 0 and 0 < lo <= hi
                and 0 <= self.width_variation < 0.3 and self.gaps_per_m >= 0
                and 0 < glo <= ghi and self.dirt >= 0):
            raise InputError("hand-laid tape: wiggle, offset >= 0 m, 0 < wavelengths, "
                             "0 <= width_variation < 0.3, gaps_per_m >= 0, 0 < gap lengths "
                             "and dirt >= 0 are required")

    def _line(self, axis: int, k: int, extent: tuple[float, float]) -> dict[str, np.ndarray]:
        rng = np.random.default_rng([self.seed, 11, axis, int(k) + 100000])
        lo, hi = self.wavelengths
        amplitude = self.wiggle * np.sqrt(2.0 / 3.0)
        wavenumber = 2 * np.pi / rng.uniform(lo, hi, 3)
        width_wavenumber = 2 * np.pi / rng.uniform(lo, hi, 3)
        length = extent[1] - extent[0]
        count = rng.poisson(self.gaps_per_m * length)
        starts = rng.uniform(extent[0], extent[1], count)
        lengths = rng.uniform(*self.gap_length, count)
        return {"offset": np.array(rng.normal(0.0, self.offset)) if self.offset > 0
                else np.array(0.0),
                "amplitude": np.full(3, amplitude), "wavenumber": wavenumber,
                "phase": rng.uniform(0, 2 * np.pi, 3),
                "width_wavenumber": width_wavenumber,
                "width_phase": rng.uniform(0, 2 * np.pi, 3),
                "gaps": np.stack([starts, starts + lengths], axis=1)}

    def lines(self, axis: int, lines: np.ndarray, extent: tuple[float, float]
              ) -> list[dict[str, np.ndarray]]:
        """Each line's drawn parameters (family ``axis``: 0 the lines x = k s)."""
        return [self._line(axis, int(k), extent) for k in lines]

    @staticmethod
    def centre(params: list[dict], index: np.ndarray, along: np.ndarray) -> np.ndarray:
        """The centre's offset (m) from the lattice of line ``index`` (into ``params``) at
        ``along`` (m, grid frame)."""
        out = np.zeros(np.shape(along))
        for n in np.unique(index):
            sel = index == n
            p = params[int(n)]
            a = along[sel][..., None]
            out[sel] = p["offset"] + np.sum(
                p["amplitude"] * np.sin(p["wavenumber"] * a + p["phase"]), axis=-1)
        return out

    def width_factor(self, params: list[dict], index: np.ndarray,
                     along: np.ndarray) -> np.ndarray:
        """The tape's relative width (1 on average) of line ``index`` at ``along``."""
        out = np.ones(np.shape(along))
        if self.width_variation == 0:
            return out
        for n in np.unique(index):
            sel = index == n
            p = params[int(n)]
            a = along[sel][..., None]
            out[sel] = 1.0 + self.width_variation * np.sqrt(2.0 / 3.0) * np.sum(
                np.sin(p["width_wavenumber"] * a + p["width_phase"]), axis=-1)
        return out


@dataclass(frozen=True)
class Lighting:
    """Room lights for the lit grid photo.

    Parameters
    ----------
    lamps
        Ceiling lamp positions (x, y, z) in the floor frame (m), treated as point sources (floor
        irradiance ``z_lamp / r^3``); four fixtures of a 3.3 m ceiling by default.
    ambient
        Diffuse share of the light (uniform), 0..1; walls and ceiling bounce a good part.
    exposure
        Linear sensor value of a white (albedo 1) floor at the brightest lit point on the axis
        (fraction of full well).
    vignetting
        Exponent p of the lens fall-off ``cos(field angle)^p``; 1 leaves ~65 % in the corners of
        the HERO5 Linear image (natural cos^4 vignetting partly corrected in camera).
    """

    lamps: tuple[tuple[float, float, float], ...] = ((-1.6, -1.1, 3.3), (1.4, -1.1, 3.3),
                                                      (-1.6, 0.9, 3.3), (1.4, 0.9, 3.3))
    ambient: float = 0.35
    exposure: float = 0.85
    vignetting: float = 1.0


@dataclass(frozen=True)
class GridScene:
    """Everything on (and lighting) the floor in the lit grid image.

    Parameters
    ----------
    spacing
        Grid spacing (m).
    tape_width
        Width of the tape (m); 19 mm is the common 3/4-inch vinyl tape.
    extent
        Taped rectangle in the grid frame (xmin, xmax, ymin, ymax) (m): lines lie at multiples
        of ``spacing`` inside it and run from edge to edge.  The default is larger than the
        default camera's view, so lines are cut by the image border.
    offset, rotation
        Grid frame origin in the floor frame (m) and its rotation from floor x (rad).
    floor_albedo, tape_albedo
        Linear RGB reflectances (grey sealed concrete, white vinyl tape).
    floor_texture
        Relative standard deviation of the floor's albedo texture (0: uniform floor).
    lighting
        Lamps, ambient share, exposure and vignetting.
    robot
        The robot standing on the grid, or None.
    cables, occluders
        Things lying on the floor.
    hand_laid
        Tape laid by hand (:class:`HandLaidTape`), or None: straight lines of even width.
    noise
        Add sensor shot and read noise.
    full_well, read_noise
        Sensor electrons at saturation and read noise (e-); a 1.55 um pixel holds ~4000 e-.
    seed
        Seed of the floor texture and of the noise.
    """

    spacing: float = 0.20
    tape_width: float = 0.019
    extent: tuple[float, float, float, float] = (-3.2, 3.2, -2.2, 2.2)
    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0
    floor_albedo: RGB = (0.28, 0.27, 0.25)
    tape_albedo: RGB = (0.80, 0.78, 0.72)
    floor_texture: float = 0.12
    lighting: Lighting = field(default_factory=Lighting)
    robot: RobotBox | None = None
    cables: tuple[Cable, ...] = ()
    occluders: tuple[Occluder, ...] = ()
    hand_laid: HandLaidTape | None = None
    noise: bool = True
    full_well: float = 4000.0
    read_noise: float = 2.5
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.spacing > 0:
            raise InputError(f"grid spacing must be positive, got {self.spacing} m")
        if not 0 < self.tape_width < self.spacing:
            raise InputError(f"tape width must be between 0 and the spacing, got "
                             f"{self.tape_width} m")
        xmin, xmax, ymin, ymax = self.extent
        if not (xmax > xmin and ymax > ymin):
            raise InputError(f"grid extent must be (xmin, xmax, ymin, ymax) with min < max, "
                             f"got {self.extent}")

    # -- the lattice -------------------------------------------------------------------------
    def line_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices i of the lines x = i spacing and j of y = j spacing (grid frame)."""
        xmin, xmax, ymin, ymax = self.extent
        eps = 1e-9 * self.spacing
        i = np.arange(int(np.ceil((xmin - eps) / self.spacing)),
                      int(np.floor((xmax + eps) / self.spacing)) + 1)
        j = np.arange(int(np.ceil((ymin - eps) / self.spacing)),
                      int(np.floor((ymax + eps) / self.spacing)) + 1)
        return i, j

    def grid_to_floor(self, gxy: np.ndarray) -> np.ndarray:
        """Floor-frame points (N, 2) of grid-frame points (N, 2) (m)."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        gxy = np.asarray(gxy, float).reshape(-1, 2)
        return np.stack([c * gxy[:, 0] - s * gxy[:, 1] + self.offset[0],
                         s * gxy[:, 0] + c * gxy[:, 1] + self.offset[1]], axis=1)

    def floor_to_grid(self, xy: np.ndarray) -> np.ndarray:
        """Grid-frame points (..., 2) of floor-frame points (..., 2) (m)."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        dx = xy[..., 0] - self.offset[0]
        dy = xy[..., 1] - self.offset[1]
        return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)

    def vectors_to_grid(self, vectors: np.ndarray) -> np.ndarray:
        """Floor-frame vectors (..., 2) expressed in the grid frame (rotation only)."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        return np.stack([c * vectors[..., 0] + s * vectors[..., 1],
                         -s * vectors[..., 0] + c * vectors[..., 1]], axis=-1)

    def lattice_points(self, indices: np.ndarray) -> np.ndarray:
        """Floor-frame points (N, 3), z = 0, of lattice intersections ``indices`` (N, 2) (i, j)."""
        indices = np.asarray(indices).reshape(-1, 2)
        xy = self.grid_to_floor(indices * self.spacing)
        return np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)


# -- rendering -------------------------------------------------------------------------------

_BAND_ROWS = 64


def render_grid_image(camera: Camera, scene: GridScene,
                      floor: FloorMap | None = None,
                      extra_robots: tuple[RobotBox, ...] = ()) -> np.ndarray:
    """The lit grid photographed by ``camera``.

    Parameters
    ----------
    camera
        The camera (intrinsics and pose over the floor).
    scene
        The floor, its grid, lights and what stands on it.
    floor
        A precomputed :func:`floor_map` of the same camera and scene (optional).
    extra_robots
        Further robots standing on the grid (a scene's), drawn after ``scene.robot``.

    Returns
    -------
    (H, W, 3) uint8 array
        sRGB image, rows top to bottom.
    """
    linear = render_grid_linear(camera, scene, floor)
    for robot in extra_robots:
        _draw_robot(linear, camera, replace(scene, robot=robot))
    if scene.noise:
        rng = np.random.default_rng([scene.seed, 1])
        linear = add_sensor_noise(linear, rng, scene.full_well, scene.read_noise)
    return srgb_encode(linear)


@dataclass(frozen=True)
class FloorMap:
    """The floor as each pixel sees it, shared by the lit grid image and the dark video.

    Attributes
    ----------
    albedo : (H, W, 3) float32
        Box-filtered linear RGB reflectance (floor texture, tape, occluders, cables).
    xy : (H, W, 2) float32
        Floor point (m) at each pixel centre.
    cos_field : (H, W) float32
        Cosine of each pixel's field angle (for vignetting).
    """

    albedo: np.ndarray
    xy: np.ndarray
    cos_field: np.ndarray


def floor_map(camera: Camera, scene: GridScene, progress: bool = False) -> FloorMap:
    """Compute :class:`FloorMap` (the expensive, lighting-independent part of a floor image)."""
    width, height = camera.intrinsics.size
    texture = make_floor_texture(scene.seed, scene.floor_texture)
    albedo = np.empty((height, width, 3), np.float32)
    xy = np.empty((height, width, 2), np.float32)
    cos_field = np.empty((height, width), np.float32)
    bands = range(0, height, _BAND_ROWS)
    bar = progress_bar(len(bands), "floor", "band", enabled=progress, leave=False)

    def band(v0: int) -> None:
        rows = min(_BAND_ROWS, height - v0)
        fp = plane_footprint(camera, 0, v0, width, rows)
        albedo[v0:v0 + rows] = floor_albedo(fp, scene, texture)
        xy[v0:v0 + rows] = fp.xy
        cos_field[v0:v0 + rows] = vignetting(camera, fp, 1.0)

    for_each_band(band, bands, done=lambda: bar.update(1))
    return FloorMap(albedo=albedo, xy=xy, cos_field=cos_field)


def render_grid_linear(camera: Camera, scene: GridScene,
                       floor: FloorMap | None = None) -> np.ndarray:
    """The noise-free linear image (H, W, 3) float32 (fraction of full well) of the lit grid.

    ``floor`` may pass a :func:`floor_map` of the same camera and scene, to save its cost.

    Parameters
    ----------
    camera
        The camera.
    scene
        The taped floor grid.
    floor
        A :func:`floor_map` of the same camera and scene, or None to compute it.
    """
    floor = floor if floor is not None else floor_map(camera, scene)
    out = lit_floor(floor, scene.lighting).copy()
    if scene.robot is not None:
        _draw_robot(out, camera, scene)
    return out


#: The last lit floor: (weak reference to its floor map, lighting, image).  Grid images of
#: several runs through one camera (the demo's controllers: only the robot moves) light the
#: floor once.
_LAST_LIT: list[tuple[Any, Lighting, np.ndarray]] = []


def lit_floor(floor: FloorMap, lighting: Lighting) -> np.ndarray:
    """The floor's linear image (H, W, 3) float32 under ``lighting``, nothing standing on it
    (read-only: shared between the grid images made from ``floor``)."""
    import weakref

    for ref, lit_by, image in _LAST_LIT:
        if ref() is floor and lit_by == lighting:
            return image
    out = np.empty(floor.albedo.shape, np.float32)

    def band(v0: int) -> None:
        rows = slice(v0, v0 + _BAND_ROWS)
        light = (lighting.exposure
                 * floor_irradiance(floor.xy[rows].astype(float), lighting)
                 * floor.cos_field[rows].astype(float) ** lighting.vignetting)
        out[rows] = floor.albedo[rows] * light[..., None]

    for_each_band(band, range(0, out.shape[0], _BAND_ROWS))
    out.setflags(write=False)
    # forgotten with the floor map (the callback runs when the map is collected)
    _LAST_LIT[:] = [(weakref.ref(floor, lambda _: _LAST_LIT.clear()), lighting, out)]
    return out


def floor_albedo(fp: Footprint, scene: GridScene, texture) -> np.ndarray:
    """Linear RGB albedo (h, w, 3) of the floor, tape, occluders and cables over footprints."""
    floor = np.asarray(scene.floor_albedo) * texture.sample(fp.xy)[..., None]
    tape = tape_coverage(fp, scene)
    tape_albedo = np.asarray(scene.tape_albedo)
    if scene.hand_laid is not None and scene.hand_laid.dirt > 0:
        dirt = make_floor_texture(scene.hand_laid.seed + 1, scene.hand_laid.dirt)
        tape_albedo = tape_albedo * np.clip(dirt.sample(fp.xy), 0.2, None)[..., None]
    albedo = floor + (tape_albedo - floor) * tape[..., None]
    for occluder in scene.occluders:
        cover = polygon_coverage(fp, np.asarray(occluder.polygon, float))
        albedo += (np.asarray(occluder.albedo) - albedo) * cover[..., None]
    for cable in scene.cables:
        cover = polyline_coverage(fp, np.asarray(cable.points, float), cable.width)
        albedo += (np.asarray(cable.albedo) - albedo) * cover[..., None]
    return albedo


def tape_coverage(fp: Footprint, scene: GridScene, crossing_samples: int = 4) -> np.ndarray:
    """Fraction (h, w) of each pixel covered by tape (box filter over the pixel).

    Each line family's coverage is exact (see :mod:`sim.render.footprint`); where both families
    are partly in one pixel (the corners of the crossings) their union is integrated over
    ``crossing_samples^2`` sub-pixels, which brings its error below 1e-3.
    """
    across_x, across_y = _family_coverages(fp, scene)
    cover = across_x + across_y - across_x * across_y
    mixed = (across_x > 0) & (across_x < 1) & (across_y > 0) & (across_y < 1)
    if mixed.any():
        k = crossing_samples
        sub = fp.select(mixed)
        offsets = (np.arange(k) + 0.5) / k - 0.5
        ou, ov = (o.ravel() for o in np.meshgrid(offsets, offsets))
        xy = (sub.xy[:, None, :] + ou[None, :, None] * sub.du[:, None, :]
              + ov[None, :, None] * sub.dv[:, None, :])
        fine = Footprint(xy=xy, du=np.repeat(sub.du[:, None, :] / k, k * k, axis=1),
                         dv=np.repeat(sub.dv[:, None, :] / k, k * k, axis=1), u0=fp.u0, v0=fp.v0)
        fx, fy = _family_coverages(fine, scene)
        cover[mixed] = (fx + fy - fx * fy).mean(axis=1)
    return cover


def _family_coverages(fp: Footprint, scene: GridScene) -> tuple[np.ndarray, np.ndarray]:
    """Coverage of each pixel by the lines x = i s and by the lines y = j s (grid frame)."""
    g = scene.floor_to_grid(fp.xy)
    gdu = scene.vectors_to_grid(fp.du)
    gdv = scene.vectors_to_grid(fp.dv)
    s, half = scene.spacing, 0.5 * scene.tape_width
    xmin, xmax, ymin, ymax = scene.extent
    i_lines, j_lines = scene.line_indices()
    cover = []
    for axis, lines, (lo_end, hi_end) in ((0, i_lines, (ymin, ymax)),
                                          (1, j_lines, (xmin, xmax))):
        if len(lines) == 0:
            cover.append(np.zeros(fp.shape))
            continue
        across, along = g[..., axis], g[..., 1 - axis]
        k = np.clip(np.round(across / s), lines[0], lines[-1])
        centre = k * s - across
        h = half
        hand = scene.hand_laid
        if hand is not None:
            params = hand.lines(axis, lines, (lo_end, hi_end))
            index = (k - lines[0]).astype(int)
            centre = centre + hand.centre(params, index, along)
            h = half * hand.width_factor(params, index, along)
        width_cover = interval_coverage(centre - h, centre + h,
                                        gdu[..., axis], gdv[..., axis])
        # the tape runs from edge to edge of the taped region, squared off half a width past it
        length_cover = interval_coverage(lo_end - half - along, hi_end + half - along,
                                         gdu[..., 1 - axis], gdv[..., 1 - axis])
        if hand is not None:
            near = width_cover > 0
            for n, p in enumerate(params):
                for g0, g1 in p["gaps"]:
                    sel = near & (index == n) & (along > g0 - 0.05) & (along < g1 + 0.05)
                    if sel.any():
                        length_cover[sel] *= 1.0 - interval_coverage(
                            g0 - along[sel], g1 - along[sel], gdu[..., 1 - axis][sel],
                            gdv[..., 1 - axis][sel])
        cover.append(width_cover * length_cover)
    return cover[0], cover[1]


def _segment_frames(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    d = q - p
    length = float(np.hypot(*d))
    t = d / length
    return t, np.array([-t[1], t[0]]), length


def polyline_coverage(fp: Footprint, points: np.ndarray, width: float) -> np.ndarray:
    """Fraction (h, w) of each pixel covered by a band of ``width`` (m) along a polyline."""
    cover = np.zeros(fp.shape)
    reach = 0.5 * width + 2.0 * _max_pixel_size(fp)
    for p, q in zip(points[:-1], points[1:], strict=True):
        if np.allclose(p, q):
            continue
        t, n, length = _segment_frames(p, q)
        rel = fp.xy - p
        along = rel[..., 0] * t[0] + rel[..., 1] * t[1]
        across = rel[..., 0] * n[0] + rel[..., 1] * n[1]
        near = (np.abs(across) < reach) & (along > -reach) & (along < length + reach)
        if not near.any():
            continue
        sub = fp.select(near)
        a_n, b_n = sub.widths(n)
        a_t, b_t = sub.widths(t)
        c = (interval_coverage(-0.5 * width - across[near], 0.5 * width - across[near], a_n, b_n)
             * interval_coverage(-0.5 * width - along[near], length + 0.5 * width - along[near],
                                 a_t, b_t))
        cover[near] = np.maximum(cover[near], c)
    return cover


def polygon_coverage(fp: Footprint, polygon: np.ndarray) -> np.ndarray:
    """Fraction (h, w) of each pixel inside a floor polygon (N, 2) (m).

    Signed distance to the nearest edge, box-filtered across that edge: exact along straight
    edges, approximate within a pixel of a corner.
    """
    reach = 2.0 * _max_pixel_size(fp)
    lo, hi = polygon.min(axis=0) - reach, polygon.max(axis=0) + reach
    near = ((fp.xy[..., 0] > lo[0]) & (fp.xy[..., 0] < hi[0])
            & (fp.xy[..., 1] > lo[1]) & (fp.xy[..., 1] < hi[1]))
    cover = np.zeros(fp.shape)
    if not near.any():
        return cover
    from matplotlib.path import Path as PolygonPath  # here: a render without occluders
    # never imports matplotlib (a fifth of a second of `vass render`'s start-up)

    sub = fp.select(near)
    inside = PolygonPath(polygon).contains_points(sub.xy)
    best = np.full(len(sub.xy), np.inf)
    normal = np.zeros((len(sub.xy), 2))
    ring = np.concatenate([polygon, polygon[:1]])
    for p, q in zip(ring[:-1], ring[1:], strict=True):
        if np.allclose(p, q):
            continue
        t, n, length = _segment_frames(p, q)
        rel = sub.xy - p
        along = np.clip(rel @ t, 0.0, length)
        dist = np.linalg.norm(rel - along[:, None] * t, axis=1)
        closer = dist < best
        best = np.where(closer, dist, best)
        normal[closer] = n
    a, b = sub.widths(normal)
    signed = np.where(inside, -best, best)
    cover[near] = interval_coverage(-np.inf, -signed, a, b)
    return cover


def _max_pixel_size(fp: Footprint) -> float:
    return float(np.max(np.abs(fp.du)) + np.max(np.abs(fp.dv)))


def floor_irradiance(xy: np.ndarray, lighting: Lighting) -> np.ndarray:
    """Relative irradiance (..., ) at floor points: lamps as point sources plus ambient.

    Normalised so that the brightest lamp's foot receives 1.
    """
    lamps = np.asarray(lighting.lamps, float).reshape(-1, 3)
    if len(lamps) == 0:
        return np.full(xy.shape[:-1], lighting.ambient)

    def direct(points: np.ndarray) -> np.ndarray:
        total = np.zeros(points.shape[:-1])
        for lx, ly, lz in lamps:
            r2 = (points[..., 0] - lx) ** 2 + (points[..., 1] - ly) ** 2 + lz * lz
            total += lz / r2**1.5
        return total

    peak = max(float(direct(lamps[i, :2][None])[0]) for i in range(len(lamps)))
    return lighting.ambient + (1.0 - lighting.ambient) * direct(xy) / peak


def vignetting(camera: Camera, fp: Footprint, exponent: float) -> np.ndarray:
    """Lens fall-off ``cos(field angle)^exponent`` (h, w) at each pixel centre."""
    if exponent == 0:
        return np.ones(fp.shape)
    return _cos_field_angle(camera, np.concatenate(
        [fp.xy, np.zeros((*fp.shape, 1))], axis=-1)) ** exponent


def _cos_field_angle(camera: Camera, xyz: np.ndarray) -> np.ndarray:
    """Cosine of the angle between the optical axis and the rays to floor points (..., 3)."""
    axis = camera.pose.rotation[2]  # the optical axis in the floor frame
    rel = xyz - camera.pose.position
    return (rel @ axis) / np.linalg.norm(rel, axis=-1)


def _draw_robot(out: np.ndarray, camera: Camera, scene: GridScene, samples: int = 4) -> None:
    """Composite the robot box over the floor, box-filtered by ``samples^2`` rays per pixel.

    One ray per pixel decides the inside of the silhouette; pixels whose 3x3 neighbourhood sees
    different faces (the silhouette and the top's edges) are supersampled.
    """
    robot = scene.robot
    bounds = robot.image_bounds(camera)
    if bounds is None:
        return
    u0, v0, u1, v1 = bounds
    uu, vv = np.meshgrid(np.arange(u0, u1, dtype=float), np.arange(v0, v1, dtype=float))
    centre_uv = np.stack([uu.ravel(), vv.ravel()], axis=1)
    fraction, colour, face = _robot_samples(camera, scene, centre_uv)
    face = face.reshape(uu.shape)
    pad = np.pad(face, 1, mode="edge")
    mixed = np.zeros(face.shape, bool)
    for dv in (0, 1, 2):
        for du in (0, 1, 2):
            mixed |= pad[dv:dv + face.shape[0], du:du + face.shape[1]] != face
    fraction = fraction.reshape(uu.shape)
    colour = colour.reshape(*uu.shape, 3)
    if mixed.any():
        offsets = (np.arange(samples) + 0.5) / samples - 0.5
        ou, ov = np.meshgrid(offsets, offsets)
        edge_uv = (centre_uv.reshape(*uu.shape, 2)[mixed][:, None, :]
                   + np.stack([ou.ravel(), ov.ravel()], axis=1)[None])
        f, c, _ = _robot_samples(camera, scene, edge_uv.reshape(-1, 2))
        fraction[mixed] = f.reshape(-1, samples * samples).mean(axis=1)
        colour[mixed] = c.reshape(-1, samples * samples, 3).mean(axis=1)
    block = out[v0:v1, u0:u1]
    out[v0:v1, u0:u1] = (block * (1.0 - fraction[..., None]) + colour).astype(np.float32)


def _robot_samples(camera: Camera, scene: GridScene,
                   uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per ray: 1 if it hits the robot else 0, the linear RGB it brings back (0 if none), and
    the face it hits (0 none, 1 a side, 2 the top)."""
    robot = scene.robot
    origin, directions = camera.unproject(uv)
    distance, top = robot.intersect(origin, directions)
    hit = np.isfinite(distance)
    colour = np.zeros((len(uv), 3))
    if hit.any():
        points = origin + directions[hit] * distance[hit][:, None]
        light = scene.lighting.exposure * floor_irradiance(points[:, :2], scene.lighting)
        light = light * _cos_field_angle(camera, points) ** scene.lighting.vignetting
        # sides face sideways: at the lamps' steep incidence they get ~1/3 of a horizontal
        # surface's light
        on_top = top[hit]
        shade = np.where(on_top, 1.0, 0.33)
        albedo = np.where(on_top[:, None], np.asarray(robot.top_albedo),
                          np.asarray(robot.side_albedo))
        colour[hit] = albedo * (light * shade)[:, None]
    return hit.astype(float), colour, hit.astype(int) + top.astype(int)


# -- truth -----------------------------------------------------------------------------------

def grid_intersections(camera: Camera, scene: GridScene,
                       margin_px: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The lattice intersections visible in the image, and their true pixel positions.

    An intersection counts as visible when it lies inside the image (at least ``margin_px``
    from the border), inside the taped region, and no part of its tape crossing (the tape-width
    square and its centre) is hidden by the robot, an occluder or a cable.

    Parameters
    ----------
    camera
        The camera.
    scene
        The taped floor grid and what hides it.
    margin_px
        Least distance of a visible intersection from the image border (px).

    Returns
    -------
    indices : (N, 2) int array
        Lattice indices (i, j): the intersection is at grid-frame (i, j) * spacing.
    uv : (N, 2) array
        Distorted pixel coordinates of the intersections' centres.
    """
    i_lines, j_lines = scene.line_indices()
    ii, jj = np.meshgrid(i_lines, j_lines, indexing="ij")
    indices = np.stack([ii.ravel(), jj.ravel()], axis=1)
    centres = true_crossings(scene, indices)
    xyz = np.concatenate([scene.grid_to_floor(centres), np.zeros((len(centres), 1))], axis=1)
    uv = camera.project(xyz)
    width, height = camera.intrinsics.size
    ok = (np.isfinite(uv).all(axis=1) & (uv[:, 0] >= margin_px) & (uv[:, 1] >= margin_px)
          & (uv[:, 0] <= width - 1 - margin_px) & (uv[:, 1] <= height - 1 - margin_px))
    half = 0.5 * scene.tape_width
    corners = [(0.0, 0.0), (-half, -half), (-half, half), (half, -half), (half, half)]
    if scene.hand_laid is not None:
        ok &= ~in_gap(scene, indices, centres)
    for du, dv in corners:
        gxy = centres + np.array([du, dv])
        pts = np.concatenate([scene.grid_to_floor(gxy), np.zeros((len(gxy), 1))], axis=1)
        if scene.robot is not None:
            ok &= ~scene.robot.hides(camera, pts)
        for occluder in scene.occluders:
            from matplotlib.path import Path as PolygonPath

            ok &= ~PolygonPath(np.asarray(occluder.polygon, float)).contains_points(pts[:, :2])
        for cable in scene.cables:
            ok &= _distance_to_polyline(pts[:, :2], np.asarray(cable.points, float)) \
                > 0.5 * cable.width
    return indices[ok].astype(int), uv[ok]


def true_crossings(scene: GridScene, indices: np.ndarray) -> np.ndarray:
    """Grid-frame points (N, 2) where the tape centre lines of lattice crossings (i, j) truly
    cross: the lattice for machine-laid tape, the hand-laid lines' crossing otherwise."""
    indices = np.asarray(indices).reshape(-1, 2)
    ideal = indices * scene.spacing
    hand = scene.hand_laid
    if hand is None or len(indices) == 0:
        return ideal.astype(float)
    xmin, xmax, ymin, ymax = scene.extent
    i_lines, j_lines = scene.line_indices()
    px = hand.lines(0, i_lines, (ymin, ymax))
    py = hand.lines(1, j_lines, (xmin, xmax))
    ii, jj = indices[:, 0] - i_lines[0], indices[:, 1] - j_lines[0]
    point = ideal.astype(float)
    for _ in range(4):  # each step shrinks the error by the lines' slopes (~1e-2)
        point = np.stack([ideal[:, 0] + hand.centre(px, ii, point[:, 1]),
                          ideal[:, 1] + hand.centre(py, jj, point[:, 0])], axis=1)
    return point


def in_gap(scene: GridScene, indices: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Whether a gap of either line cuts into the tape crossing (its tape-width square)."""
    hand = scene.hand_laid
    out = np.zeros(len(indices), bool)
    if hand is None:
        return out
    xmin, xmax, ymin, ymax = scene.extent
    i_lines, j_lines = scene.line_indices()
    half = scene.tape_width
    for axis, lines, extent in ((0, i_lines, (ymin, ymax)), (1, j_lines, (xmin, xmax))):
        params = hand.lines(axis, lines, extent)
        index = indices[:, axis] - lines[0]
        along = centres[:, 1 - axis]
        for n, p in enumerate(params):
            for g0, g1 in p["gaps"]:
                out |= (index == n) & (along + half > g0) & (along - half < g1)
    return out


def _distance_to_polyline(xy: np.ndarray, points: np.ndarray) -> np.ndarray:
    best = np.full(len(xy), np.inf)
    for p, q in zip(points[:-1], points[1:], strict=True):
        d = q - p
        denom = float(d @ d)
        t = np.zeros(len(xy)) if denom == 0 else np.clip((xy - p) @ d / denom, 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(xy - (p + t[:, None] * d), axis=1))
    return best
