"""What ``calib``, ``sim`` and ``vass`` all share, with no heavy imports.

The one exception type for bad user input (:class:`InputError`), the one warning class
(:class:`VassWarning`), atomic file writing (:mod:`vass_base.atomic`) and the one definition
of a command's chattering (:mod:`vass_base.chattering`, numpy), which the simulator and vass's
metrics both report.  Nothing here imports OpenCV, matplotlib or pandas, so the simulator's core
and the geometry load no image or plotting library through it.
"""

from vass_base.errors import InputError, SidecarFileWarning, VassWarning

__all__ = ["InputError", "SidecarFileWarning", "VassWarning"]
