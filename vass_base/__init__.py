"""What ``calib``, ``sim`` and ``vass`` all share, with no heavy imports.

The one exception type for bad user input (:class:`InputError`) and atomic file writing
(:mod:`vass_base.atomic`).  This package imports only the standard library, so the simulator's
core and the geometry load no image or plotting library through it.
"""

from vass_base.errors import InputError

__all__ = ["InputError"]
