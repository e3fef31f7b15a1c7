"""``vass demo`` with several controllers: each is tracked, aligned and drawn in a second
process (:mod:`vass.demo.analyst`) while the next is rendered, with the same results as in
turn."""

import io
import json

import pytest

from vass.demo.analyst import receive, send


def test_the_analysts_messages_round_trip_and_end_cleanly():
    stream = io.BytesIO()
    send(stream, ("job", 1, {"a": [1.5]}))
    send(stream, (False, ValueError("broken")))
    stream.seek(0)
    assert receive(stream) == ("job", 1, {"a": [1.5]})
    ok, error = receive(stream)
    assert not ok and isinstance(error, ValueError) and str(error) == "broken"
    with pytest.raises(EOFError):
        receive(stream)
    with pytest.raises(EOFError):  # cut inside a message: never half a result
        receive(io.BytesIO(stream.getvalue()[:12]))


@pytest.mark.slow
@pytest.mark.timeout(900)  # two 8 s controllers rendered at 2.7K, tracked and aligned
def test_two_controllers_tracked_beside_the_next_render(quick_demo, tmp_path):
    """tests/demo/conftest.py's quick demo ran HOST's analysis in the second process (forced on)
    while ST was rendered."""
    from calib.calibration import Calibration
    from vass.demo.config import DemoConfig
    from vass.formats.track_csv import write_track_csv
    from vass.tracking.track_video import track

    folder, lines = quick_demo.folder, quick_demo.lines
    data = json.loads((folder / "demo.json").read_text())
    assert [c["controller"] for c in data["controllers"]] == ["host", "st"]
    assert [c["failed"] for c in data["controllers"]] == [None, None]
    for result in data["controllers"]:
        assert {"simulate", "render", "track", "align"} <= set(result["seconds"])
        assert result["camera_vs_truth"] and result["alignment"]
        assert (folder / result["controller"] / "action_shot.png").is_file()
        assert any(line.startswith(f"[{result['controller']}] track:") for line in lines)
    assert (folder / "report.md").is_file()
    # the second process tracked exactly what this one does
    table = track(folder / "host" / "footage" / "video.mp4",
                  Calibration.load(folder / "calib" / "calib.json"),
                  marker_height=DemoConfig().led_height).table
    write_track_csv(table, tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == (folder / "host" / "track.csv").read_bytes()
