"""``vass live``: ground truth while the experiment runs.

A camera's stream (UDP, RTSP, SRT, TCP, a V4L2 device, or a file played at its own rate) is
received with each packet's arrival time on the host's clock (:mod:`.receiver`), recorded as
received (:mod:`.recorder`), decoded and tracked frame by frame with the same detection and
tracking objects as ``vass track`` (:mod:`.loop`), frames skipped when processing falls behind so
that the lag never grows (:mod:`.pacing`), and every pose stamped with its capture time on the
host's clock (:mod:`.stamps`) and published: ROS 2 CDR over Zenoh (:mod:`.zenoh_out`), a Foxglove
WebSocket server (:mod:`.foxglove_out`) and a ROS 2 MCAP bag (:mod:`.mcap_out`); a status line
each second (:mod:`.status`); at the end the session folder (:mod:`.session`).
"""

from __future__ import annotations

from typing import Any

__all__ = ["LiveOptions", "LiveResult", "live"]


def __getattr__(name: str) -> Any:
    # the loop imports PyAV, pandas and the trackers: only when used (the CLI's parser is cheap)
    if name in __all__:
        from vass.live import loop

        return getattr(loop, name)
    raise AttributeError(name)
