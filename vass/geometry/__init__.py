"""Planar geometry shared by the rooms of vass: angle wrapping, rotation, and the one weighted
2-D rigid fit (markers' poses, the alignment's first guess, the identity metrics' frame, the
tags' lattice).

Numerics on arrays only (numpy); the lowest room of ``vass``, importing nothing else of it.
The rotations and the rigid fit live in :mod:`calib.planar`, below ``vass``, so that the
calibration's accuracy check fits with the same function.
"""

from calib.planar import RigidFit, rotate, rotation_matrices, weighted_rigid_fit
from vass.geometry.angles import wrap_angle

__all__ = ["RigidFit", "rotate", "rotation_matrices", "weighted_rigid_fit", "wrap_angle"]
