"""Time and space alignment of a camera track with a robot log.

- :mod:`vass.alignment.time_offset`: coarse offset from speed profiles over every overlap;
- :mod:`vass.alignment.fit`: joint robust fit of offset, drift, SE(2)/Sim(2) and lever arm;
- :mod:`vass.alignment.geometry`: planar transforms and the closed-form first fit;
- :mod:`vass.alignment.interpolation`: the log as a continuous trajectory;
- :mod:`vass.alignment.align_log`: :func:`align` (``vass.align``) and :func:`align_files`.
"""

from vass.alignment.align_log import AlignmentResult, AlignmentWarning, align, align_files
from vass.alignment.options import AlignOptions

__all__ = ["AlignOptions", "AlignmentResult", "AlignmentWarning", "align", "align_files"]
