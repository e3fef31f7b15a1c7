"""The live loop: packets in, poses out, the session written at the end.

Per packet (taken from the receiver's queue, :mod:`.receiver`): decode it (unless the lag policy
drops it, :mod:`.pacing`), record it as received (:mod:`.recorder`), and for each decoded frame
either track it with the frame step of ``vass track`` (:class:`~vass.tracking.frame_loop.
FrameStep`, with the LED's or the marker file's association: the same per-frame work as the
frame loop of ``vass track``, called on each frame as it arrives; with a tags file the per-frame
step of ``vass track --tags``, :mod:`.tag_live`) and publish its poses, or skip it (its row
``missing``).  At the end (``duration`` reached, a file played to its end, the
stream stopped, or a signal) the rows become ``track.csv`` exactly as ``vass track`` makes them,
with ``t`` on the host's clock (:mod:`.stamps`), and the session is written (:mod:`.session`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import queue
import signal
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any, TextIO

import av
import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.live.foxglove_out import FoxglovePublisher
from vass.live.mcap_out import McapRecorder
from vass.live.messages import pose_cdr
from vass.live.options import check_session_options
from vass.live.pacing import LagPolicy
from vass.live.receiver import LiveReceiver
from vass.live.recorder import Recorder
from vass.live.session import LatencyLog, create_folder, latency_summary, prepare_folder
from vass.live.stamps import HostClock
from vass.live.status import StatusLine
from vass.live.tag_live import FramePose, LiveTags, check_tags, tags_csv_path
from vass.live.udp_loss import rmem_max
from vass.live.zenoh_out import ZenohPublisher
from vass.markers.pose import rigid_pose
from vass.tracking.flags import MISSING, OK
from vass.tracking.frame_loop import new_counts
from vass.tracking.frame_timing import resolve_timing
from vass.tracking.marker_tracker import LightResult, MarkerTracker
from vass.tracking.metric import scale_px_per_m, to_metres
from vass.tracking.track_led import LedRows, led_step, led_table
from vass.tracking.track_markers import MarkerRows, marker_step, marker_tables
from vass.tracking.track_video import (
    TrackOptions,
    TrackWarning,
    as_calibration,
    check_against_video,
    track_summary,
)
from vass.tracking.tracker import LedTracker
from vass.video.source import LumaFrame, chroma_planes, luma_plane
from vass_base.atomic import partial_path
from vass_base.errors import InputError
from vass_base.tag_file import TagSet

#: Signals ignored while the session is being written.
_FINALISE_IGNORES = ("SIGINT", "SIGTERM", "SIGHUP")
#: Ends of a session that are the one asked for (anything else leaves it partial).
_ASKED_ENDS = ("duration", "end of file")


@dataclass(frozen=True)
class LiveOptions:
    """Options of :func:`live`.

    Parameters
    ----------
    track
        Detection, association and marker options, as ``vass track`` takes them
        (:class:`~vass.tracking.track_video.TrackOptions`).
    zenoh
        Zenoh endpoint to listen on (``tcp/127.0.0.1:7447``); None: no Zenoh.
    foxglove
        Foxglove WebSocket port (8765; 0 picks a free one); None: no server.
    foxglove_host
        Address the Foxglove server binds.
    duration
        Stop after this many seconds of stream (s); None: until the stream ends or a signal.
    latency
        The stream's latency (s): first row's exposure to the packet's arrival; None: 0, and
        ``track.json`` says it was not given.
    realtime
        Play a file source at its own frame rate.
    decoder_threads
        Frame threads of the decoder (1: slice threads only, the lowest latency; see
        :class:`~vass.live.receiver.LiveReceiver`).
    tags
        AprilTag robots (``tags.json``, :class:`vass_base.tag_file.TagSet`): tracked as
        ``vass track --tags`` tracks them (:mod:`.tag_live`) instead of lights; None: lights.
    """

    track: TrackOptions = field(default_factory=TrackOptions)
    zenoh: str | None = None
    foxglove: int | None = None
    foxglove_host: str = "127.0.0.1"
    duration: float | None = None
    latency: float | None = None
    realtime: bool = False
    decoder_threads: int = 1
    tags: TagSet | None = None

    def __post_init__(self) -> None:
        check_session_options(duration=self.duration, latency=self.latency,
                              foxglove=self.foxglove)


@dataclass
class LiveResult:
    """What a session made.

    Attributes
    ----------
    folder
        The session folder.
    table
        ``track.csv`` (``t`` on the host's clock).
    lights
        ``lights.csv`` with a marker file, else None.
    summary
        What ``track.json`` holds.
    latency
        ``latency.csv``.
    end
        Why the session ended (``duration``, ``end of file``, the stream's stop, ``signal N``).
    partial
        The session did not end as asked (the stream stopped, or a signal).
    signum
        The signal that ended it, or None.
    tags
        ``tags.csv`` with a tags file, else None.
    """

    folder: Path
    table: pd.DataFrame
    lights: pd.DataFrame | None
    summary: dict
    latency: pd.DataFrame
    end: str
    partial: bool
    signum: int | None = None
    tags: pd.DataFrame | None = None


def live(source: str | LiveReceiver, calibration: Calibration | str | Path, output: str | Path, *,
         options: LiveOptions | None = None, status: TextIO | None = sys.stdout) -> LiveResult:
    """Track a live stream, publish its poses, and record the session.

    Parameters
    ----------
    source
        Anything FFmpeg opens live (``udp://@:8554``, ``rtsp://...``, ``srt://...``,
        ``tcp://...``, ``/dev/video0``), or a file with ``options.realtime``; or a
        :class:`~vass.live.receiver.LiveReceiver` already started (the command line starts
        opening the source before it loads the trackers, to answer within 5 s).
    calibration
        The camera's calibration (its image size must be the stream's).
    output
        The session folder (new or empty).
    options
        :class:`LiveOptions`.
    status
        Where the status lines go (None: nowhere).

    Returns
    -------
    LiveResult
        The session's track, description and latencies.

    Raises
    ------
    InputError
        The source does not answer (within 5 s), is not a video, its size is not the
        calibration's, the folder is not new, or no frame arrived; or, with tags, none of the
        file's showed in the first seconds (what arrived is kept as ``video.partial.ts`` and
        ``latency.partial.csv``, and the message says where).
    """
    opts = options or LiveOptions()
    calib = as_calibration(calibration)
    name = source.source if isinstance(source, LiveReceiver) else str(source)
    folder = prepare_folder(output, name)
    markers = opts.track.marker
    robots = _robot_names(opts)
    if opts.tags is not None:
        check_tags(opts.tags, calib)
    # What is slow to start (servers, the type store) comes before the stream is opened: from
    # then on its packets queue up, and a backlog at the start is latency.  (The command line
    # starts opening earlier, to answer within 5 s while it loads the trackers.)
    publishers = _Publishers(opts, robots)
    try:
        receiver = (source if isinstance(source, LiveReceiver)
                    else LiveReceiver(str(source), realtime=opts.realtime,
                                      decoder_threads=opts.decoder_threads))
    except BaseException:
        publishers.close()
        raise
    try:
        receiver.wait_open()  # started here unless it was
        info = receiver.info
        calib.intrinsics.check_image_size(info.width, info.height, f"the stream {name!r}")
        check_against_video(opts.track, calib, info)
        if markers is not None:
            _check_marker_heights(markers, calib)
        session = _Session(receiver, publishers, calib, folder, opts, status)
    except BaseException:
        receiver.close()
        publishers.close()
        raise
    return session.run()


def _robot_names(opts: LiveOptions) -> list[str]:
    """The names poses are published under (``led`` for the LED alone)."""
    if opts.tags is not None:
        return list(opts.tags.robots)
    markers = opts.track.marker
    return [r.name for r in markers.robots] if markers is not None else ["led"]


class _Publishers:
    """The live outputs that do not write files: Zenoh and Foxglove."""

    def __init__(self, opts: LiveOptions, robots: list[str]) -> None:
        from vass.live.messages import typestore

        typestore()
        self.zenoh = self.foxglove = None
        self.zenoh = ZenohPublisher(opts.zenoh, robots) if opts.zenoh else None
        try:
            self.foxglove = (FoxglovePublisher(opts.foxglove, robots, host=opts.foxglove_host)
                             if opts.foxglove is not None else None)
        except BaseException:
            self.close()
            raise
        self.foxglove_port = self.foxglove.port if self.foxglove is not None else None

    def close(self) -> None:
        for name in ("zenoh", "foxglove"):
            publisher = getattr(self, name, None)
            if publisher is not None:
                publisher.close()
                setattr(self, name, None)


def _check_marker_heights(markers: Any, calib: Calibration) -> None:
    heights = [light.z for robot in markers.robots for light in robot.lights]
    camera_height = float(calib.camera.pose.height)
    if max(heights) >= camera_height:
        raise InputError(f"a light of the marker file is {max(heights):g} m up, at or above "
                         f"the camera ({camera_height:.2f} m above the floor); heights are in "
                         "metres")


class _Session:
    """One running session (see module docs)."""

    def __init__(self, receiver: LiveReceiver, publishers: _Publishers, calib: Calibration,
                 folder: Path, opts: LiveOptions, status: TextIO | None) -> None:
        self.receiver, self.calib, self.opts = receiver, calib, opts
        self.topts = opts.track
        self.info = info = receiver.info
        self.markers = self.topts.marker
        self.tags = opts.tags
        self.robots = _robot_names(opts)
        self.period = 1.0 / float(info.average_rate) if info.average_rate else 1 / 30
        self.time_base = float(info.time_base)
        self.policy = LagPolicy(self.period)
        self.clock = HostClock(opts.latency or 0.0)
        self.status = StatusLine(status)
        self.latency = LatencyLog()
        self.counts = new_counts()
        self.undecodable = 0
        self.index = 0
        self.arrivals: dict[int, float] = {}
        self.first_arrival: float | None = None
        self.steady_from: int | None = None  # first frame with nothing waiting behind it
        self._outputs: list[Any] = []
        self._to_bag: list[tuple[str, int, bytes]] = []  # poses published, not yet in the bag
        self.publishers = publishers
        self.zenoh, self.foxglove = publishers.zenoh, publishers.foxglove
        self._made_folder = not folder.exists()
        self.folder = create_folder(folder)
        self.timing = resolve_timing(calib, self.folder / "video.ts", None,
                                     exposure_file=self.topts.exposure_file,
                                     profile=self.topts.camera_profile)
        self._make_tracker()
        try:
            self.recorder = Recorder(self.folder, receiver.stream)
            self._outputs.append(self.recorder)
            self.mcap = McapRecorder(self.folder, self.robots)
            self._outputs.append(self.mcap)
        except BaseException:
            self._discard()
            raise

    def _make_tracker(self) -> None:
        info, calib, topts = self.info, self.calib, self.topts
        size = (info.width, info.height)
        if self.tags is not None:
            self.rows = self.step = LiveTags(self.tags, calib, self.timing,
                                             self.receiver.source)
        elif self.markers is None:
            self.px_per_m = scale_px_per_m(calib, topts.marker_height)
            self.tracker = LedTracker(topts.tracker, self.px_per_m, size)
            self.rows: Any = LedRows()
            self.step = led_step(info, self.timing, topts, self.tracker, self.rows, self.counts)
        else:
            heights = [light.z for robot in self.markers.robots for light in robot.lights]
            self.px_per_m = scale_px_per_m(calib, float(np.mean(heights)))
            self.tracker = MarkerTracker(self.markers, calib, topts.tracker,
                                         topts.marker_tracker, self.px_per_m, size)
            self.rows = MarkerRows()
            self.step = marker_step(info, self.timing, topts, self.tracker, self.rows,
                                    self.counts)
            self.n_lights = sum(len(robot.lights) for robot in self.markers.robots)
            # the marker tracker imports its assignment solver at the first acquisition (~1 s):
            # now, before the stream's frames wait on it
            import scipy.optimize  # noqa: F401

    # -- the loop ------------------------------------------------------------------------------
    def run(self) -> LiveResult:
        end, signum = "the stream ended", None
        # What is loaded by now (numpy, pandas, zenoh, rosbags: ~100 000 objects) is out of the
        # collector's sight: a full collection scanned it all (186 ms on a loaded machine).
        gc.freeze()
        try:
            try:
                self.receiver.begin()
                end = self._loop()
            except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP raised as one
                signum = int(getattr(exc, "signum", signal.SIGINT))
                end = f"signal {signum}"
            except InputError as exc:  # e.g. no tag of the tags file in the first seconds
                if self.tags is None or not self.recorder.packets:
                    self._abandon()
                    raise
                self.status.close()
                self.receiver.stop()
                self._drain()
                with contextlib.closing(self.receiver):
                    raise self._keep_received(exc) from None
            return self._finish(end, signum)
        finally:
            gc.unfreeze()

    def _loop(self) -> str:
        duration = self.opts.duration
        while True:
            try:
                item = self.receiver.queue.get(timeout=0.1)
            except queue.Empty:
                item = None
            now = time.time()
            if duration is not None and self.first_arrival is not None:
                # the stream's first ``duration`` seconds: by arrival (a backlog queued at the
                # start is still worked off), or by the clock once nothing is queued
                ended = (item.arrival if item is not None else now) - self.first_arrival
                if ended >= duration:
                    if item is not None and item.packet is not None:
                        self.recorder.write(item.packet)
                    return "duration"
            if item is None:
                continue
            if item.packet is None:
                return item.end or "the stream ended"
            if self.first_arrival is None:
                self.first_arrival = item.arrival
            self._packet(item.packet, item.arrival)
            if self.status.due(now):
                self._show_status(now)

    def _packet(self, packet: av.Packet, arrival: float) -> None:
        if not self.policy.decode_packet(time.time(), arrival, bool(packet.is_keyframe)):
            time_s = (packet.pts * self.time_base if packet.pts is not None
                      else self.index * self.period)
            self._skipped_row(time_s, arrival)
            self.recorder.write(packet)
            return
        if packet.pts is not None:
            self.arrivals[packet.pts] = arrival
        decoding = time.time()
        try:
            frames = self.receiver.codec_context.decode(packet)
        except av.error.FFmpegError:  # e.g. packets before the first key frame
            self.undecodable += 1
            frames = []
        decoded = time.time()
        try:
            for frame in frames:
                self._frame(frame, arrival, (decoding, decoded))
        finally:  # recorded once its poses are out (a 2.7K key frame is 1.5 MB to write)
            self.recorder.write(packet)

    def _frame(self, frame: av.VideoFrame, fallback_arrival: float,
               decode: tuple[float, float]) -> None:
        """Track one decoded frame, or skip it; ``decode`` is when the decoder call that gave
        it began and ended (host clock, s)."""
        arrival = self.arrivals.pop(frame.pts, fallback_arrival) if frame.pts is not None \
            else fallback_arrival
        time_s = (frame.pts * self.time_base if frame.pts is not None
                  else (self.rows.frame_time[-1] + self.period if self.rows.frame_time else 0.0))
        self.clock.observe(arrival, time_s)
        waiting = self.receiver.queue.qsize()
        if self.steady_from is None and waiting == 0:
            self.steady_from = self.index  # the start-up backlog is caught up
        if not self.policy.track_frame(time.time(), arrival, waiting):
            self._skipped_row(time_s, arrival)
            return
        index = self.index
        self.index += 1
        luma = luma_plane(frame)
        if self.tags is not None:
            result = self.step.track(index, time_s, luma)
        else:
            chroma = chroma_planes(frame) if self.markers is not None else None
            result = self.step(LumaFrame(index, time_s, luma, chroma))
        processed = time.time()
        spots, poses = self._publish(index, time_s, result, processed)
        if self.foxglove is not None and self.foxglove.wants_image(processed):
            self.foxglove.image(processed, self.clock.host_time(time_s), luma,
                                self.info.luma_max, spots)
        published = time.time()
        self._write_bag()
        self.latency.add(index, arrival, processed, published, poses, decode)
        self.status.frame(arrival, published - arrival)

    def _skipped_row(self, time_s: float, arrival: float) -> None:
        """A frame not tracked: a ``missing`` row (the recording has it)."""
        if self.tags is not None:
            self.step.skip(time_s)
        elif self.markers is None:
            self.rows.add(time_s, float("nan"))
        else:
            self.rows.add(time_s, [LightResult(None, MISSING)] * self.n_lights)
        self.latency.add(self.index, arrival)
        self.status.frame(arrival, None)
        self.index += 1

    # -- publication ---------------------------------------------------------------------------
    def _publish(self, index: int, time_s: float, result: Any, now: float
                 ) -> tuple[list[tuple[float, float]], int]:
        """Publish the frame's poses; returns the detections' pixels (for the image) and the
        number of poses published."""
        if self.tags is not None:
            return self._publish_tags(result, now)
        if self.markers is None:
            spot = result.spot
            if spot is None:
                return [], 0
            if result.flag == OK:
                stamp = self.clock.host_time(
                    time_s + self.timing.capture_delay(index, time_s, spot.v))
                x, y = to_metres(self.calib, np.array([[spot.u, spot.v]]),
                                 self.topts.marker_height)[0]
                self._send("led", now, stamp, x, y, self.topts.marker_height, None)
            return [(spot.u, spot.v)], int(result.flag == OK)
        return self._publish_robots(index, time_s, result, now)

    def _publish_robots(self, index: int, time_s: float, result: list[LightResult],
                        now: float) -> tuple[list[tuple[float, float]], int]:
        """Each robot whose lights are all ``ok`` in this frame: its pose from them at once
        (the rigid fit of :func:`vass.markers.pose.rigid_pose`, stamped at the mean of the
        lights' capture times).  The session's ``track.csv`` makes the same fit after bringing
        the lights to one instant along their velocities, a correction below 0.3 mm at
        0.25 m/s, and repairs swaps and predicts headings over frames, which one frame
        cannot."""
        poses, k = 0, 0
        for robot in self.markers.robots:
            mine = result[k:k + len(robot.lights)]
            k += len(robot.lights)
            if not all(r.flag == OK and r.spot is not None for r in mine):
                continue
            uv = [(r.spot.spot.u, r.spot.spot.v) for r in mine]
            xy = np.array([to_metres(self.calib, np.array([point]), light.z)[0]
                           for point, light in zip(uv, robot.lights, strict=True)])
            body = np.array([[light.x, light.y] for light in robot.lights])
            pose = rigid_pose(body, xy, np.ones(len(mine)))
            stamp = float(np.mean([time_s + self.timing.capture_delay(index, time_s, v)
                                   for _u, v in uv]))
            self._send(robot.name, now, self.clock.host_time(stamp), pose.x, pose.y, 0.0,
                       pose.theta)
            poses += 1
        return [(r.spot.spot.u, r.spot.spot.v) for r in result if r.spot is not None], poses

    def _publish_tags(self, result: tuple[list[FramePose], list[tuple[float, float]]],
                      now: float) -> tuple[list[tuple[float, float]], int]:
        """Each robot with a plausible tag in this frame: its one-frame pose (:mod:`.tag_live`)."""
        poses, spots = result
        for pose in poses:
            self._send(pose.robot, now, self.clock.host_time(pose.t), pose.x, pose.y, 0.0,
                       pose.theta)
        return spots, len(poses)

    def _send(self, robot: str, now: float, stamp: float, x: float, y: float, z: float,
              yaw: float | None) -> None:
        cdr = pose_cdr(stamp, x, y, z, yaw)
        if self.zenoh is not None:
            self.zenoh.pose(robot, cdr)
        if self.foxglove is not None:
            self.foxglove.pose(robot, stamp, x, y, z, yaw)
        self._to_bag.append((robot, int(now * 1e9), cdr))

    def _write_bag(self) -> None:
        """The frame's poses into ``live.mcap``, once they are published."""
        for robot, log_time_ns, cdr in self._to_bag:
            self.mcap.pose(robot, log_time_ns, cdr)
        self._to_bag.clear()

    def _show_status(self, now: float) -> None:
        elapsed = now - (self.first_arrival or now)
        status = self.status.status(now, skipped=self.policy.skipped,
                                    dropped=self.policy.dropped, elapsed=elapsed)
        self.status.show(status)
        if self.zenoh is not None:
            self.zenoh.status(status)
        if self.foxglove is not None:
            self.foxglove.status(status)

    # -- the end -------------------------------------------------------------------------------
    def _finish(self, end: str, signum: int | None) -> LiveResult:
        """Write the session (a second Ctrl-C or SIGTERM while it is written is ignored: the
        session is finalised, not left half-written)."""
        previous = {}
        if _main_thread():
            for name in _FINALISE_IGNORES:
                number = getattr(signal, name, None)
                if number is not None:
                    previous[number] = signal.signal(number, signal.SIG_IGN)
        try:
            return self._write(end, signum)
        finally:
            for number, handler in previous.items():
                signal.signal(number, handler)

    def _write(self, end: str, signum: int | None) -> LiveResult:
        self.status.close()
        self.receiver.stop()
        self._drain()
        if signum is None:  # the frames the decoder still holds (B-frames, delay)
            try:
                decoding = time.time()
                for frame in self.receiver.codec_context.decode(None):
                    self._frame(frame, time.time(), (decoding, time.time()))
            except av.error.FFmpegError:
                pass
        with contextlib.closing(self.receiver):
            self._close_publishers()
            if not len(self.rows.frame_time):
                self._discard()
                raise InputError(f"no video frame arrived from {self.receiver.source!r} "
                                 f"({end}); check the stream")
            if self.tags is not None:
                try:  # refuses a stream in which no tag of the file showed, as offline
                    self._tag_result = self.step.result(self.receiver.source)
                except InputError as exc:
                    raise self._keep_received(exc) from None
            video = self.recorder.close()
            self._write_bag()
            mcap = self.mcap.close()
            table, lights = self._tables()
            partial = end not in _ASKED_ENDS
            summary = self._summary(table, end, signum, video, mcap, partial)
            table.attrs["summary"] = summary
            self.latency.write(self.folder / "latency.csv")
            tags = None
            if self.tags is not None:
                from vass.tags.tracker import write_tags_csv

                tags, lights = lights, None  # tags.csv, not lights.csv
                write_tags_csv(tags, tags_csv_path(self.folder / "track.csv"))
            _write_track(table, lights, summary, self.folder / "track.csv", partial)
        return LiveResult(folder=self.folder, table=table, lights=lights, summary=summary,
                          latency=self.latency.table(), end=end, partial=partial,
                          signum=signum, tags=tags)

    def _drain(self) -> None:
        """Record the packets still queued (the recording keeps every packet)."""
        while True:
            try:
                item = self.receiver.queue.get_nowait()
            except queue.Empty:
                return
            if item.packet is not None:
                self.recorder.write(item.packet)

    def _tables(self) -> tuple[pd.DataFrame, pd.DataFrame | None]:
        if self.tags is not None:
            table, lights = self._tag_result.table, self._tag_result.tags
            lights["t"] = self.clock.host_time(lights["t"].to_numpy(dtype=float))
        elif self.markers is None:
            self.step.association.finish()
            table = led_table(self.rows, self.calib, self.timing, self.topts)
            lights = None
        else:
            table, lights = marker_tables(self.rows, self.markers, self.calib, self.timing,
                                          self.topts.pixel_sigma_floor)
            lights["t"] = self.clock.host_time(lights["t"].to_numpy(dtype=float))
        table["t"] = self.clock.host_time(table["t"].to_numpy(dtype=float))
        return table, lights

    def _summary(self, table: pd.DataFrame, end: str, signum: int | None, video: Path | None,
                 mcap: Path, partial: bool) -> dict:
        if self.tags is not None:
            summary = {**self._tag_result.info, "video": str(video)}
        else:
            info = self.info
            recorded = SimpleNamespace(info=dataclasses.replace(info, path=str(video)),
                                       stop=None, skipped_packets=self.undecodable,
                                       paths=[video])
            acquisition = self.tracker.acquisition if self.markers is None else "marker"
            summary = track_summary(table, recorded, self.counts, self.topts, self.px_per_m,
                                    acquisition, signum is not None)
        summary["frames_lost"] = self.policy.skipped + self.policy.dropped
        summary["timing"] = {**self.timing.describe(),
                             "clock": "host (Unix epoch, s): t = frame_time + host_offset_s "
                                      "+ readout_s * v / height + exposure_s / 2"}
        lat = latency_summary(self.latency.latencies())
        summary["live"] = {
            "source": self.receiver.source, "end": end, "partial": partial,
            "signal": signum, "recording": video.name if video else None,
            "mcap": mcap.name, "host_offset_s": self.clock.offset - self.clock.latency,
            "stream_latency_s": self.clock.latency,
            "stream_latency_source": ("--latency" if self.opts.latency is not None
                                      else "not given: 0 s assumed"),
            "frames_in": self.status.frames_in, "frames_tracked": self.policy.tracked,
            "frames_skipped": self.policy.skipped, "frames_dropped": self.policy.dropped,
            "undecodable_packets": self.undecodable,
            "udp_datagrams_lost": self.receiver.datagrams_lost(),
            "decoder_threads": self.receiver.decoder_threads,
            "latency_arrival_to_publication": lat,
            "caught_up_at_frame": self.steady_from,
            "latency_after_catch_up": latency_summary(self.latency.latencies(
                self.steady_from if self.steady_from is not None else len(self.latency.rows))),
            "zenoh": self.opts.zenoh, "foxglove_port": self.publishers.foxglove_port}
        return summary

    def _abandon(self) -> None:
        """Bad input found while running: stop, and leave nothing behind."""
        self.status.close()
        self.receiver.stop()
        with contextlib.closing(self.receiver):
            self._discard()

    def _keep_received(self, exc: InputError) -> InputError:
        """Bad input found once frames arrived (no tag of the tags file showed): no track, but
        the stream as received and its arrival times kept under partial names
        (``video.partial.ts``, ``latency.partial.csv``: they cannot pass for a session), and
        the error saying where.  The receiver is stopped and drained."""
        self._close_publishers()
        video = self.recorder.close(partial=True)
        self.mcap.discard()  # no pose was published: no robot was seen
        self.latency.write(partial_path(self.folder / "latency.csv"))
        return InputError(f"{exc}; the stream as received ({self.recorder.packets} packets) "
                          f"is kept in {str(video)!r} (no track: 'vass track' it with the "
                          "right --tags file)")

    def _close_publishers(self) -> None:
        self.publishers.close()
        self.zenoh = self.foxglove = None

    def _discard(self) -> None:
        for output in self._outputs:
            output.discard()
        self._close_publishers()
        if self._made_folder:
            try:
                self.folder.rmdir()  # left empty: a failed session leaves nothing behind
            except OSError:
                pass


def _write_track(table: pd.DataFrame, lights: pd.DataFrame | None, summary: dict, path: Path,
                 partial: bool) -> None:
    from vass.formats.track_csv import (
        lights_path,
        write_lights_csv,
        write_track_csv,
        write_track_sidecar,
    )

    write_track_csv(table, path)
    if lights is not None:
        write_lights_csv(lights, lights_path(path))
    write_track_sidecar(summary, path, partial=partial)
    if summary["frames_lost"] and not partial:
        warnings.warn(f"{summary['frames_lost']} frames were not tracked to stay live (the "
                      "recording has them: 'vass track' on it tracks every frame)",
                      TrackWarning, stacklevel=3)
    lost = summary["live"]["udp_datagrams_lost"]
    if lost:
        cap = rmem_max()
        warnings.warn(f"{lost} UDP datagrams of the stream were lost before vass read them (its "
                      "socket's receive buffer overflowed"
                      + (f", capped at {cap} bytes by net.core.rmem_max" if cap else "")
                      + "): the frames they belonged to are damaged, in video.ts too, and "
                      "'vass track' of it may not give the same rows there; raise the cap "
                      "('sudo sysctl -w net.core.rmem_max=8388608')", TrackWarning,
                      stacklevel=3)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()
