"""The ``flag`` column of ``track.csv`` (docs/design.md, "Files").

- ``ok`` — the LED was found where the motion model expects it, alone: its centre is a
  measurement.
- ``missing`` — no spot where the LED can be (occluded, out of view, lights on): ``u, v, x, y``
  are empty.  Gaps are never bridged silently.
- ``ambiguous`` — a spot was taken as the LED but its identity or its centre is in doubt: another
  moving light inside the gate, the spot merged with a known static light, the spot cut by the
  image border, the spot dimmed (the LED hidden for part of the exposure, as an occlusion starts
  or ends, so its centre is the visible part's), or no light moved during the whole video (so
  the LED could not be told from a steady lamp).  ``u, v, x, y`` hold the spot's centre; use
  with care.
- ``interpolated`` — filled in between two ``ok`` rows by the optional gap interpolation
  (``--interpolate-gaps N``); not a measurement.
"""

OK = "ok"
MISSING = "missing"
AMBIGUOUS = "ambiguous"
INTERPOLATED = "interpolated"
FLAGS = (OK, MISSING, AMBIGUOUS, INTERPOLATED)
