"""``evlc-sim convert`` (RAW <-> HDF5), ``generate --raw`` and ``evlc-sim export`` (TUM for evo, active markers,
CVAT, Kalibr)."""

import json

import numpy as np
import pytest

from evlc_sim import EvlcError
from evlc_sim.cli import main
from evlc_sim.events import make_events
from evlc_sim.io import export as ex
from evlc_sim.io.convert import convert
from evlc_sim.io.cvat import read_cvat
from evlc_sim.io.events_h5 import EventsFile, EventsWriter
from evlc_sim.io.raw import RawFile
from evlc_sim.io.sequence import Sequence


def test_convert_both_ways_is_lossless(tmp_path):
    rng = np.random.default_rng(5)
    n = 80_000
    t = np.sort(rng.integers(0, 40_000_000, n))  # spans two EVT 3.0 wraps
    t[::997] -= 300  # and a few out-of-order stamps
    t = np.maximum(t, 0)
    ev = make_events(rng.integers(0, 1280, n), rng.integers(0, 720, n), t, rng.integers(0, 2, n))
    trig_t, trig_k = np.arange(0, 40_000_000, 4167), (np.arange(9600) % 2 == 0).astype(np.uint8)
    h5 = tmp_path / "a.hdf5"
    with EventsWriter(h5, 1280, 720, allow_unsorted=True) as w:
        w.append(ev)
        w.append_triggers(trig_t, trig_k)
        w.close()
    for evt in ("3.0", "2.0"):
        raw, back = tmp_path / f"b{evt}.raw", tmp_path / f"c{evt}.h5"
        assert main(["convert", str(h5), "--out", str(raw), "--evt", evt, "--quiet"]) == 0
        assert main(["convert", str(raw), "--out", str(back), "--quiet"]) == 0
        with RawFile(raw) as r:
            assert r.evt == evt and r.read(0, r.n_events).tobytes() == ev.tobytes()
        with EventsFile(back) as f:
            assert f.read(0, f.n_events).tobytes() == ev.tobytes()
            assert f.n_backwards == int(np.sum(t[1:] < np.maximum.accumulate(t)[:-1])) > 0
            bt, bk = f.triggers()
            assert np.array_equal(bt, trig_t) and np.array_equal(bk, trig_k)
    with pytest.raises(EvlcError, match="already exists"):
        convert(h5, tmp_path / "b3.0.raw")
    with pytest.raises(EvlcError, match="cannot convert"):
        convert(h5, tmp_path / "x.txt")
    assert main(["convert", str(tmp_path / "missing.raw"), "--out", str(tmp_path / "m.h5")]) == 1
    assert not (tmp_path / "m.h5").exists()


def test_generate_raw_matches_hdf5(static_sequence, tmp_path):
    out = tmp_path / "g"
    assert main(["generate", "--sensitivity", "low", "--duration", "0.1", "--raw", "--quiet", "--out", str(out)]) == 0
    with EventsFile(out / "prophesee0/events.hdf5") as f, RawFile(out / "prophesee0/events.raw") as r:
        assert f.n_events > 1000 and r.read(0, r.n_events).tobytes() == f.read(0, f.n_events).tobytes()
        assert np.array_equal(r.triggers()[0], f.triggers()[0])
        assert r.header["format"] == "EVT3;height=720;width=1280"


def test_export_tum_loads_in_evo_and_matches_localize(static_sequence, tmp_path, capsys):
    file_interface = pytest.importorskip("evo.tools.file_interface")
    from evo.core import metrics, sync

    res_path = tmp_path / "loc.json"
    assert main(["localize", str(static_sequence), "--out", str(res_path)]) == 0
    gt_tum, est_tum = tmp_path / "gt.tum", tmp_path / "est.tum"
    assert main(["export", str(static_sequence), "--tum", str(gt_tum), "--estimate", str(res_path),
                 "--estimate-tum", str(est_tum)]) == 0
    gt = file_interface.read_tum_trajectory_file(str(gt_tum))
    est = file_interface.read_tum_trajectory_file(str(est_tum))
    with Sequence.open(static_sequence) as seq:
        t_us = seq.gt_poses[0]
        T = seq.gt_camera_pose(t_us)
    assert np.allclose(gt.timestamps, t_us / 1e6) and np.allclose(gt.positions_xyz, T[:, :3, 3], atol=1e-8)
    dots = np.einsum("ij,ij->i", gt.orientations_quat_wxyz, _quat_wxyz(T))
    assert np.allclose(np.abs(dots), 1, atol=1e-8)
    # evo's APE (translation) against the GT equals the error localize reported, within the interpolation
    # difference of GT sampled at 100 Hz.
    gt_s, est_s = sync.associate_trajectories(gt, est, max_diff=0.006)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((gt_s, est_s))
    loc = json.loads(res_path.read_text())["summary"]
    assert abs(ape.get_statistic(metrics.StatisticsType.mean) - loc["position_error_mean_m"]) < 0.003


def _quat_wxyz(T):
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(T[:, :3, :3]).as_quat()
    return np.concatenate([q[:, 3:], q[:, :3]], axis=1)


def test_tum_round_trip_and_bad_tum(tmp_path):
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    T = np.tile(np.eye(4), (20, 1, 1))
    T[:, :3, :3] = Rotation.random(20, random_state=1).as_matrix()
    T[:, :3, 3] = rng.normal(size=(20, 3))
    t = np.arange(20, dtype=np.int64) * 8333
    p = tmp_path / "x.tum"
    p.write_text(ex.tum_lines(t, T))
    ts, T2 = ex.read_tum(p)
    assert np.allclose(ts, t / 1e6) and np.allclose(T2, T, atol=1e-8)
    p.write_text("0.0 1 2 3\n")
    with pytest.raises(EvlcError, match="8 numbers"):
        ex.read_tum(p)


def test_export_markers_cvat_kalibr(static_sequence, tmp_path, capsys):
    out = tmp_path / "exp"
    assert main(["export", str(static_sequence), "--out", str(out), "--marker-scale", "1000"]) == 0
    with Sequence.open(static_sequence) as seq:
        leds, ann, calib = seq.led_map, seq.annotations, seq.calibration
        n_on = len(seq.on_triggers_us)
    data = json.loads((out / "active_markers.json").read_text())
    assert list(data) == ["active marker"] and all(set(m["led"]) == {"id", "xyz"} for m in data["active marker"])
    back = ex.read_active_markers(out / "active_markers.json", scale=1000)
    assert set(back) == set(leds) and all(np.allclose(back[k], leds[k]) for k in leds)
    a = read_cvat(out / "annotation.xml")
    assert len(a) == len(ann) and set(a.frame.tolist()) <= set(range(n_on))
    text = (out / "annotation.xml").read_text()
    assert "<version>1.1</version>" in text and "<start_frame>0</start_frame>" in text
    k = ex.read_calibration_file(out / "camchain.yaml")
    for cam, ref in ((k.event, calib.event), (k.frame, calib.frame)):
        assert (cam.width, cam.height) == (ref.width, ref.height)
        assert np.allclose(cam.K, ref.K) and np.allclose(cam.dist, ref.dist)
        assert np.allclose(cam.body_from_cam, ref.body_from_cam)
    import yaml

    y = yaml.safe_load((out / "camchain.yaml").read_text())
    assert y["cam0"]["camera_model"] == "pinhole" and len(y["cam0"]["distortion_coeffs"]) == 4
    T10 = np.asarray(y["cam1"]["T_cn_cnm1"])
    assert np.allclose(T10, np.linalg.inv(calib.frame.body_from_cam) @ calib.event.body_from_cam)
    # A Kalibr file is accepted as the calibration of a sequence.
    with Sequence.open(static_sequence, calibration=out / "camchain.yaml") as seq:
        assert np.allclose(seq.calibration.event.K, calib.event.K)
    assert main(["export", str(static_sequence)]) == 1
    assert "nothing to export" in capsys.readouterr().err
