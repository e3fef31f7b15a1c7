"""Named defaults of the synthetic lab that more than one room uses (standard library only, so
the command line's parsers may import them cheaply).
"""

from __future__ import annotations

#: Video time at robot time 0 (s): the camera was started 2.3174 s before the robot's clock read
#: 0 -- not a multiple of the frame period, so alignment has a sub-frame offset to find.  The
#: renderer's default and the demo's first run's.
DEFAULT_CLOCK_OFFSET_S = 2.3174
