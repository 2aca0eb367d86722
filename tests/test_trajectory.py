"""Hand-held trajectories: analytic twists, C2 smoothness, seeding, walking speed, aiming, room limits."""

from __future__ import annotations

import numpy as np
import pytest

from evlc_sim.calibration import default_calibration
from evlc_sim.config import from_dict
from evlc_sim.errors import EvlcError
from evlc_sim.scene.trajectory import (
    HandConfig,
    ScanConfig,
    StaticTrajectory,
    TrajectoryConfig,
    camera_pose,
    camera_twist,
    make_trajectory,
    sample_poses,
    scan_signal,
)

BODY_FROM_CAM = default_calibration().event.body_from_cam
HAND_KINDS = ["translation-z", "translation-xyz", "rotation", "dynamic"]
ROOM = (-7.5, 0.0, 7.5, 10.0)
OBSTACLES = ((-4.0, 3.0, -2.5, 4.0), (1.0, 5.0, 2.5, 6.5), (4.0, 2.0, 5.0, 3.0), (-1.0, 7.5, 0.5, 8.5))
TARGETS = ((-3.25, 3.5, 1.0), (1.75, 5.75, 0.9), (4.5, 2.5, 1.1), (-0.25, 8.0, 0.8))


def _cfg(kind: str, **kw) -> TrajectoryConfig:
    if kind == "dynamic":
        kw.setdefault("obstacles_m", OBSTACLES)
        kw.setdefault("look_targets_m", TARGETS)
    if kind == "rotation":
        kw.setdefault("target_m", (0.0, 3.0, 0.0))
        kw.setdefault("distance_m", 2.5)
        kw.setdefault("elevation_deg", 55.0)
    return TrajectoryConfig(kind=kind, **kw)


def _make(kind: str, duration_s: float = 6.0, seed: int = 0, **kw):
    return make_trajectory(_cfg(kind, **kw), duration_s, np.random.default_rng(seed), BODY_FROM_CAM)


def _vee(W: np.ndarray) -> np.ndarray:
    return np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0], W[:, 1, 0] - W[:, 0, 1]], axis=1) / 2


@pytest.mark.parametrize("kind", HAND_KINDS)
def test_twist_matches_finite_differences(kind):
    traj = _make(kind)
    t_us = np.linspace(0.0, 6e6, 401)
    h_us = 50.0
    Tp, Tm, T = traj.pose(t_us + h_us), traj.pose(t_us - h_us), traj.pose(t_us)
    dR = (Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h_us * 1e-6)
    w_fd = _vee(dR @ np.swapaxes(T[:, :3, :3], 1, 2))
    v_fd = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h_us * 1e-6)
    tw = traj.twist(t_us)
    assert tw.shape == (len(t_us), 6) and tw.dtype == np.float64
    np.testing.assert_allclose(tw[:, :3], w_fd, atol=2e-5)
    np.testing.assert_allclose(tw[:, 3:], v_fd, atol=2e-6)
    # The rotation is not trivial, so the comparison means something.
    assert np.abs(tw[:, :3]).max() > 0.01
    # The event-camera twist helper matches the camera-centre finite differences too.
    Cp, Cm = camera_pose(traj, t_us + h_us, BODY_FROM_CAM), camera_pose(traj, t_us - h_us, BODY_FROM_CAM)
    np.testing.assert_allclose(camera_twist(traj, t_us, BODY_FROM_CAM)[:, 3:],
                               (Cp[:, :3, 3] - Cm[:, :3, 3]) / (2 * h_us * 1e-6), atol=2e-6)


def _accel_step(f, t0_s: float, t1_s: float, h_s: float) -> float:
    """Largest change between consecutive finite-difference accelerations of ``f`` sampled every ``h_s``."""
    t = np.arange(t0_s, t1_s, h_s)
    x = f(t).reshape(len(t), -1)
    a = (x[2:] - 2 * x[1:-1] + x[:-2]) / h_s**2
    return float(np.abs(np.diff(a, axis=0)).max())


def _smoothness_ratio(f, t0_s: float, t1_s: float, h_s: float = 2e-3) -> float:
    """~0.5 when the acceleration is continuous (its steps halve with the step), ~1 when it jumps."""
    return _accel_step(f, t0_s, t1_s, h_s / 2) / _accel_step(f, t0_s, t1_s, h_s)


def test_smoothness_ratio_detects_an_acceleration_jump():
    # Negative control of the C2 test below: a C1 function whose acceleration jumps at t = 0.5 s.
    jump = _smoothness_ratio(lambda t: np.maximum(t - 0.5004, 0.0) ** 2, 0.0, 1.0)
    smooth = _smoothness_ratio(lambda t: np.sin(3 * t) + 0.01 * np.sin(60 * t), 0.0, 1.0)
    assert jump > 0.9 and smooth < 0.6


@pytest.mark.parametrize("kind", HAND_KINDS)
def test_poses_are_c2(kind):
    # translation-z: long enough to include the turn at 2 m; translation-xyz: its phase boundaries.
    duration = {"translation-z": 15.0, "translation-xyz": 21.0}.get(kind, 6.0)
    traj = _make(kind, duration)
    ratio = _smoothness_ratio(lambda t: traj.pose(t * 1e6)[:, :3, :], 0.0, duration)
    assert ratio < 0.7


@pytest.mark.parametrize("kind", HAND_KINDS)
def test_same_seed_same_trajectory(kind):
    t_us = np.linspace(0, 6e6, 1000)
    a, b, c = (_make(kind, seed=s).pose(t_us) for s in (3, 3, 4))
    assert np.array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4


def test_static_is_constant_and_looks_at_target():
    cfg = TrajectoryConfig(kind="static", target_m=(1.0, 0.0, 1.5), distance_m=7.0, azimuth_deg=30.0,
                           elevation_deg=10.0)
    traj = make_trajectory(cfg, 1.0, np.random.default_rng(0), BODY_FROM_CAM)
    assert isinstance(traj, StaticTrajectory) and traj.is_static
    T = camera_pose(traj, np.array([0, 5e5]), BODY_FROM_CAM)
    assert np.array_equal(T[0], T[1]) and not traj.twist(np.zeros(3)).any()
    to_target = np.asarray(cfg.target_m) - T[0, :3, 3]
    assert np.linalg.norm(to_target) == pytest.approx(7.0)
    assert T[0, :3, 2] @ to_target > 0 and np.linalg.norm(np.cross(T[0, :3, 2], to_target / 7.0)) < 1e-9
    # Upright: image y (down) points away from world up, image x is horizontal.
    assert T[0, 2, 1] < -0.9 and abs(T[0, 2, 0]) < 1e-12


def _off_axis_deg(T_cam: np.ndarray, target) -> np.ndarray:
    d = np.asarray(target) - T_cam[:, :3, 3]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.einsum("ni,ni->n", d, T_cam[:, :3, 2]), -1, 1)))


def _aim_tolerance_deg(hand: HandConfig, min_distance_m: float) -> float:
    """Bound of the aiming error from the hand perturbations: 3 sinusoids per axis, peak = rms * sqrt(6)."""
    ang = np.sqrt(2) * np.sqrt(6) * (hand.tremor_rms_deg + hand.sway_rms_deg)
    pos = (np.sqrt(3) * np.sqrt(6) * hand.sway_rms_m + hand.bounce_m) / min_distance_m
    return float(ang + np.degrees(pos))


@pytest.mark.parametrize("kind", ["translation-z", "translation-xyz"])
def test_translation_looks_at_target(kind):
    traj = _make(kind, 12.0)
    cfg = _cfg(kind)
    T = camera_pose(traj, np.linspace(0, 12e6, 3000), BODY_FROM_CAM)
    off = _off_axis_deg(T, cfg.target_m)
    dmin = cfg.end_distance_m if kind == "translation-z" else cfg.distance_m - cfg.amplitude_m[2]
    tol = _aim_tolerance_deg(cfg.hand, dmin)
    assert tol < 3.0  # the stated tolerance for the default hand
    assert off.max() <= tol
    assert off.mean() > 0.05  # and the hand does perturb it
    # Upright on average (no roll configured).
    assert np.median(T[:, 2, 1]) < -0.99


def test_translation_z_walks_from_15_to_2_m_at_walking_speed():
    cfg = _cfg("translation-z")
    traj = _make("translation-z", 30.0)
    t_us = np.linspace(0, 30e6, 6001)
    T = camera_pose(traj, t_us, BODY_FROM_CAM)
    dist = np.linalg.norm(T[:, :3, 3] - np.asarray(cfg.target_m), axis=1)
    assert dist[0] == pytest.approx(15.0, abs=0.05)
    assert dist.min() == pytest.approx(2.0, abs=0.05) and dist.max() <= 15.05
    t_near = t_us[np.argmin(dist[: 3000])] / 1e6  # first arrival at 2 m, then walks back
    assert 13.0 / 1.2 - 0.5 < t_near < 13.0 / 1.2 + 1.5
    speed = np.linalg.norm(camera_twist(traj, t_us, BODY_FROM_CAM)[:, 3:], axis=1)
    cruise = (t_us / 1e6 > 2 * cfg.turn_s) & (t_us / 1e6 < t_near - 2 * cfg.turn_s)
    assert speed[cruise].min() >= 1.0 and speed[cruise].max() <= 1.5
    assert speed[0] < 0.1  # starts from rest


def test_translation_xyz_moves_along_each_axis_in_turn():
    cfg = _cfg("translation-xyz")
    traj = _make("translation-xyz", 22.0)
    t_us = np.linspace(0, 22e6, 4401)
    T = camera_pose(traj, t_us, BODY_FROM_CAM)
    T0 = T[0]
    disp = (T[:, :3, 3] - T0[:3, 3]) @ T0[:3, :3]  # displacement in the start camera's axes
    moving = np.abs(disp) > 0.05
    assert (moving.sum(axis=1) <= 1).all()  # one axis at a time (hand sway and bounce are below 5 cm)
    first = [t_us[np.argmax(moving[:, k])] for k in range(3)]
    assert 0 < first[0] < first[1] < first[2] < 22e6  # X, then Y, then Z
    for k in range(3):
        assert np.abs(disp[:, k]).max() == pytest.approx(cfg.amplitude_m[k], rel=0.1)
    speed = np.linalg.norm(camera_twist(traj, t_us, BODY_FROM_CAM)[:, 3:], axis=1)
    assert 1.1 < speed.max() < 1.5  # peak speed per phase = speed_m_s, plus the hand


def test_translation_xyz_speed_does_not_depend_on_duration():
    a = _make("translation-xyz", 0.5).pose(np.linspace(0, 0.5e6, 50))
    b = _make("translation-xyz", 30.0).pose(np.linspace(0, 0.5e6, 50))
    np.testing.assert_allclose(a, b)


def test_rotation_turns_about_the_camera_centre():
    cfg = _cfg("rotation")
    traj = _make("rotation", 10.0)
    t_us = np.linspace(0, 10e6, 2001)
    T = camera_pose(traj, t_us, BODY_FROM_CAM)
    nominal = np.asarray(cfg.target_m) + cfg.distance_m * np.array(
        [0.0, np.cos(np.radians(cfg.elevation_deg)), np.sin(np.radians(cfg.elevation_deg))])
    centre_dev = np.linalg.norm(T[:, :3, 3] - nominal, axis=1)
    assert centre_dev.max() < np.sqrt(3) * np.sqrt(6) * cfg.hand.sway_rms_m + 1e-9  # ~2 cm
    # The body (5-10 cm away) swings around the camera centre, so the rotation is about the camera.
    body = traj.pose(t_us)[:, :3, 3]
    assert np.ptp(body, axis=0).max() > 2 * centre_dev.max()
    # The view sweeps most of the configured yaw amplitude each way.
    off = _off_axis_deg(T, cfg.target_m)
    assert off.max() > 0.8 * cfg.rotation_amplitude_deg[0]
    w = np.linalg.norm(traj.twist(t_us)[:, :3], axis=1)
    assert np.degrees(w.max()) > 20.0


def test_scan_has_the_configured_rms_speed_and_band():
    cfg = ScanConfig(speed_rms_deg_s=(40.0, 25.0, 10.0), band_hz=(0.8, 3.0), components=4)
    t = np.linspace(0.0, 400.0, 400_001)
    rms = []
    for seed in range(8):
        sig = scan_signal(cfg, np.random.default_rng(seed))
        assert np.all((sig.freq_hz >= 0.8) & (sig.freq_hz <= 3.0))
        ang, rate = sig(t)
        # The derivative is the angle's (central differences over 2 ms).
        fd = (ang[2:2000] - ang[:1998]) / (t[2] - t[0])
        np.testing.assert_allclose(fd, rate[1:1999], atol=1e-4)
        rms.append(np.sqrt(np.mean(rate**2, axis=0)))
    np.testing.assert_allclose(np.degrees(np.mean(rms, axis=0)), cfg.speed_rms_deg_s, rtol=0.06)


def test_scan_is_off_by_default_and_changes_nothing_then():
    slow = {"rotation_amplitude_deg": (3.0, 2.0, 4.0)}
    base = _make("rotation", 4.0, seed=5, **slow)
    off = _make("rotation", 4.0, seed=5, scan=ScanConfig(), **slow)
    on = _make("rotation", 4.0, seed=5, scan=ScanConfig(speed_rms_deg_s=(40.0, 25.0, 25.0)), **slow)
    t_us = np.linspace(0, 4e6, 501)
    np.testing.assert_array_equal(base.pose(t_us), off.pose(t_us))
    w_base = np.degrees(np.linalg.norm(base.twist(t_us)[:, :3], axis=1))
    w_on = np.degrees(np.linalg.norm(on.twist(t_us)[:, :3], axis=1))
    assert np.median(w_on) > 2 * np.median(w_base) and np.median(w_on) > 25.0
    with pytest.raises(ValueError):
        ScanConfig(band_hz=(2.0, 1.0))
    with pytest.raises(ValueError):
        ScanConfig(speed_rms_deg_s=(-1.0, 0.0, 0.0))



@pytest.mark.parametrize("kind", ["rotation", "translation-z"])
def test_camera_axes_scan_twist_matches_finite_differences(kind):
    scan = ScanConfig(speed_rms_deg_s=(40.0, 25.0, 25.0), band_hz=(0.8, 3.0), axes="camera")
    traj = _make(kind, 3.0, seed=2, scan=scan)
    t_us = np.linspace(0.0, 3e6, 301)
    h_us = 50.0
    Tp, Tm, T = traj.pose(t_us + h_us), traj.pose(t_us - h_us), traj.pose(t_us)
    dR = (Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h_us * 1e-6)
    np.testing.assert_allclose(traj.twist(t_us)[:, :3], _vee(dR @ np.swapaxes(T[:, :3, :3], 1, 2)), atol=5e-5)
    np.testing.assert_allclose(traj.twist(t_us)[:, 3:], (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h_us * 1e-6), atol=2e-6)


def test_camera_axes_scan_pans_a_downward_camera_where_world_angles_roll_it():
    """Looking down at 70 deg, a yaw-only scan about world z is mostly roll about the optic axis; about the
    camera's own axes it is pan (about the image's vertical axis), which is what moves the image centre."""
    def cam_w(axes):
        scan = ScanConfig(speed_rms_deg_s=(40.0, 0.0, 0.0), band_hz=(0.8, 3.0), axes=axes)
        traj = _make("rotation", 4.0, seed=4, scan=scan, elevation_deg=70.0,
                     rotation_amplitude_deg=(0.0, 0.0, 0.0), hand=HandConfig(tremor_rms_deg=0.0, sway_rms_deg=0.0))
        return np.degrees(np.abs(camera_twist(traj, np.linspace(0, 4e6, 801), BODY_FROM_CAM, "camera")[:, :3]))

    world, cam = cam_w("angles"), cam_w("camera")
    # (x = tilt, y = pan, z = roll in OpenCV camera axes)
    assert np.median(world[:, 2]) > 2.5 * np.median(world[:, 1])
    assert np.median(cam[:, 1]) > 20 * np.median(cam[:, 2]) and np.median(cam[:, 1]) > 15.0
    with pytest.raises(ValueError, match="scan.axes"):
        ScanConfig(axes="body")

@pytest.mark.parametrize("seed", range(4))
def test_dynamic_walk_stays_in_room_and_out_of_obstacles(seed):
    cfg = _cfg("dynamic")
    traj = _make("dynamic", 25.0, seed)
    t_us = np.linspace(0, 25e6, 5001)
    T = camera_pose(traj, t_us, BODY_FROM_CAM)
    margin = cfg.clearance_m / 2 - np.sqrt(6) * cfg.hand.sway_rms_m * np.sqrt(2)
    for p in (T[:, :3, 3], traj.pose(t_us)[:, :3, 3]):  # camera centre and motion-capture body
        x, y = p[:, 0], p[:, 1]
        assert (x > ROOM[0] + margin - 0.1).all() and (x < ROOM[2] - margin + 0.1).all()
        assert (y > ROOM[1] + margin - 0.1).all() and (y < ROOM[3] - margin + 0.1).all()
        for ob in OBSTACLES:
            inside = (x > ob[0] - margin + 0.1) & (x < ob[2] + margin - 0.1) & \
                     (y > ob[1] - margin + 0.1) & (y < ob[3] + margin - 0.1)
            assert not inside.any()
    speed = np.linalg.norm(camera_twist(traj, t_us, BODY_FROM_CAM)[:, 3:], axis=1)
    assert speed.min() >= 1.0 and speed.max() <= 1.5
    assert np.abs(T[:, 2, 3] - cfg.eye_height_m).max() < 0.05  # hand height plus the gait bounce
    # It goes places: the walk covers several metres of the room.
    assert np.ptp(T[:, 0, 3]) + np.ptp(T[:, 1, 3]) > 4.0


def test_dynamic_looks_at_nearby_targets():
    cfg = _cfg("dynamic")
    hits = 0
    for seed in range(4):
        traj = _make("dynamic", 25.0, seed)
        T = camera_pose(traj, np.linspace(0, 25e6, 501), BODY_FROM_CAM)
        off = np.min([_off_axis_deg(T, tg) for tg in cfg.look_targets_m], axis=0)
        hits += int((off < 15.0).sum())
    assert hits > 0.2 * 4 * 501


def test_dynamic_user_waypoints():
    wps = ((-5.0, 2.0), (0.0, 2.0), (4.5, 3.5), (5.0, 7.5), (0.0, 8.0), (-5.0, 7.0), (-5.5, 4.0))
    traj = _make("dynamic", 20.0, waypoints_m=wps, obstacles_m=())
    p = camera_pose(traj, np.linspace(0, 20e6, 20001), BODY_FROM_CAM)[:, :2, 3]
    for w in wps[1:-1]:  # the walk starts 1 s before t = 0 at the first waypoint
        assert np.linalg.norm(p - np.asarray(w), axis=1).min() < 0.05
    with pytest.raises(EvlcError, match="waypoints_m"):
        _make("dynamic", 20.0, waypoints_m=((-5.0, 2.0), (-3.0, 3.5), (5.0, 4.0)))  # (-3, 3.5) in a box
    with pytest.raises(EvlcError, match="needs"):
        _make("dynamic", 60.0, waypoints_m=wps, obstacles_m=())


def test_dynamic_rejects_a_core_level_that_is_not_positive():
    """look_core_log 0 would make every LED's decodable speed infinite (a negative one, zero)."""
    for bad in (0.0, -0.5):
        with pytest.raises(EvlcError, match="look_core_log"):
            _make("dynamic", 2.0, look_core_log=bad)


def test_config_from_yaml_mapping_is_strict():
    cfg = from_dict(TrajectoryConfig, {"kind": "dynamic", "obstacles_m": [[0, 0, 1, 1]],
                                       "hand": {"tremor_rms_deg": 0.2}})
    assert cfg.obstacles_m == ((0.0, 0.0, 1.0, 1.0),) and cfg.hand.tremor_rms_deg == 0.2
    with pytest.raises(EvlcError, match="unknown"):
        from_dict(TrajectoryConfig, {"kind": "rotation", "speed": 1.0})
    with pytest.raises(EvlcError):
        from_dict(TrajectoryConfig, {"kind": "sideways"})


def test_sample_poses_is_the_mocap_clock():
    traj = _make("dynamic", 2.0)
    t, T = sample_poses(traj, 2.0, 100.0)
    assert t.dtype == np.int64 and len(t) == 200 and t[1] == 10_000
    np.testing.assert_array_equal(T, traj.pose(t))


def test_generator_uses_a_given_trajectory_from_the_first_microsecond():
    """``SequenceGenerator(cfg, trajectory=...)``: every pose, from t = 0 on, is the given trajectory's,
    and the first trigger's LED boxes contain the LEDs projected with it (not the config's tripod pose)."""
    from dataclasses import replace

    from evlc_sim import SequenceGenerator, resolve_config
    from evlc_sim.scene.trajectory import TrajectoryConfig, make_trajectory

    cfg = resolve_config("static", "medium", 1200.0, 0.02, 3,
                         overrides=["scene.backend=analytic", "noise.enabled=false"])
    tcfg = replace(TrajectoryConfig(), kind="rotation", target_m=tuple(cfg.static.board_center_m),
                   distance_m=cfg.static.distance_m, rotation_amplitude_deg=(8.0, 5.0, 10.0))
    with SequenceGenerator(cfg) as tripod:
        bfc = tripod.calibration.event.body_from_cam
        T_tripod = tripod.camera_pose(0.0).copy()
    traj = make_trajectory(tcfg, cfg.duration_s, np.random.default_rng(0), bfc)
    with SequenceGenerator(cfg, trajectory=traj) as gen:
        for t in (0.0, 500.0, 15000.0):
            np.testing.assert_allclose(gen.camera_pose(t), traj.pose(np.array([t]))[0] @ bfc, atol=1e-12)
        ang = np.degrees(np.arccos(np.clip((np.trace(gen.camera_pose(0.0)[:3, :3].T @ T_tripod[:3, :3]) - 1) / 2,
                                           -1, 1)))
        assert ang > 1.0  # the given trajectory is not the tripod
        while not gen.done:
            gen.step()
        ann = gen.annotations()
        cam = gen.calibration.event
        first = ann.frame == ann.frame.min()
        t_on = float(gen.on_triggers_us[int(ann.frame.min())])
        T = traj.pose(np.array([t_on]))[0] @ bfc
        pos = {l.led_id: np.asarray(l.position) for l in gen.scene.leds}
        assert first.sum() >= 3
        for led_id, box in zip(ann.led_id[first], ann.box[first]):
            p_cam = (np.linalg.inv(T) @ np.append(pos[int(led_id)], 1.0))[:3]
            u, v = cam.project(p_cam[None])[0]
            x0, y0, x1, y1 = box
            assert x0 <= u + 0.5 <= x1 and y0 <= v + 0.5 <= y1  # (CVAT boxes: pixel-edge coordinates)


def _objects_walk_leds_in_view(look_at: str, seed: int, duration_s: float = 20.0):
    """LEDs of the objects scene in view (in the image, camera within 50 degrees of the LED's axis, nothing of
    the scene in between) at 30 Hz along the shipped dynamic walk with ``look_at``, and the camera's speed
    and angular speed."""
    from dataclasses import replace

    from evlc_sim import resolve_config
    from evlc_sim.scene.mujoco import MujocoScene
    from evlc_sim.scene.trajectory import LedSites
    from evlc_sim.sim.emission import image_leds
    from evlc_sim.synth.leds import led_decode_rate

    cfg = resolve_config("dynamic", "medium", 1200.0, duration_s, seed)
    scene = MujocoScene("objects", cfg.protocol.num_bits)
    cam = default_calibration(cfg.calibration, (cfg.sensor.width, cfg.sensor.height)).event
    # As the generator builds it: the scene's ray-cast line of sight and the LEDs' decodable image rates.
    sites = LedSites.of_camera(scene.positions, scene.normals, cam.width, cam.height, cam.fx, cam.fy,
                               scene.line_of_sight, led_decode_rate(cfg, scene.positions, scene.normals, cam))
    traj = make_trajectory(replace(cfg.trajectory, look_at=look_at), duration_s, np.random.default_rng(seed),
                           cam.body_from_cam, sites)
    t = np.arange(0, duration_s * 1e6, 1e6 / 30)
    T = camera_pose(traj, t, cam.body_from_cam)
    n = []
    for Ti in T:
        vis = image_leds(scene.positions, scene.normals, Ti, cam, cfg.optics,
                         ~scene.line_of_sight(Ti[None, :3, 3])[0]).visible
        d = Ti[:3, 3] - scene.positions
        cos_e = np.sum(d * scene.normals, axis=1) / np.linalg.norm(d, axis=1)
        n.append(int((vis & (cos_e > np.cos(np.radians(50.0)))).sum()))
    tw = camera_twist(traj, t, cam.body_from_cam)
    return np.array(n), np.linalg.norm(tw[:, 3:], axis=1), np.degrees(np.linalg.norm(tw[:, :3], axis=1))


def _walk_led_speeds(seed: int, overrides: tuple[str, ...] = ()):
    """Image speeds (px/ms, poses 1 ms apart, 120 Hz over 2 s of the generator's walk) of the LEDs in view
    (within 45 deg of their axis, nothing of the scene in between: those the annotator boxes), their
    decodable speed (:func:`evlc_sim.sim.emission.decodable_speed_px_ms` of the optics' own brightness, as
    ``led_decode_rate`` gives the planner), the tremor's own part of each speed (the same walk without the
    trajectory's last angle term, the tremor of the stabilised gaze) and the LEDs in view per sample."""
    from evlc_sim import SequenceGenerator, resolve_config
    from evlc_sim.scene.trajectory import HandHeldTrajectory
    from evlc_sim.sim.emission import image_leds
    from evlc_sim.synth.leds import decodable_px_ms

    cfg = resolve_config("dynamic", "medium", 1200.0, 2.0, seed,
                         overrides=["frame_camera.enabled=false", *overrides])
    with SequenceGenerator(cfg) as gen:
        cam, t = gen.calibration.event, np.arange(0, 2e6, 1e6 / 120)
        traj = gen.trajectory
        pos = np.array([led.position for led in gen.scene.leds])
        nrm = np.array([led.normal for led in gen.scene.leds])
        sight = gen.scene.line_of_sight
        assert np.allclose(camera_pose(traj, t, cam.body_from_cam), gen.camera_poses(t))
    still = HandHeldTrajectory(traj.eye, traj.angles.parts[0], cam.body_from_cam, traj.local)
    poses = [camera_pose(tr, tt, cam.body_from_cam) for tr in (traj, still) for tt in (t, t + 1000.0)]
    speed, limit, tremor, n_view = [], [], [], []
    for a, b, c, d in zip(*poses):
        ia, ib, ic, id_ = (image_leds(pos, nrm, T, cam, cfg.optics) for T in (a, b, c, d))
        to_eye = a[:3, 3] - pos
        ok = ia.visible & ib.visible & ic.visible & id_.visible & sight(a[None, :3, 3])[0] & \
            (np.sum(to_eye * nrm, axis=1) > np.cos(np.radians(45.0)) * np.linalg.norm(to_eye, axis=1))
        speed.append(np.linalg.norm(ib.uv[ok] - ia.uv[ok], axis=1))
        tremor.append(np.linalg.norm((ib.uv[ok] - ia.uv[ok]) - (id_.uv[ok] - ic.uv[ok]), axis=1))
        limit.append(decodable_px_ms(ia, cfg)[ok])
        n_view.append(int(ok.sum()))
    return np.concatenate(speed), np.concatenate(limit), np.concatenate(tremor), np.array(n_view)


@pytest.mark.parametrize("seed", [1, 3])
def test_dynamic_walk_tremor_leaves_fixated_leds_slow_enough_to_decode(seed):
    """The hand tremor's own image speed of the LEDs in view (:func:`_walk_led_speeds`) stays small and, with
    it, the LEDs stay under their decodable speed. Prophesee's rule decodes per pixel and a 16-bit word takes
    about 9 ms. With the shared 0.08 deg hand tremor (about 5 deg/s RMS per axis) the tremor alone moved the
    LEDs at a median 0.19 / 0.24 px/ms (seeds 1 / 3) and only 62 / 52 % of them were under their limit; the
    walk's 0.03 deg (the reciprocal rule's hand) gives 0.07 / 0.09 px/ms and 96 / 92 %. (Before branch
    walk6 this test asked for a median image speed under 0.15 px/ms and 70 % under 0.2 px/ms; the per-LED
    limit lets seed 1's LEDs 5-8 m away move at about 0.2 px/ms by the walk's parallax, under their 0.26-0.31,
    and 97.6 % of its boxes hold their ID: docs/results.md, "Dynamic walk: each LED's own speed limit".)"""
    speed, limit, tremor, _ = _walk_led_speeds(seed)
    assert len(speed) > 500
    assert np.median(tremor) < 0.12 and np.mean(speed < limit) > 0.85


def test_dynamic_walk_keeps_each_led_below_its_decodable_image_speed():
    """Seed 0's 2 s (the generator's walk, 120 Hz, poses 1 ms apart): the images of the LEDs in view (within 45
    deg of their axis, nothing of the scene in between: those the annotator boxes) move slower than the speed
    at which one pixel still sees a whole word (their blob's core, ``look_core_log`` over a mid-grey surface,
    crossed in 1.5 words: :func:`evlc_sim.sim.emission.decodable_speed_px_ms` of the optics' own brightness,
    as ``led_decode_rate`` gives the planner) for most of the time. The planner before branch walk6, with one
    image rate for every LED within look_range_m, opened seed 0 with a quick gaze shift and fixated a point 3.9
    m away while ten LEDs 10-12 m away slid at 0.34-0.41 px/ms: 21 % of the samples under their limit (93.7 %
    after; docs/results.md, "Dynamic walk: each LED's own speed limit")."""
    speed, limit, _, n_view = _walk_led_speeds(0)
    assert np.median(n_view) >= 3 and len(speed) > 500
    assert np.mean(speed < limit) > 0.85


@pytest.mark.parametrize("seed", [0, 7])
def test_dynamic_look_at_leds_keeps_several_in_view_at_a_hand_held_pace(seed):
    n_leds, speed, w_deg = _objects_walk_leds_in_view("leds", seed)
    n_targets, _, _ = _objects_walk_leds_in_view("targets", seed)
    assert np.median(n_leds) >= 3 and np.mean(n_leds) > 1.4 * np.mean(n_targets)
    assert speed.min() >= 1.0 and speed.max() <= 1.5
    # Fixations tracked at the walk's rates, turns between them peaking at look_rate_deg_s (150 deg/s).
    assert np.percentile(w_deg, 95) < 160.0 and np.median(w_deg) < 45.0


def _worst_2s_median(n: np.ndarray, rate_hz: float = 30.0) -> float:
    w = int(round(2.0 * rate_hz))
    return float(np.median(np.lib.stride_tricks.sliding_window_view(n, w), axis=1).min())


@pytest.mark.parametrize("seed", [0, 1, 3, 7])
def test_dynamic_walk_keeps_three_leds_in_view_over_any_2_s(seed):
    """The planner of look_at: leds keeps a median of at least 3 LEDs in view over every 2 s of a 20 s walk."""
    n_leds, _, _ = _objects_walk_leds_in_view("leds", seed)
    assert _worst_2s_median(n_leds) >= 3


def test_dynamic_look_at_leds_needs_the_sites():
    with pytest.raises(EvlcError, match="LED sites"):
        _make("dynamic", 5.0, look_at="leds")


def _led_walk(seed: int = 0, duration_s: float = 8.0):
    """A look_at: leds walk among the test obstacles, five LEDs around each look target facing every way."""
    from evlc_sim.scene.trajectory import LedSites

    ang = np.radians(np.arange(5) * 72.0)
    nrm = np.stack([np.cos(ang), np.sin(ang), np.full(5, 0.26)], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pos = np.concatenate([np.asarray(c) + 0.3 * nrm for c in TARGETS])
    cam = default_calibration().event
    sites = LedSites.of_camera(pos, np.tile(nrm, (len(TARGETS), 1)), cam.width, cam.height, cam.fx, cam.fy)
    cfg = _cfg("dynamic", look_at="leds", look_cone_deg=135.0, look_rate_deg_s=150.0, look_range_m=8.0)
    return make_trajectory(cfg, duration_s, np.random.default_rng(seed), BODY_FROM_CAM, sites), sites, cam


@pytest.mark.parametrize("seed", [0, 3])
def test_dynamic_gaze_fixates_and_its_twist_is_the_derivative(seed):
    """look_at: leds fixates world points: the twist is the pose's derivative (also through the turns), and
    the image of the LEDs in view moves slowly most of the time (a camera panning at the walk's angular
    rates would move them at about 1 px/ms)."""
    from evlc_sim.sim.emission import LedOpticsConfig, image_leds

    traj, sites, cam = _led_walk(seed)
    t_us = np.linspace(0.0, 8e6, 1601)
    h_us = 50.0
    Tp, Tm, T = traj.pose(t_us + h_us), traj.pose(t_us - h_us), traj.pose(t_us)
    w_fd = _vee((Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h_us * 1e-6) @ np.swapaxes(T[:, :3, :3], 1, 2))
    np.testing.assert_allclose(traj.twist(t_us)[:, :3], w_fd, atol=5e-5)
    speed = []
    for t in t_us[::4]:
        a = image_leds(sites.positions_m, sites.normals, camera_pose(traj, np.array([t]), BODY_FROM_CAM)[0],
                       cam, LedOpticsConfig())
        b = image_leds(sites.positions_m, sites.normals,
                       camera_pose(traj, np.array([t + 1000.0]), BODY_FROM_CAM)[0], cam, LedOpticsConfig())
        v = a.visible & b.visible
        speed.extend(np.linalg.norm(b.uv[v] - a.uv[v], axis=1))
    assert len(speed) > 100  # LEDs in view in a good part of the walk
    assert np.median(speed) < 0.5  # px per ms
