"""The robot as an opaque box standing on the floor, for the lit grid image.

A Pioneer P3-AT is about 0.508 m long, 0.497 m wide and 0.277 m high (wheels included); from 3 m
above, a box of that size is what hides the floor behind it.  Rays are intersected with the box by
the slab method; the first face hit gives the shade (top plate lit from above, sides darker).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.camera import Camera
from sim.model.body import P3AT_HEIGHT_M, P3AT_LENGTH_M, P3AT_WIDTH_M


@dataclass(frozen=True)
class RobotBox:
    """An upright box on the floor (floor frame, metres and radians).

    Parameters
    ----------
    x, y, theta
        Floor position of the box's centre and its heading (rad from +x).
    length, width, height
        Size along the heading, across it, and up (m).
    top_albedo, side_albedo
        Linear RGB reflectance of the top and of the sides (a red P3-AT body).
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    length: float = P3AT_LENGTH_M
    width: float = P3AT_WIDTH_M
    height: float = P3AT_HEIGHT_M
    top_albedo: tuple[float, float, float] = (0.42, 0.05, 0.04)
    side_albedo: tuple[float, float, float] = (0.20, 0.025, 0.02)

    def corners(self) -> np.ndarray:
        """The 8 corners (8, 3) in the floor frame (m)."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        out = []
        for lx in (-0.5, 0.5):
            for ly in (-0.5, 0.5):
                px, py = lx * self.length, ly * self.width
                for z in (0.0, self.height):
                    out.append((self.x + c * px - s * py, self.y + s * px + c * py, z))
        return np.array(out)

    def image_bounds(self, camera: Camera, margin: int = 2) -> tuple[int, int, int, int] | None:
        """Pixel box ``(u0, v0, u1, v1)`` (end exclusive) holding the box's image, or None."""
        uv = camera.project(self.corners())
        if not np.all(np.isfinite(uv)):
            return None
        w, h = camera.intrinsics.size
        u0 = int(np.clip(np.floor(uv[:, 0].min()) - margin, 0, w))
        u1 = int(np.clip(np.ceil(uv[:, 0].max()) + margin + 1, 0, w))
        v0 = int(np.clip(np.floor(uv[:, 1].min()) - margin, 0, h))
        v1 = int(np.clip(np.ceil(uv[:, 1].max()) + margin + 1, 0, h))
        if u1 <= u0 or v1 <= v0:
            return None
        return u0, v0, u1, v1

    def intersect(self, origin: np.ndarray,
                  directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First hit of rays with the box.

        Parameters
        ----------
        origin : (3,) array
            Common ray origin, floor frame (m).
        directions : (N, 3) array
            Ray directions.

        Returns
        -------
        distance : (N,) array
            Ray parameter of the entry point (inf where the ray misses).
        top : (N,) bool array
            Whether the ray enters through the top face.
        """
        c, s = np.cos(self.theta), np.sin(self.theta)
        rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # floor -> box axes
        o = rot @ (np.asarray(origin, float) - np.array([self.x, self.y, 0.0]))
        d = np.asarray(directions, float) @ rot.T
        lo = np.array([-0.5 * self.length, -0.5 * self.width, 0.0])
        hi = np.array([0.5 * self.length, 0.5 * self.width, self.height])
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (lo - o) * inv
            t2 = (hi - o) * inv
        t_near = np.minimum(t1, t2)
        t_far = np.maximum(t1, t2)
        t_near = np.where(np.isnan(t_near), -np.inf, t_near)
        t_far = np.where(np.isnan(t_far), np.inf, t_far)
        entry = t_near.max(axis=1)
        exit_ = t_far.min(axis=1)
        hit = (entry <= exit_) & (exit_ > 0)
        distance = np.where(hit, np.maximum(entry, 0.0), np.inf)
        top = hit & (t_near.argmax(axis=1) == 2)
        return distance, top

    def hides(self, camera: Camera, xyz: np.ndarray) -> np.ndarray:
        """Whether the box stands between the camera and floor-frame points ``xyz`` (N, 3)."""
        xyz = np.asarray(xyz, float).reshape(-1, 3)
        origin = camera.pose.position
        directions = xyz - origin
        distance, _ = self.intersect(origin, directions)
        return distance < 1.0 - 1e-9
