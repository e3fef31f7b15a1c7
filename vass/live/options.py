"""The checks of ``vass live``'s own options, light enough to run before the source is opened."""

from __future__ import annotations

import math

from vass_base.errors import InputError


def check_session_options(*, duration: float | None, latency: float | None,
                          foxglove: int | None) -> None:
    """Refuse a duration that is not a positive number of seconds, a latency outside
    0..10 s, or a port outside 0..65535.

    Raises
    ------
    InputError
        With the one line that says which option and what it takes.
    """
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration must be a positive number of seconds, got {duration}")
    if latency is not None and not (math.isfinite(latency) and 0 <= latency < 10):
        raise InputError(f"--latency must be between 0 and 10 s (the stream's delay from "
                         f"exposure to arrival), got {latency}")
    if foxglove is not None and not 0 <= foxglove <= 65535:
        raise InputError(f"--foxglove port must be 0..65535, got {foxglove}")
