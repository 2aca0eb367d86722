"""The frame camera: photon transfer, auto exposure, and ArUco detection against lux, distance and motion."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from evlc_sim.calibration import default_calibration
from evlc_sim.geometry import look_at
from evlc_sim.scene.frame_camera import FrameCamera, FrameCameraConfig, expose
from evlc_sim.scene.mujoco import MujocoScene
from evlc_sim.scene.trajectory import twist_in_camera


def test_photon_transfer_mean_and_variance():
    """Flat field: mean DN linear in lux x exposure; variance = shot (mean e-) + read noise, in DN^2."""
    cfg = FrameCameraConfig(black_level_dn=0.0)
    rng = np.random.default_rng(0)
    k = 255.0 / cfg.full_well_e
    for lux in (2000.0, 8000.0):
        img = expose([np.full((256, 256), lux, np.float32)], cfg, rng).astype(float)
        e = lux * cfg.exposure_us * 1e-6 * cfg.electrons_per_lux_s
        assert img.mean() == pytest.approx(e * k, rel=0.02)
        # Quantisation adds 1/12 DN^2.
        assert img.var() == pytest.approx((e + cfg.read_noise_e ** 2) * k * k + 1 / 12, rel=0.1)
    sat = expose([np.full((8, 8), 1e7, np.float32)], cfg, rng)
    assert np.all(sat == 255)


@pytest.mark.parametrize("mean_e", [0.7, 4.0, 15.0, 60.0])
def test_shot_noise_is_poisson_in_the_dark_and_its_gaussian_limit_above(mean_e):
    """One DN per electron, no read noise, no black level: the counts are the shot noise itself."""
    cfg = FrameCameraConfig(black_level_dn=0.0, read_noise_e=0.0, gain=FrameCameraConfig().full_well_e / 255.0)
    assert cfg.dn_per_e == pytest.approx(1.0)
    lux = mean_e / (cfg.exposure_us * 1e-6 * cfg.electrons_per_lux_s)
    img = expose([np.full((256, 256), lux, np.float32)], cfg, np.random.default_rng(5)).astype(float)
    assert img.mean() == pytest.approx(mean_e, rel=0.02)
    # Poisson below the limit; above it the Gaussian limit (plus the 1/12 DN^2 of rounding).
    extra = 0.0 if mean_e < 20 else 1 / 12
    assert img.var() == pytest.approx(mean_e + extra, rel=0.05)
    if mean_e < 20:
        assert np.mean(img == 0) == pytest.approx(np.exp(-mean_e), abs=0.01)
        assert np.all(img == np.round(img))
    # Other frames draw other noise; the same key draws the same.
    again = expose([np.full((256, 256), lux, np.float32)], cfg, np.random.default_rng(5)).astype(float)
    other = expose([np.full((256, 256), lux, np.float32)], cfg, np.random.default_rng(6)).astype(float)
    assert np.array_equal(img, again) and not np.array_equal(img, other)


def test_electrons_per_lux_second_follow_the_optics_and_the_sensor():
    """Image-plane illuminance E T / (4 N^2), 4.09e3 photons/s/um^2 per lux at 555 nm, pixel area, QE."""
    cfg = FrameCameraConfig()
    photons = 1 / 683 / (6.62607015e-34 * 299792458 / 555e-9) / 1e12
    assert photons == pytest.approx(4091, rel=1e-3)
    want = photons * cfg.pixel_pitch_um ** 2 * cfg.quantum_efficiency * cfg.lens_transmission / (4 * cfg.f_number ** 2)
    assert cfg.electrons_per_lux_s == pytest.approx(want, rel=1e-9)
    # One stop more aperture, twice the electrons.
    wide = FrameCameraConfig(f_number=cfg.f_number / np.sqrt(2))
    assert wide.electrons_per_lux_s == pytest.approx(2 * cfg.electrons_per_lux_s, rel=1e-9)


def test_auto_exposure_meets_its_target_outdoors_and_stops_at_its_limit_indoors():
    cfg = FrameCameraConfig()
    rng = np.random.default_rng(3)
    grey = 0.5  # a mid-grey scene
    t_out = cfg.exposure_for(grey * 30000.0)
    assert cfg.exposure_min_us < t_out < cfg.exposure_us
    img = expose([np.full((128, 128), grey * 30000.0, np.float32)], cfg, rng, t_out)
    assert img.mean() == pytest.approx(cfg.auto_target_dn, abs=1.0)
    assert cfg.exposure_for(grey * 1200.0) == cfg.exposure_us  # indoors the limit holds it
    assert cfg.exposure_for(grey * 1200.0) == cfg.exposure_for(grey * 600.0)
    assert cfg.exposure_for(1e9) == cfg.exposure_min_us
    fixed = FrameCameraConfig(auto_exposure=False, exposure_us=3000.0)
    assert fixed.exposure_for(grey * 30000.0) == 3000.0
    with pytest.raises(ValueError, match="exposure_min_us"):
        FrameCameraConfig(exposure_min_us=cfg.exposure_us + 1000.0)


def _aruco_count(img: np.ndarray) -> int:
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250))
    _, ids, _ = det.detectMarkers(img)
    return 0 if ids is None else len(ids)


@pytest.fixture(scope="module")
def wall():
    s = MujocoScene("wall_markers", 16)
    return s, s.renderer(default_calibration().frame, "frame_cam")


def _camera(wall, lux, moving, distance_m=3.0):
    s, r = wall
    c = s.site_pose("aruco_center")[:3, 3]
    T0 = look_at(c + np.array([-1.0, 0.2 / 3, 0.1 / 3]) * distance_m, c)
    w = np.array([0.0, 0.0, 0.8]) if moving else np.zeros(3)   # a hand-held turn, rad/s
    v = np.array([0.3, 1.2, 0.0]) if moving else np.zeros(3)   # walking, m/s
    twist = lambda t: twist_in_camera(T0, np.concatenate([w, v]))  # noqa: E731
    return FrameCamera(r, lux, lambda t: T0, twist, FrameCameraConfig(), np.random.SeedSequence(1), not moving)


def test_aruco_is_detected_in_bright_still_frames(wall):
    cam = _camera(wall, 1200.0, moving=False)
    counts = [_aruco_count(cam.frame(k, 1000.0 + k * 25000)) for k in range(3)]
    assert min(counts) >= 30


def test_aruco_against_lux_and_distance_follows_the_paper(wall):
    """Paper, Fig. effectiveDistance: no board at 600 lx; at 1200 lx near but not as far as at 30 klx.

    One camera setting at every lux (auto exposure, 24 ms upper limit at f/16): 600 and 1200 lx share the
    limit, so 600 lx frames have half the black-white step, under what ArUco's default thresholds need. At
    8 m the board's 2-px cells pass f/16's diffraction PSF (sigma 0.77 px) at about half their contrast:
    30 klx keeps a few markers (a pose needs one), 1200 lx none.
    """
    def count(lux, d):
        return _aruco_count(_camera(wall, lux, moving=False, distance_m=d).frame(0, 1000.0))

    near = {lux: count(lux, 3.0) for lux in (600.0, 1200.0, 30000.0)}
    assert near[600.0] == 0
    assert near[1200.0] >= 30 and near[30000.0] >= 30
    far = {lux: count(lux, 8.0) for lux in (1200.0, 30000.0)}
    assert far[1200.0] == 0 and far[30000.0] >= 4


def test_aruco_pose_from_a_dim_still_frame_is_accurate(wall):
    """The shipped 1200 lx indoor frame (white paper about 20-30 DN, shot and read noise, f/16) at 3 m: the
    board's corners reproject to well under a pixel and the camera is placed to within a centimetre. With
    OpenCV's default refinement window (0.3 of a marker module) the same frame left about 2 px RMS and
    1.5-2 cm (docs/results.md, "ArUco corners")."""
    from evlc_sim.geometry import invert
    from evlc_sim.pipeline.aruco import ArucoBoardLocalizer

    s, r = wall
    cam = _camera(wall, 1200.0, moving=False)
    T_world_grid = np.asarray(s.boards()["aruco_board"]["T_world_gridboard"])
    c = s.site_pose("aruco_center")[:3, 3]
    T0 = look_at(c + np.array([-1.0, 0.2 / 3, 0.1 / 3]) * 3.0, c)
    errs = []
    for k in range(3):
        res = ArucoBoardLocalizer(default_calibration().frame).estimate(cam.frame(k, 1000.0 + k * 25000))
        assert res.ok and res.n_markers >= 30
        assert res.reproj_error_px < 1.0
        errs.append(np.abs((T_world_grid @ invert(res.T_cam_board))[:3, 3] - T0[:3, 3]).sum())
    assert np.mean(errs) < 0.01


def test_aruco_fails_in_dim_moving_frames(wall):
    cam = _camera(wall, 10.0, moving=True)
    frame = cam.frame(0, 1000.0)
    assert frame.mean() < 10  # 10 lux at 5 ms: a few DN
    assert _aruco_count(frame) == 0
    # Bright but moving: blurred, far fewer markers than still.
    assert _aruco_count(_camera(wall, 1200.0, moving=True).frame(0, 1000.0)) < 15


def test_frame_worker_makes_the_frames_of_the_camera_in_the_callers_thread():
    """Frames made ahead in the worker thread are the bytes the same camera makes in the caller's thread."""
    from evlc_sim import SequenceGenerator, resolve_config

    with SequenceGenerator(resolve_config("dynamic", "medium", 600.0, 0.08, 3)) as g:
        assert g.frame_cam is not None
        times = g.frame_times_us
        ahead = [g.frame_cam.frame(k) for k in range(len(times))]
        fr = g.scene.renderer(g.calibration.frame, "frame_cam")
        here = FrameCamera(fr, g.cfg.lux, g.rig.frame_camera_pose, g.rig.frame_twist, g.cfg.frame_camera,
                           np.random.SeedSequence(g.cfg.seed).spawn(7)[6], False)
        for k, t in enumerate(times):
            assert np.array_equal(ahead[k], here.frame(k, float(t)))
        fr.close()
        with pytest.raises(ValueError, match="already taken"):
            g.frame_cam.frame(0)


def test_expose_kernel_matches_the_pixel_by_pixel_reference_in_the_dark_the_bright_and_saturated():
    """The kernel's two passes (branch-free Gaussian limit, then the Poisson pixels again) give, pixel for
    pixel, the bytes of the one-pixel-at-a-time rule, across the Poisson switch and past the full well."""
    from reference import expose_reference

    from evlc_sim.kernels.frame import expose_kernel

    cfg = FrameCameraConfig()
    rng = np.random.default_rng(3)
    scale = 24000 * 1e-6 * cfg.electrons_per_lux_s
    # mean charges from 0 to 3x the full well, dense around the Poisson switch (20 e-)
    m = np.concatenate([rng.uniform(0, 40, 1500), rng.uniform(0, 3 * cfg.full_well_e, 500), [0.0, 20.0]])
    e = (m / scale).astype(np.float32)
    key = np.uint64(0x1234_5678_9ABC_DEF1)
    args = (scale, float(cfg.full_well_e), float(cfg.read_noise_e), float(cfg.black_level_dn), cfg.dn_per_e, 20.0)
    out = np.empty(len(e), np.uint8)
    expose_kernel(e, key, np.uint64(0), *args, out)
    want = expose_reference(e, key, *args)
    assert np.array_equal(out, want)
    assert (out == 255).any() and (out < 10).any()
    # an all-bright frame takes the first pass only
    bright = np.full(300, 200.0 / scale, np.float32)
    expose_kernel(bright, key, np.uint64(0), *args, out[:300])
    assert np.array_equal(out[:300], expose_reference(bright, key, *args))


def test_the_auto_exposure_of_every_frame_is_written_with_the_sequence(tmp_path):
    """gt/scene.json lists the exposure the auto exposure chose for each frame of basler0/timestamps.txt:
    the limit indoors (1200 lux), the target's shorter exposure outdoors (30 klux), the same for every frame of a
    still camera."""
    import json

    from evlc_sim import resolve_config, write_sequence

    got = {}
    for lux in (1200.0, 30000.0):
        cfg = resolve_config("static", "medium", lux, 0.06, 0)
        out = tmp_path / f"s{lux:g}"
        write_sequence(cfg, out)
        fc = json.loads((out / "gt" / "scene.json").read_text())["frame_camera"]
        n = len((out / "basler0" / "timestamps.txt").read_text().split())
        assert n >= 2 and len(fc["exposure_us"]) == n
        assert fc["exposure_limit_us"] == cfg.frame_camera.exposure_us and fc["f_number"] == cfg.frame_camera.f_number
        got[lux] = fc["exposure_us"]
    assert got[1200.0] == [FrameCameraConfig().exposure_us] * len(got[1200.0])
    assert len(set(got[30000.0])) == 1 and got[30000.0][0] < 0.5 * got[1200.0][0]
