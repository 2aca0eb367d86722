"""The frame video (``basler0/frames.mp4``): MPEG-4 part 2 by OpenCV, or H.264 through PyAV, whose quality 100 is
lossless for the camera's grey frames."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from evlc_sim import EvlcError, SequenceGenerator, resolve_config, write_sequence
from evlc_sim.io import layout
from evlc_sim.scene.frame_camera import FrameVideoWriter, read_frames


def _cfg(*extra: str):
    return resolve_config("rotation", "medium", 1200.0, 0.1, 0, None, list(extra))


@pytest.fixture(scope="module")
def camera_frames() -> np.ndarray:
    """(F, H, W) uint8 frames the frame camera makes over 0.1 s of the rotation (dim, blurred, noisy)."""
    frames = {}
    with SequenceGenerator(_cfg()) as gen:
        while not gen.done:
            for i, _, img in gen.step().frames:
                frames[i] = img.copy()
    return np.stack([frames[i] for i in sorted(frames)])


def _through(frames: np.ndarray, path, codec: str, quality: int = 100) -> np.ndarray:
    w = FrameVideoWriter(path, frames.shape[2], frames.shape[1], 40.0, quality, codec)
    for f in frames:
        w.write(f)
    w.close()
    assert w.n == len(frames)
    return read_frames(path)


def test_h264_at_quality_100_is_lossless_and_mp4v_is_not(camera_frames, tmp_path):
    """Read back with OpenCV (as the pipeline reads the video): H.264 at quality 100 gives the frames bit for
    bit; lower qualities make smaller, close files; MPEG-4 part 2 changes the dim frames by about 1 DN."""
    assert len(camera_frames) >= 3
    exact = _through(camera_frames, tmp_path / "q100.mp4", "h264")
    assert exact.shape == camera_frames.shape and np.array_equal(exact, camera_frames)
    lossy = _through(camera_frames, tmp_path / "q60.mp4", "h264", 60)
    err = np.abs(lossy.astype(np.int16) - camera_frames).mean()
    assert 0 < err < 3
    assert (tmp_path / "q60.mp4").stat().st_size < (tmp_path / "q100.mp4").stat().st_size / 4
    mp4v = _through(camera_frames, tmp_path / "mp4v.mp4", "mp4v")
    assert mp4v.shape == camera_frames.shape
    assert np.abs(mp4v.astype(np.int16) - camera_frames).mean() > 0.3


def test_a_sequence_written_with_h264_holds_the_camera_frames(camera_frames, tmp_path):
    """write_sequence with ``frame_camera.video_codec: h264``: the video holds exactly the frames the camera
    made (the same config and seed give the same frames)."""
    out = tmp_path / "seq"
    write_sequence(_cfg("frame_camera.video_codec=h264"), out)
    assert np.array_equal(read_frames(out / layout.FRAMES_MP4), camera_frames)


def test_bad_codec_settings_are_user_errors(tmp_path, monkeypatch):
    with pytest.raises(EvlcError, match="video_codec"):
        _cfg("frame_camera.video_codec=h265")
    with pytest.raises(EvlcError, match="video_quality"):
        _cfg("frame_camera.video_quality=120")
    monkeypatch.setitem(sys.modules, "av", None)  # PyAV not installed
    with pytest.raises(EvlcError, match="pip install av"):
        FrameVideoWriter(tmp_path / "x.mp4", 64, 48, 40.0, 100, "h264")
