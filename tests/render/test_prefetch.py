"""The composing thread of ``vass render``: order, errors, early stop, same bytes as in turn."""

import threading

import numpy as np
import pytest

from sim.render.encoder import blank_yuv420p_frame
from sim.render.prefetch import composed_frames


def _stamp(n, y, cb, cr):
    y[:] = n % 256
    cb[:] = 100
    cr[:] = 200


def test_frames_arrive_in_order_with_their_content():
    with composed_frames(_stamp, 7, 64, 32) as frames:
        values = [int(f.to_ndarray()[0, 0]) for f in frames]
    assert values == list(range(7))


def test_an_error_on_the_composing_thread_reaches_the_consumer():
    def failing(n, *planes):
        if n == 2:
            raise ValueError("frame 2 is broken")
        _stamp(n, *planes)

    got = []
    with pytest.raises(ValueError, match="frame 2 is broken"), \
            composed_frames(failing, 10, 64, 32) as frames:
        for frame in frames:
            got.append(int(frame.to_ndarray()[0, 0]))
    assert got == [0, 1]


def test_leaving_early_stops_the_worker():
    # the worker by its name: other threads of the session (a library's monitor thread, say)
    # may come and go meanwhile
    def workers():
        return [t for t in threading.enumerate() if t.name == "compose-frames" and t.is_alive()]

    before = len(workers())
    with composed_frames(_stamp, 10_000, 64, 32, ahead=2) as frames:
        next(frames)
        assert len(workers()) == before + 1
    assert len(workers()) == before


def test_planes_of_a_video_frame_take_the_composers_bytes(gopro_camera):
    """Composing into a VideoFrame's own (row-padded) planes gives the buffer path's bytes."""
    from sim.render.dark_room import render_background
    from sim.render.footage import RenderOptions, effective_camera
    from sim.render.frames import FrameComposer
    from sim.render.placement import crop_camera
    from sim.render.truth import LedPath

    options = RenderOptions()
    t = np.arange(-10.0, 10.0, 0.001)
    led = np.stack([np.cos(0.01 * t), np.sin(0.01 * t), np.full_like(t, 0.3)], axis=1)
    path = LedPath(t=t, led=led, pose=np.stack([led[:, 0], led[:, 1], t], axis=1))
    u, v = gopro_camera.project(led[:1])[0]
    # an odd chroma width (165) pads the chroma rows: the case the views must get right
    camera = effective_camera(crop_camera(gopro_camera, int(u) - 165, int(v) - 120, 330, 240),
                              options.clock)
    background = render_background(camera, options.room, options.floor)
    composer = FrameComposer(camera, background, options.room, options.led, path, options.clock,
                             options.events, options.seed)
    w, h = camera.intrinsics.size
    for n in (0, 11):
        frame, planes = blank_yuv420p_frame(w, h)
        composer.compose_planes(n, *planes)
        assert planes[1].strides[0] > planes[1].shape[1]
        np.testing.assert_array_equal(frame.to_ndarray(), composer.compose(n))
        assert planes[0].max() >= 200  # the LED (video range: white is 235) is in the picture


def test_the_frames_are_a_ring_reused_once_the_consumer_asks_for_the_next():
    """At most ``ahead + 2`` frame objects, each holding its own frame's content when it
    arrives (the worker never writes into the frame the consumer holds)."""
    seen = []  # held, so that an id is never a collected frame's
    with composed_frames(_stamp, 40, 64, 32, ahead=2) as frames:
        for n, frame in enumerate(frames):
            seen.append(frame)
            assert int(frame.to_ndarray()[0, 0]) == n
            # the worker runs ahead meanwhile: the held frame must keep its content
            threading.Event().wait(0.002)
            assert int(frame.to_ndarray()[0, 0]) == n
    assert len({id(f) for f in seen}) <= 4
