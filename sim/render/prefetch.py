"""Compose frames on a worker thread while the encoder works on the ones before.

x264 at ``ultrafast`` keeps the machine's cores only partly busy (about 1.7 of 2 here), and
composing a 2.7K frame (noise on three planes, the LED's neighbourhood, written straight into a
``VideoFrame``'s planes) costs a fifth of the encoder's CPU time.  Done in turn they add up;
done side by side the composition fills part of the encoder's idle time.  OpenCV and PyAV's
encoder release the GIL in their long calls, so a thread is enough.

The worker composes at most ``ahead`` frames in advance (memory: ``ahead + 2`` frames).  An
exception in the worker is raised in the consumer, with its traceback; closing the iterator
early (the consumer failed, or was interrupted) stops the worker before it returns.
"""

from __future__ import annotations

import contextlib
import queue
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import av

from sim.render.encoder import blank_yuv420p_frame

_DONE = object()


@dataclass(frozen=True)
class _Failure:
    error: BaseException


@contextlib.contextmanager
def composed_frames(compose_planes: Callable[..., None], count: int, width: int, height: int,
                    ahead: int = 2) -> Iterator[Iterator[av.VideoFrame]]:
    """Frames ``0 .. count - 1`` as ``VideoFrame`` objects, composed on a worker thread.

    Parameters
    ----------
    compose_planes
        ``compose_planes(n, y, cb, cr)`` writing frame ``n`` into the three planes (for instance
        :meth:`sim.render.frames.FrameComposer.compose_planes`).
    count
        Number of frames.
    width, height
        Frame size (px).
    ahead
        Frames composed in advance at most.

    Yields
    ------
    Iterator[av.VideoFrame]
        The frames in order (pts not set); use inside the ``with`` block.
    """
    pending: queue.Queue = queue.Queue(maxsize=max(1, ahead))
    stop = threading.Event()

    def put(item: object) -> bool:
        while not stop.is_set():
            try:
                pending.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def work() -> None:
        try:
            for n in range(count):
                frame, planes = blank_yuv420p_frame(width, height)
                compose_planes(n, *planes)
                if not put(frame):
                    return
        except BaseException as exc:  # handed to the consumer, raised there
            put(_Failure(exc))
            return
        put(_DONE)

    def frames() -> Iterator[av.VideoFrame]:
        while True:
            item = pending.get()
            if item is _DONE:
                return
            if isinstance(item, _Failure):
                raise item.error
            yield item

    worker = threading.Thread(target=work, name="compose-frames", daemon=True)
    worker.start()
    try:
        yield frames()
    finally:
        stop.set()
        worker.join()
