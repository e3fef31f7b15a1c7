"""A minimal WebSocket client (RFC 6455, text frames only) for checking the Foxglove server's
channels without adding a WebSocket package: connect, read the server's JSON messages."""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import time

SUBPROTOCOL = "foxglove.sdk.v1"  # foxglove-sdk 0.30 refuses foxglove.websocket.v1


def read_json_messages(host: str, port: int, *, until_ops: set[str], timeout: float = 10.0,
                       subprotocol: str = SUBPROTOCOL) -> list[dict]:
    """The JSON (text) messages the server sends until one of each op in ``until_ops`` has
    come (or ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    sock = socket.create_connection((host, port), timeout=timeout)
    try:
        key = base64.b64encode(os.urandom(16)).decode()
        sock.sendall((f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                      f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                      f"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: {subprotocol}\r\n"
                      "\r\n").encode())
        buffer = b""
        while b"\r\n\r\n" not in buffer:
            buffer += _recv(sock, deadline)
        head, buffer = buffer.split(b"\r\n\r\n", 1)
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise ConnectionError(f"no WebSocket upgrade: {head[:200]!r}")
        messages, seen = [], set()
        while not until_ops <= seen and time.monotonic() < deadline:
            frame, buffer = _frame(sock, buffer, deadline)
            opcode, payload = frame
            if opcode == 1:
                message = json.loads(payload)
                messages.append(message)
                seen.add(message.get("op"))
        return messages
    finally:
        sock.close()


def _recv(sock: socket.socket, deadline: float) -> bytes:
    sock.settimeout(max(deadline - time.monotonic(), 0.01))
    data = sock.recv(65536)
    if not data:
        raise ConnectionError("the server closed the connection")
    return data


def _frame(sock: socket.socket, buffer: bytes, deadline: float) -> tuple[tuple[int, bytes],
                                                                         bytes]:
    def need(n: int) -> None:
        nonlocal buffer
        while len(buffer) < n:
            buffer += _recv(sock, deadline)

    need(2)
    opcode = buffer[0] & 0x0F
    length = buffer[1] & 0x7F
    offset = 2
    if length == 126:
        need(4)
        length = struct.unpack(">H", buffer[2:4])[0]
        offset = 4
    elif length == 127:
        need(10)
        length = struct.unpack(">Q", buffer[2:10])[0]
        offset = 10
    need(offset + length)
    payload = buffer[offset:offset + length]
    return (opcode, payload), buffer[offset + length:]
