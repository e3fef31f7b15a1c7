"""Poses over Zenoh: ROS 2 CDR ``PoseStamped`` on ``vass/<robot>/pose``, status on
``vass/status``.

The session listens on an endpoint (default ``tcp/127.0.0.1:7447``) so that a Zenoh router, a
``zenoh-bridge-ros2dds`` (which turns the keys into ROS 2 topics ``/vass/<robot>/pose``) or any
Zenoh application connects to it; multicast scouting is off (no traffic beyond the endpoint).
"""

from __future__ import annotations

import json

from vass_base.errors import InputError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


def pose_key(robot: str) -> str:
    """The key of a robot's poses (``vass/led/pose`` for the LED alone)."""
    return f"vass/{robot}/pose"


class ZenohPublisher:
    """A Zenoh session listening on ``endpoint``, with one publisher per robot.

    Parameters
    ----------
    endpoint
        Zenoh locator to listen on (``tcp/HOST:PORT``, ``udp/...``).
    robots
        The robots' names (``led`` for the LED alone).

    Raises
    ------
    InputError
        The endpoint is malformed or cannot be listened on (port taken).
    """

    def __init__(self, endpoint: str, robots: list[str]) -> None:
        import zenoh

        config = zenoh.Config()
        config.insert_json5("mode", json.dumps("peer"))
        config.insert_json5("listen/endpoints", json.dumps([endpoint]))
        config.insert_json5("scouting/multicast/enabled", "false")
        try:
            self.session = zenoh.open(config)
        except Exception as exc:  # zenoh raises its own ZError for a taken or bad endpoint
            raise InputError(f"--zenoh: cannot listen on {endpoint!r} ({exc}); give a free "
                             "endpoint such as tcp/127.0.0.1:7448") from None
        self.endpoint = endpoint
        self._poses = {robot: self.session.declare_publisher(
            pose_key(robot), encoding=zenoh.Encoding.APPLICATION_CDR, express=True)
            for robot in robots}
        self._status = self.session.declare_publisher(
            "vass/status", encoding=zenoh.Encoding.APPLICATION_JSON)

    def pose(self, robot: str, cdr: bytes) -> None:
        """Publish one CDR-encoded pose."""
        self._poses[robot].put(cdr)

    def status(self, status: dict) -> None:
        """Publish the status (JSON: frames in, tracked, skipped, dropped, latency)."""
        self._status.put(json.dumps(status))

    def close(self) -> None:
        for publisher in (*self._poses.values(), self._status):
            publisher.undeclare()
        self.session.close()
