"""The real E-VLC layout and its quirks, built from a small synthetic sequence (the release may not be
redistributed): the loader opens or refuses each variant as documented and says what it decided."""

import json
import shutil
import warnings

import numpy as np
import pytest
from realdata import make_real

from evlc_sim import EvlcError
from evlc_sim.cli import main
from evlc_sim.io.cvat import read_cvat
from evlc_sim.io.sequence import Sequence


@pytest.fixture(scope="module")
def truth(static_sequence):
    with Sequence.open(static_sequence) as s:
        return {"events": s.events.read(0, s.events.n_events), "ann": s.annotations,
                "T": s.gt_camera_pose(s.gt_poses[0]), "t": s.gt_poses[0]}


def test_real_layout_float_times_offset_frames_inverted_poses(static_sequence, tmp_path, truth):
    dst = tmp_path / "250220_121732"
    make_real(static_sequence, dst)
    calib = static_sequence / "calibration.yaml"
    with Sequence.open(dst, calibration=calib) as s:
        assert not s.is_synthetic
        ev = s.events.read(0, s.events.n_events)
        assert ev.tobytes() == truth["events"].tobytes()
        # Poses: R/T keys, float seconds, body-from-world -> inverted back.
        assert np.allclose(s.gt_camera_pose(truth["t"]), truth["T"], atol=1e-6)
        # CVAT frames offset by 33441 are renumbered to trigger indices.
        a, b = s.annotations, truth["ann"]
        assert np.array_equal(a.frame, b.frame) and np.array_equal(a.led_id, b.led_id)
        notes = " | ".join(s.summary()["notes"])
    for needle in ("float64", "rounded to integers", "x is the column", "'R' (P,3,3)", "read as s",
                   "inverted", "start at 33441", "calibration from", "index built on first use"):
        assert needle in notes, needle
    # Second open reuses the stored index.
    with Sequence.open(dst, calibration=calib) as s:
        assert any("index read from" in n for n in s.notes)


def test_real_layout_swapped_xy_and_pose_matrices(static_sequence, tmp_path, truth):
    dst = tmp_path / "swapped"
    make_real(static_sequence, dst, swap_xy=True, t_dtype="int64", xy_dtype="uint16", p_dtype="int8",
              pose="matrices", frame_offset=0)
    with Sequence.open(dst, calibration=static_sequence / "calibration.yaml") as s:
        assert s.events.swap_xy
        assert s.events.read(0, s.events.n_events).tobytes() == truth["events"].tobytes()
        assert np.allclose(s.gt_camera_pose(truth["t"]), truth["T"], atol=1e-9)
        notes = " | ".join(s.summary()["notes"])
    assert "exchanged" in notes and "world-from-body" in notes and "times from 't' read as us" in notes


def test_real_layout_raw_only_with_backwards_stamps(static_sequence, tmp_path, truth):
    dst = tmp_path / "rawonly"
    ev = make_real(static_sequence, dst, raw=True, backwards=25, keep_calibration=True)
    with Sequence.open(dst) as s:
        assert s.events_path.suffix == ".raw"
        assert s.events.read(0, s.events.n_events).tobytes() == ev.tobytes()
        assert s.events.n_backwards == 25
        assert len(s.on_triggers_us) == 36 and len(s.frame_times_us) == 12
        notes = " | ".join(s.summary()["notes"])
    assert "events read from prophesee0/recording_2025-02-20.raw" in notes and "out-of-order" in notes
    assert "first of every three ON triggers" in notes


def test_out_of_range_events_are_skipped_with_a_warning_or_refused(static_sequence, tmp_path, truth):
    dst = tmp_path / "few_bad"
    make_real(static_sequence, dst, bad_xy=50, pose="matrices")
    with pytest.warns(UserWarning, match="50 events outside"):
        s = Sequence.open(dst, calibration=static_sequence / "calibration.yaml")
    with s:
        ev = s.events.read(0, s.events.n_events)
        assert ev.tobytes() == truth["events"][50:].tobytes()
    dst2 = tmp_path / "many_bad"
    make_real(static_sequence, dst2, bad_xy=len(truth["events"]) // 10, pose="matrices")
    with pytest.raises(EvlcError, match="lie outside the 1280x720 sensor"):
        Sequence.open(dst2)


def test_backwards_stamps_in_a_real_hdf5_warn_with_count(static_sequence, tmp_path):
    dst = tmp_path / "back"
    make_real(static_sequence, dst, backwards=40, pose="matrices")
    with pytest.warns(UserWarning, match="40 events have timestamps below"):
        with Sequence.open(dst) as s:
            w = [e for _, _, e in s.iter_events(10_000)]
            assert sum(len(e) for e in w) == s.events.n_events


def test_missing_parts_and_not_a_sequence(static_sequence, tmp_path):
    dst = tmp_path / "bare"
    make_real(static_sequence, dst, pose="none", drop_annotation=True)
    shutil.rmtree(dst / "references")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with Sequence.open(dst) as s:
            summ = s.summary()
    assert summ["gt_poses"] == 0 and summ["annotation_boxes"] == 0 and summ["leds"] == []
    notes = " | ".join(summ["notes"])
    assert "no annotation file" in notes and "no LED map" in notes and "default calibration" in notes
    dst3 = tmp_path / "badpose"
    make_real(static_sequence, dst3, pose="bad")
    with pytest.raises(EvlcError, match="no pose matrices found"):  # refused at the door
        Sequence.open(dst3)
    with Sequence.open(dst3, check=False) as s:  # or when first used
        with pytest.raises(EvlcError, match="no pose matrices found"):
            _ = s.gt_poses
    for bad in (tmp_path / "nothing", static_sequence / "references"):
        bad.mkdir(exist_ok=True)
        with pytest.raises(EvlcError, match="not a sequence folder"):
            Sequence.open(bad)


def test_info_cli_reports_decisions(static_sequence, tmp_path, capsys):
    dst = tmp_path / "250220_113604"
    make_real(static_sequence, dst)
    assert main(["info", str(dst), "--calibration", str(static_sequence / "calibration.yaml")]) == 0
    out = capsys.readouterr().out
    assert "real / external" in out and "note" in out and "inverted" in out and "33441" in out
    assert main(["info", str(dst), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["events"] > 0 and any("x/y" in n for n in s["notes"])
    assert main(["info", str(tmp_path / "missing")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("evlc-sim: error:") and "Traceback" not in err


def test_cvat_start_frame_is_used(tmp_path, static_sequence):
    dst = tmp_path / "startframe"
    make_real(static_sequence, dst, frame_offset=500, pose="matrices")
    text = (dst / "annotation.yaml").read_text().replace("<mode>", "<start_frame>500</start_frame><mode>")
    (dst / "annotation.yaml").write_text(text)
    assert read_cvat(dst / "annotation.yaml").start_frame == 500
    with Sequence.open(dst) as s:
        assert s.annotations.frame.min() == 0
        assert any("start_frame 500" in n for n in s.notes)


def test_video_frames_annotation_gaps_and_mm_poses(static_sequence, tmp_path, truth):
    import cv2

    dst = tmp_path / "gaps"
    make_real(static_sequence, dst, pose="mm", frame_offset=0)
    # A video with fewer frames (8) than the triggers imply (12).
    (dst / "basler0").mkdir()
    vw = cv2.VideoWriter(str(dst / "basler0" / "cam.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), 40, (64, 48), False)
    for k in range(8):
        vw.write(np.full((48, 64), 20 * k, np.uint8))
    vw.release()
    # Keep the boxes of the first 20 ON triggers only.
    import re

    text = (dst / "annotation.yaml").read_text()
    text = re.sub(r'\s*<box frame="(\d+)"[^>]*/>', lambda m: m.group(0) if int(m.group(1)) < 20 else "", text)
    (dst / "annotation.yaml").write_text(text)
    with Sequence.open(dst, calibration=static_sequence / "calibration.yaml") as s:
        assert s.video_frame_count == 8 and len(s.frame_times_us) == 8
        assert set(s.annotations.frame.tolist()) == set(range(20))
        assert np.allclose(s.gt_camera_pose(truth["t"]), truth["T"], atol=1e-6)
        notes = " | ".join(s.summary()["notes"])
    assert "video has 8 frames but the triggers give 12" in notes
    assert "boxes at 20 of 36 ON triggers" in notes and "millimetres" in notes
