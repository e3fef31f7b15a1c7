"""A Foxglove WebSocket server (foxglove-sdk): the poses and a downscaled live image.

Channels: ``/vass/<robot>/pose`` (``foxglove.PoseInFrame``), ``/tf`` (``foxglove.FrameTransform``
from ``floor`` to each robot), ``/vass/image`` (``foxglove.CompressedImage``, JPEG, the frame
shrunk by ``IMAGE_SHRINK`` with the detections circled, at most ``IMAGE_RATE_HZ``; made only
while a client subscribes) and ``/vass/status`` (JSON).  Open Foxglove, *Open connection*,
``ws://HOST:PORT``.
"""

from __future__ import annotations

import math

import numpy as np

from vass.live.messages import FRAME_ID
from vass_base.errors import InputError

DEFAULT_PORT = 8765
#: The live image's size divided by this (a 2.7K frame becomes 676x380).
IMAGE_SHRINK = 4
#: Images per second at most: enough to watch, cheap to make (JPEG of a small grey frame).
IMAGE_RATE_HZ = 10.0


class FoxglovePublisher:
    """The server and its channels.

    Parameters
    ----------
    port
        TCP port to serve on (0: any free one, see :attr:`port`).
    robots
        The robots' names.
    host
        Address to bind (default: this machine only; ``0.0.0.0`` for the lab's network).
    """

    def __init__(self, port: int, robots: list[str], *, host: str = "127.0.0.1") -> None:
        import foxglove
        from foxglove.channels import (
            CompressedImageChannel,
            FrameTransformChannel,
            PoseInFrameChannel,
        )

        _quiet_sdk(foxglove)
        try:
            self.server = foxglove.start_server(name="vass live", host=host, port=port)
        except Exception as exc:  # the SDK raises its own error for a taken port
            raise InputError(f"--foxglove: cannot serve on {host}:{port} ({exc}); give a free "
                             "port") from None
        self.port = int(self.server.port)
        self._poses = {robot: PoseInFrameChannel(f"/vass/{robot}/pose") for robot in robots}
        self._tf = FrameTransformChannel("/tf")
        self._image = CompressedImageChannel("/vass/image")
        self._status = foxglove.Channel("/vass/status")  # JSON, any dict
        self._last_image = -math.inf

    def pose(self, robot: str, stamp: float, x: float, y: float, z: float,
             yaw: float | None) -> None:
        """Publish one pose (floor frame, m; capture time on the host's clock, s)."""
        from foxglove.messages import (
            FrameTransform,
            Pose,
            PoseInFrame,
            Quaternion,
            Timestamp,
            Vector3,
        )

        half = 0.5 * yaw if yaw is not None and math.isfinite(yaw) else 0.0
        sec = math.floor(stamp)
        when = Timestamp(sec=int(sec), nsec=min(int(round((stamp - sec) * 1e9)), 999_999_999))
        rotation = Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))
        position = Vector3(x=float(x), y=float(y), z=float(z))
        self._poses[robot].log(PoseInFrame(timestamp=when, frame_id=FRAME_ID,
                                           pose=Pose(position=position, orientation=rotation)))
        self._tf.log(FrameTransform(timestamp=when, parent_frame_id=FRAME_ID,
                                    child_frame_id=robot, translation=position,
                                    rotation=rotation))

    def wants_image(self, now: float) -> bool:
        """Whether to make an image now (a client subscribes and the last one is old)."""
        return self._image.has_sinks() and now - self._last_image >= 1.0 / IMAGE_RATE_HZ

    def image(self, now: float, stamp: float, luma: np.ndarray, luma_max: int,
              spots: list[tuple[float, float]]) -> None:
        """Publish the frame, shrunk, with a circle around each detection (px of the frame)."""
        import cv2
        from foxglove.messages import CompressedImage, Timestamp

        self._last_image = now
        small = luma[::IMAGE_SHRINK, ::IMAGE_SHRINK]
        if luma_max != 255:
            small = (small.astype(np.float32) * (255.0 / luma_max)).astype(np.uint8)
        picture = cv2.cvtColor(np.ascontiguousarray(small), cv2.COLOR_GRAY2BGR)
        for u, v in spots:
            centre = (int(round(u / IMAGE_SHRINK)), int(round(v / IMAGE_SHRINK)))
            cv2.circle(picture, centre, 8, (0, 255, 0), 1, cv2.LINE_AA)
        ok, jpeg = cv2.imencode(".jpg", picture, [cv2.IMWRITE_JPEG_QUALITY, 80])
        if ok:
            sec = math.floor(stamp)
            self._image.log(CompressedImage(
                timestamp=Timestamp(sec=int(sec), nsec=int((stamp - sec) * 1e9)),
                frame_id="camera", data=jpeg.tobytes(), format="jpeg"))

    def status(self, status: dict) -> None:
        """Publish the status line's numbers."""
        self._status.log(status)

    def close(self) -> None:
        self.server.stop()


def _quiet_sdk(foxglove) -> None:
    """The SDK's own log lines (a client dropping its connection) are not ours to show on
    stderr: only CRITICAL, which it never logs.  A handler on the root logger first, so that
    the SDK's ``logging.basicConfig`` adds no stderr handler of its own."""
    import logging

    root = logging.getLogger()
    if not root.handlers:
        root.addHandler(logging.NullHandler())
    foxglove.set_log_level(logging.CRITICAL)
