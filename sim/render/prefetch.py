"""Compose frames on a worker thread while the encoder works on the ones before.

x264 at ``ultrafast`` keeps the machine's cores only partly busy (about 1.7 of 2 here), and
composing a 2.7K frame (noise on three planes, the LED's neighbourhood, written straight into a
``VideoFrame``'s planes) costs a fifth of the encoder's CPU time.  Done in turn they add up;
done side by side the composition fills part of the encoder's idle time.  OpenCV and PyAV's
encoder release the GIL in their long calls, so a thread is enough.

The worker composes at most ``ahead`` frames in advance (memory: ``ahead + 2`` frames).  An
exception in the worker is raised in the consumer, with its traceback; closing the iterator
early (the consumer failed, or was interrupted) stops the worker before it returns.

The frames are a ring of ``ahead + 2`` reused ``VideoFrame`` objects: a frame goes back to the
worker when the consumer asks for the next one (it has encoded it by then), and is made
writable before it is composed again (``av_frame_make_writable``: a copy only if an encoder
still holds a reference to its buffer, which x264 does not: it copies its input).  A fresh
6 MB frame per 2.7K frame would cost the kernel ~600 page faults and their zeroing each, a
tenth of the composition's own time.
"""

from __future__ import annotations

import contextlib
import queue
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import av

from sim.render.encoder import blank_yuv420p_frame, yuv420p_planes

_DONE = object()


class _Stopped(Exception):
    """The consumer stopped while the worker waited for a free frame."""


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
    spare: queue.Queue = queue.Queue()  # frames the consumer is done with
    made = 0
    stop = threading.Event()

    def next_frame() -> tuple[av.VideoFrame, tuple]:
        """A free frame of the ring (a new one while the ring is not full) and its planes."""
        nonlocal made
        if made < max(1, ahead) + 2:
            made += 1
            return blank_yuv420p_frame(width, height)
        while not stop.is_set():
            try:
                frame = spare.get(timeout=0.1)
            except queue.Empty:
                continue
            frame.make_writable()
            return frame, yuv420p_planes(frame)
        raise _Stopped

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
                frame, planes = next_frame()
                compose_planes(n, *planes)
                if not put(frame):
                    return
        except _Stopped:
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
            spare.put(item)  # asked for the next frame: done with this one

    worker = threading.Thread(target=work, name="compose-frames", daemon=True)
    worker.start()
    try:
        yield frames()
    finally:
        stop.set()
        worker.join()
