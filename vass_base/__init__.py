"""What ``calib``, ``sim`` and ``vass`` all share, with no heavy imports.

The one exception type for bad user input (:class:`InputError`), the one warning class
(:class:`VassWarning`) and atomic file writing
(:mod:`vass_base.atomic`).  This package imports only the standard library, so the simulator's
core and the geometry load no image or plotting library through it.
"""

from vass_base.errors import InputError, SidecarFileWarning, VassWarning

__all__ = ["InputError", "SidecarFileWarning", "VassWarning"]
