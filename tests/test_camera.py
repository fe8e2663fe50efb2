"""Camera frames rendered during the run: in the recording, on the timeline, decodable."""

from __future__ import annotations

import io

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from wmr_mj.errors import InputError
from wmr_mj.sim import simulate
from wmr_mj.viz import write_recording
from wmr_mj.viz.camera import CameraObserver, check_camera

W, H = 96, 64


def camera_column(path, entity: str, component: str) -> tuple[np.ndarray, list[bytes]]:
    times, blobs = [], []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if component not in rb.schema.names:
            continue
        times.append(rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9)
        blobs += [bytes(row[0]) for row in rb.column(component).to_pylist()]
    return np.concatenate(times), blobs


def decode_h264(samples: list[bytes]) -> list[np.ndarray]:
    import av

    ctx = av.CodecContext.create("h264", "r")
    frames = []
    for data in samples:  # each sample is one frame's access unit, as Rerun decodes it
        frames += [f.to_ndarray(format="rgb24") for f in ctx.decode(av.Packet(data))]
    frames += [f.to_ndarray(format="rgb24") for f in ctx.decode(None)]
    return frames


def not_blank(img: np.ndarray) -> bool:
    """More than a flat fill: many distinct colours and some contrast."""
    colours = np.unique(img.reshape(-1, img.shape[-1]), axis=0).shape[0]
    return colours > 20 and float(img.std()) > 5.0


@pytest.fixture(scope="module", params=["h264", "jpeg"])
def filmed(request, tmp_path_factory, short):
    if request.param == "h264":
        pytest.importorskip("av", reason="H.264 needs PyAV (the video extra)")
    scenario = short("icy_patch")
    cam = CameraObserver(scenario, "chase", width=W, height=H, video=request.param == "h264")
    run = simulate(scenario, "paper", observers=[cam])
    footage = cam.close()
    path = tmp_path_factory.mktemp("cam") / f"{request.param}.rrd"
    write_recording(path, [run], footage=[footage])
    return request.param, path, run, footage, cam


@pytest.mark.gui
@pytest.mark.xdist_group("camera")
def test_frames_are_on_the_timeline_at_the_frame_rate(filmed):
    codec, path, _run, footage, cam = filmed
    component = "VideoStream:sample" if codec == "h264" else "EncodedImage:blob"
    t, blobs = camera_column(path, "/paper/camera", component)
    assert cam.every == 50 and cam.fps == pytest.approx(10.0)
    expected = np.arange(6) * 0.1  # 0.5 s at 10 fps: before the first period and after each 0.1 s
    np.testing.assert_allclose(np.sort(t), expected, atol=1e-9)
    assert blobs == [footage.samples[i] for i in np.argsort(footage.times, kind="stable")]
    assert footage.codec == codec and footage.keyframes[0]


@pytest.mark.gui
@pytest.mark.xdist_group("camera")
def test_frames_decode_to_pictures_of_the_scene(filmed):
    codec, _path, _run, footage, _ = filmed
    if codec == "h264":
        frames = decode_h264(footage.samples)
    else:
        from PIL import Image  # rerun-sdk's own dependency

        frames = [np.asarray(Image.open(io.BytesIO(b)).convert("RGB")) for b in footage.samples]
    assert len(frames) == 6
    for f in frames:
        assert f.shape == (H, W, 3)
        assert not_blank(f)


@pytest.mark.gui
@pytest.mark.xdist_group("camera")
def test_the_blueprint_shows_the_camera_beside_the_map(filmed):
    _, path, _, _, _ = filmed
    from test_recording import blueprint_names

    names = blueprint_names(path)
    assert names["Camera chase (paper)"] == "/paper/camera"
    assert "Map (top-down)" in names


def test_camera_requests_are_checked_before_running(short):
    scenario = short("icy_patch")
    with pytest.raises(InputError, match="camera nope: unknown camera; expected one of chase"):
        check_camera("nope", scenario, W, H, 10.0)
    check_camera("track", scenario, W, H, 10.0)  # a camera of the MJCF model
    with pytest.raises(InputError, match="even sizes"):
        check_camera("top", scenario, 95, H, 10.0)
    with pytest.raises(InputError, match="positive"):
        check_camera("top", scenario, W, H, 0.0)
    ideal = short("paper_ideal", 0.2)
    with pytest.raises(
        InputError, match=r"camera: needs a MuJoCo plant; .* has plant\.kind 'ideal'"
    ):
        check_camera("chase", ideal, W, H, 10.0)


@pytest.mark.gui
def test_the_robot_moves_in_the_top_view(short):
    scenario = short("dry_circle", 1.0)
    cam = CameraObserver(scenario, "top", width=W, height=H, video=False, extent=(-3, 3, -1, 5))
    frames: list[np.ndarray] = []

    class Grab:
        every = 250

        def __call__(self, k, plant, trace):
            frames.append(cam.frame(plant.model, plant.data))
            return False

    simulate(scenario, "paper", observers=[Grab()])
    cam.close()
    assert len(frames) == 3
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).max() > 50
