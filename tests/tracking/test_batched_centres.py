"""The band-pass centres of a frame's spots in one call, and the windows searched together,
against the plain one-spot-at-a-time algorithm: the same numbers, bit for bit."""

from __future__ import annotations

import numpy as np

from vass.detection import DetectionConfig, find_spots_around, find_spots_in_boxes, frame_levels
from vass.detection.bandpass import bandpass_centre, bandpass_centres, bandpass_filter


def _reference_centre(luma, u, v, noise, saturation, radius=7, smoothing=1.0, iterations=20,
                      tolerance=1e-4):
    """The band-pass centre one spot at a time (the loop the batched one replaces)."""
    half = 3 * radius
    iu, iv = int(round(u)), int(round(v))
    height, width = luma.shape
    if iu - half < 0 or iv - half < 0 or iu + half >= width or iv + half >= height:
        return None
    raw = luma[iv - half:iv + half + 1, iu - half:iu + half + 1]
    filtered = np.maximum(bandpass_filter(raw, radius, smoothing), 0.0)
    size = 2 * half + 1
    axis = np.arange(size, dtype=np.float64)
    xx, yy = np.meshgrid(axis, axis)
    start_u, start_v = cu, cv = u - (iu - half), v - (iv - half)
    for _ in range(max(1, iterations)):
        r0 = max(0, int(np.floor(cv - radius - 1.5)))
        r1 = min(size, int(np.ceil(cv + radius + 1.5)) + 1)
        c0 = max(0, int(np.floor(cu - radius - 1.5)))
        c1 = min(size, int(np.ceil(cu + radius + 1.5)) + 1)
        bx, by = xx[r0:r1, c0:c1], yy[r0:r1, c0:c1]
        box_mask = np.clip(radius + 0.5 - np.hypot(bx - cu, by - cv), 0.0, 1.0)
        weights = filtered[r0:r1, c0:c1] * box_mask
        flux = float(weights.sum())
        if not flux > 0:
            return None
        nu, nv = float((weights * bx).sum() / flux), float((weights * by).sum() / flux)
        step = np.hypot(nu - cu, nv - cv)
        cu, cv = nu, nv
        if step < tolerance:
            break
    if np.hypot(cu - start_u, cv - start_v) > radius:
        return None
    mask = np.zeros_like(filtered, dtype=np.float64)
    mask[r0:r1, c0:c1] = box_mask
    active = (mask * (filtered > 0)).astype(np.float32)
    pixel_noise = np.where(raw >= saturation, 0.0, noise)
    sigmas = []
    for offset in (xx - cu, yy - cv):
        gradient = bandpass_filter(active * offset.astype(np.float32) / flux, radius, smoothing)
        sigmas.append(float(np.sqrt(np.sum((gradient * pixel_noise) ** 2))))
    return cu + iu - half, cv + iv - half, sigmas[0], sigmas[1]


def _frame(seed: int, lights: list[tuple[float, float, float, float]], shape=(240, 320)):
    """8-bit luma with Gaussian lights ``(u, v, sigma, peak)`` on a noisy floor, clipped."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[:shape[0], :shape[1]]
    image = 14.0 + rng.normal(0.0, 2.0, shape)
    for u, v, sigma, peak in lights:
        image += peak * np.exp(-((xx - u) ** 2 + (yy - v) ** 2) / (2 * sigma ** 2))
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def _fields(centre):
    return None if centre is None else (centre.u, centre.v, centre.sigma_u, centre.sigma_v)


def test_batched_centres_are_the_one_spot_loop_bit_for_bit():
    rng = np.random.default_rng(7)
    compared = 0
    for seed in range(25):
        lights = [(rng.uniform(30, 290), rng.uniform(30, 210), rng.uniform(1.2, 3.5),
                   rng.uniform(60, 500)) for _ in range(rng.integers(1, 6))]
        luma = _frame(seed, lights)
        # first estimates off by up to a pixel; radii as the detector chooses them (7-9 px);
        # one start near the frame's edge (its window leaves the frame: None)
        starts = [(u + rng.normal(0, 0.5), v + rng.normal(0, 0.5)) for u, v, _, _ in lights]
        starts.append((8.0, 100.0))
        radii = [int(r) for r in rng.choice([7, 7, 8, 9], size=len(starts))]
        batched = bandpass_centres(luma, starts, 2.0, 254.0, radii)
        for (u, v), radius, centre in zip(starts, radii, batched, strict=True):
            expected = _reference_centre(luma, u, v, 2.0, 254.0, radius=radius)
            assert _fields(centre) == expected
            assert _fields(bandpass_centre(luma, u, v, 2.0, 254.0, radius=radius)) == expected
            compared += expected is not None
    assert compared > 50


def test_a_box_cut_by_its_window_edge_takes_the_one_spot_path():
    """A start 13 px beside a wide light: the disc walks to it until its box is cut by the
    window's edge (then it has wandered beyond its radius: None), next to a spot that is not."""
    import vass.detection.bandpass as bandpass

    luma = _frame(3, [(173.0, 120.0, 3.5, 600.0), (100.0, 60.0, 2.5, 200.0)])
    starts = [(160.0, 120.0), (100.3, 60.2)]
    shapes = []
    sums = bandpass._disc_sums

    def spy(box, columns, rows, centre, radius):
        shapes.append(box.shape[1:])
        return sums(box, columns, rows, centre, radius)

    bandpass._disc_sums = spy
    try:
        batched = bandpass_centres(luma, starts, 2.0, 254.0, [7, 7])
    finally:
        bandpass._disc_sums = sums
    assert any(shape != (19, 19) for shape in shapes)  # the cut box was summed
    assert batched[0] is None and batched[1] is not None
    for (u, v), centre in zip(starts, batched, strict=True):
        assert _fields(centre) == _reference_centre(luma, u, v, 2.0, 254.0)


def test_windows_searched_together_give_each_window_s_spots():
    luma = _frame(11, [(80.0, 70.0, 2.0, 400.0), (84.0, 150.0, 1.5, 250.0),
                       (230.0, 120.0, 3.0, 600.0), (236.0, 126.0, 1.2, 90.0)])
    config = DetectionConfig()
    levels = frame_levels(luma, config)
    boxes = [(60, 50, 100, 90), (64, 130, 104, 170), (205, 95, 260, 150)]
    together, cut = find_spots_in_boxes(luma, levels, config, boxes)
    one_by_one = [find_spots_around(luma, levels, config, box) for box in boxes]
    assert together == [spot for spots, _ in one_by_one for spot in spots]
    assert cut == any(c for _, c in one_by_one)
    assert len(together) >= 3 and all(s.method.startswith("bandpass") for s in together[:2])
