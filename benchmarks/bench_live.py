"""``vass live`` on a 2.7K 29.97 fps H.264 stream (issue 21): latency, frames dropped, and the
live track against ``vass track`` of the recorded video.

A HOST run is rendered at full 2.7K (2704x1520, the renderer's GoPro-like H.264; ``--bitrate``
sets the stream's rate), streamed as MPEG-TS over UDP on 127.0.0.1 at its own rate by the
synthetic live camera (:mod:`vass.live.camera_sim`), and tracked by ``vass live`` run as a user
runs it (a subprocess, publishing over Zenoh and Foxglove, recording the session).  Printed:

- arrival-to-publication latency (``latency.csv``: ``published - arrival``) median and 99th
  percentile over the whole session and after the start-up catch-up (the frames that queued
  while the command started; ``track.json``'s ``caught_up_at_frame``), against the targets
  median <= 15 ms, p99 <= 33 ms;
- frames in, tracked, skipped and dropped (target: none dropped or skipped);
- where it goes (``latency.csv``'s ``decoding`` and ``decoded``): queued, decoding, tracking,
  publishing;
- the live track against ``vass track`` on the session's ``video.ts``: largest pixel difference
  (target 1e-6 px), flags equal, and the spread of ``t_live - t_offline`` (one constant: the
  host clock's offset);
- the decoder's floor: the streamed file decoded alone before the session and ``video.ts``
  after it, packet by packet, threaded as ``vass live`` threads it (what the decoding stage
  cannot go below on this machine; the faster of the two), and the latency minus it;
- the machine's load average before and after (2 cores shared: a loaded machine decodes
  slower, and every figure above follows).

Run::

    .venv/bin/python benchmarks/bench_live.py                 # renders 15 s, ~2 minutes
    .venv/bin/python benchmarks/bench_live.py --quick         # 8 s
    .venv/bin/python benchmarks/bench_live.py --seconds 30 --bitrate 16
    .venv/bin/python benchmarks/bench_live.py VIDEO --calib camera.json
    .venv/bin/python benchmarks/bench_live.py --quick --speed 0.25   # equality, loaded machine
    .venv/bin/python benchmarks/bench_live.py --camera CAMERA --quick   # at CAMERA's size
    .venv/bin/python benchmarks/bench_live.py --scale 2 --quick      # 1352x760

(1080p: ``--camera gopro-hero5black-linear-1920x1080@29970-no-eis``, the HERO5's 1080p Linear
mode from the lens database.)
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

ROBOT_START_S = 4.0  # the robot is moving from the first frame on


def _free_port(kind: int) -> int:
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _vass(*words: str, **kwargs) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "vass.cli.main", *words], env=env,
                          check=False, capture_output=True, text=True, **kwargs)


def render(folder: Path, seconds: float, bitrate: float | None, camera: str | None = None,
           scale: int = 1) -> tuple[Path, Path]:
    """A HOST run's first ``seconds`` from robot time 4 s, at 2.7K (or as ``vass render
    --camera CAMERA --scale SCALE`` films it, at the renderer's bitrate for that size)."""
    import sim

    run = sim.simulate("host", duration=ROBOT_START_S + seconds + 1.0, seed=0)
    sim.write_run(run, folder / "run")
    video = folder / "footage" / "video.mp4"
    words = ["render", str(folder / "run"), "-o", str(video), "--duration", str(seconds),
             "--clock-offset", str(-ROBOT_START_S), "--quiet"]
    if bitrate is not None:
        words += ["--bitrate", str(bitrate)]
    if camera is not None:
        words += ["--camera", camera]
    if scale != 1:
        words += ["--scale", str(scale)]
    started = time.perf_counter()
    done = _vass(*words)
    if done.returncode:
        raise SystemExit(done.stderr)
    print(f"rendered {video} in {time.perf_counter() - started:.0f} s", flush=True)
    return video, video.parent / "camera.json"


def live_session(video: Path, calib: Path, session: Path, duration: float,
                 decoder_threads: int, speed: float = 1.0) -> dict:
    """``vass live`` on the streamed video; returns its exit status, output and wall time."""
    from vass.live.camera_sim import StreamedFile, udp_port_bound

    udp = _free_port(socket.SOCK_DGRAM)
    words = [f"udp://127.0.0.1:{udp}", "--calib", str(calib), "--marker-height", "0.3",
             "-o", str(session), "--duration", f"{duration:.2f}", "--latency", "0",
             "--zenoh", f"tcp/127.0.0.1:{_free_port(socket.SOCK_STREAM)}",
             "--foxglove", str(_free_port(socket.SOCK_STREAM)),
             "--decoder-threads", str(decoder_threads)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    started = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "vass.cli.main", "live", *words],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    while not udp_port_bound(udp):
        if process.poll() is not None:
            raise SystemExit(process.communicate())
        time.sleep(0.01)
    camera = StreamedFile(video, udp, speed=speed).start()
    out, err = process.communicate(timeout=duration + 120)
    camera.stop()
    return {"status": process.returncode, "stdout": out, "stderr": err,
            "seconds": time.perf_counter() - started, "sent": camera.sent,
            "gap": camera.longest_gap_s}


def decode_floor(video: Path, decoder_threads: int) -> np.ndarray:
    """Wall time of each decoder call (ms) on ``video``, decoded packet by packet in this
    process alone, threaded as ``vass live`` threads it: the decoding stage's floor on this
    machine, which no change to the rest of the pipeline can go below."""
    import av

    from vass.live.receiver import configure_decoder

    times = []
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        configure_decoder(stream.codec_context, decoder_threads)
        for packet in container.demux(stream):
            if packet.size == 0:
                continue
            started = time.perf_counter()
            frames = stream.codec_context.decode(packet)
            times.append((time.perf_counter() - started) * 1e3)
            del frames
    return np.array(times)


def _stats(values_ms: np.ndarray) -> str:
    if not len(values_ms):
        return "-"
    return (f"median {np.median(values_ms):6.1f} ms, p99 {np.percentile(values_ms, 99):6.1f} "
            f"ms, max {values_ms.max():6.1f} ms ({len(values_ms)} frames)")


def report(session: Path, calib: Path, run: dict) -> None:
    if not (session / "track.json").exists():
        raise SystemExit(f"vass live exit status {run['status']}, no session:\n"
                         f"{run['stderr']}")
    info = json.loads((session / "track.json").read_text())
    live = info["live"]
    latency = pd.read_csv(session / "latency.csv")
    done = latency["published"].notna()
    ms = ((latency["published"] - latency["arrival"]) * 1e3)[done].to_numpy()
    caught = live["caught_up_at_frame"]
    steady = ((latency["published"] - latency["arrival"]) * 1e3)[
        done & (latency["frame"] >= (caught if caught is not None else len(latency)))
    ].to_numpy()
    track = pd.read_csv(session / "track.csv")
    offline_csv = session.parent / "offline.csv"
    started = time.perf_counter()
    done_offline = _vass("track", str(session / "video.ts"), "--calib", str(calib),
                         "--marker-height", "0.3", "-o", str(offline_csv), "--quiet")
    offline_s = time.perf_counter() - started
    print()
    print(f"vass live exit status {run['status']}, {run['seconds']:.1f} s wall; ended: "
          f"{live['end']}; status {info['status']}")
    print(f"stream: {info['width']}x{info['height']} {info['codec']} {info['fps']:.3f} fps, "
          f"{run['sent']} packets sent (the camera's longest gap between two: "
          f"{run['gap'] * 1e3:.0f} ms)")
    print(f"decoder threads: {live['decoder_threads']}")
    print(f"frames: in {live['frames_in']}, tracked {live['frames_tracked']}, skipped "
          f"{live['frames_skipped']}, dropped {live['frames_dropped']}; UDP datagrams lost "
          f"{live.get('udp_datagrams_lost')}")
    print(f"arrival -> publication, whole session:   {_stats(ms)}")
    print(f"arrival -> publication, after catch-up:  {_stats(steady)} "
          f"(caught up at frame {caught})")
    print("targets: median <= 15 ms, p99 <= 33 ms, no frame dropped")
    if "decoding" in latency.columns:  # where it goes, after catch-up
        after = latency[done & (latency["frame"] >= (caught if caught is not None
                                                     else len(latency)))]
        for name, start, end in (("queued", "arrival", "decoding"),
                                 ("decoding", "decoding", "decoded"),
                                 ("tracking", "decoded", "processed"),
                                 ("publishing", "processed", "published")):
            print(f"  {name:11s} {_stats(((after[end] - after[start]) * 1e3).to_numpy())}")
        if len(steady):
            rest = ((after["published"] - after["arrival"])
                    - (after["decoded"] - after["decoding"])) * 1e3
            print(f"  all but decoding {_stats(rest.to_numpy())}")
    after = decode_floor(session / "video.ts", live["decoder_threads"])
    before = run["floor_before"]
    print(f"decoder floor, decoder threads {live['decoder_threads']} as vass live, decoded "
          f"alone: before the session (the streamed file) {_stats(before)}; after it "
          f"(video.ts) {_stats(after)}")
    # the other jobs of a shared machine slow one of the two: the faster is the floor
    floor = min((before, after), key=lambda x: np.median(x) if len(x) else np.inf)
    if len(steady) and len(floor):
        print(f"latency minus the decoder floor: median "
              f"{np.median(steady) - np.median(floor):.1f} ms against a target of "
              f"{15.0 - np.median(floor):.1f} ms left by the decoder, p99 "
              f"{np.percentile(steady, 99) - np.percentile(floor, 99):.1f} ms against "
              f"{33.0 - np.percentile(floor, 99):.1f} ms")
        emit("live_decode_floor_median_ms", float(np.median(floor)), "ms",
             what=f"{info['width']}x{info['height']} {info['codec']}: the decoder alone, "
                  "median per packet (threaded as vass live)")
    if len(steady):
        emit("live_latency_median_ms", float(np.median(steady)), "ms", baseline=15.0,
             what="vass live, arrival to publication after catch-up, median, against the "
                  "15 ms target")
        emit("live_latency_p99_ms", float(np.percentile(steady, 99)), "ms", baseline=33.0,
             what=f"the same, 99th percentile, against 33 ms ({live['frames_dropped']} frames "
                  "dropped)")
    if done_offline.returncode:
        print(f"offline vass track failed: {done_offline.stderr.strip()}")
        return
    offline = pd.read_csv(offline_csv)
    rows = min(len(track), len(offline))  # the recording has the packets queued at the end
    track, offline = track.iloc[:rows], offline.iloc[:rows]
    both = track["flag"].eq("ok") & offline["flag"].eq("ok")
    du = np.abs(track.loc[both, "u"] - offline.loc[both, "u"]).max()
    dv = np.abs(track.loc[both, "v"] - offline.loc[both, "v"]).max()
    shift = (track.loc[both, "t"] - offline.loc[both, "t"]).to_numpy()
    same_flags = bool((track["flag"].to_numpy() == offline["flag"].to_numpy()).all())
    print(f"live vs offline vass track of video.ts ({offline_s:.0f} s): {rows} rows, "
          f"flags equal: {same_flags} (live rows skipped or dropped are missing), on the rows "
          f"ok in both: max |du| {du:.2e} px, max |dv| {dv:.2e} px, "
          f"t_live - t_offline spread {np.ptp(shift) * 1e6:.2f} us")
    if not run["status"] == 0:
        print(run["stderr"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("video", nargs="?", help="a 2.7K video (default: render one)")
    parser.add_argument("--calib", help="its calibration (with VIDEO)")
    parser.add_argument("--seconds", type=float, default=15.0, help="seconds to render/stream")
    parser.add_argument("--bitrate", type=float, default=None,
                        help="render at this H.264 bitrate (Mbit/s; default the renderer's 60)")
    parser.add_argument("--camera", metavar="NAME",
                        help="render with this camera of vass render --camera (e.g. "
                             "gopro-hero5black-linear-1920x1080@29970-no-eis for 1080p)")
    parser.add_argument("--scale", type=int, default=1, metavar="N",
                        help="render at 1/N resolution (vass render --scale; bitrate 60/N^2)")
    parser.add_argument("--decoder-threads", type=int, default=1, metavar="N",
                        help="vass live's --decoder-threads (default 1)")
    parser.add_argument("--speed", type=float, default=1.0,
                        help="stream at this fraction of the frame rate (0.25: a loaded "
                             "machine keeps up, for the equality with vass track)")
    parser.add_argument("--keep", metavar="DIR", help="work in DIR and keep it")
    parser.add_argument("--quick", action="store_true", help="render and stream 8 s")
    args = parser.parse_args()
    if args.quick and not args.video:
        args.seconds = min(args.seconds, 8.0)
    folder = Path(args.keep or tempfile.mkdtemp(prefix="bench_live_"))
    folder.mkdir(parents=True, exist_ok=True)
    print(f"load average before: {os.getloadavg()[0]:.1f} (2 cores)", flush=True)
    if args.video:
        video, calib = Path(args.video), Path(args.calib)
    else:
        video, calib = render(folder, args.seconds, args.bitrate, args.camera, args.scale)
    session = folder / "session"
    floor_before = decode_floor(video, args.decoder_threads)
    run = live_session(video, calib, session, (args.seconds - 0.5) / args.speed,
                       args.decoder_threads, args.speed)
    run["floor_before"] = floor_before
    report(session, calib, run)
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
