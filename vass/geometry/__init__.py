"""Planar geometry shared by the rooms of vass: angle wrapping, rotation, and the one weighted
2-D rigid fit (markers' poses, the alignment's first guess, the identity metrics' frame).

Numerics on arrays only (numpy); the lowest room of ``vass``, importing nothing else of it.
"""

from vass.geometry.angles import wrap_angle
from vass.geometry.rigid import RigidFit, rotate, rotation_matrices, weighted_rigid_fit

__all__ = ["RigidFit", "rotate", "rotation_matrices", "weighted_rigid_fit", "wrap_angle"]
