import numpy as np

from evlc_sim.calibration import default_calibration
from evlc_sim.detection import LedObservation
from evlc_sim.geometry import exp_so3, look_at, make_transform
from evlc_sim.pose import estimate_pose


def test_sqpnp_recovers_pose_from_exact_projections():
    cam = default_calibration().event
    rng = np.random.default_rng(1)
    for _ in range(20):
        pts = rng.uniform([-1, -1, 0], [1, 1, 2], (6, 3))
        T_wc = look_at(rng.uniform([-1, 3, 0], [1, 6, 2]), np.array([0.0, 0.0, 1.0]))
        T_wc = T_wc @ make_transform(exp_so3(rng.normal(0, 0.02, 3)), np.zeros(3))
        uv = cam.project((pts - T_wc[:3, 3]) @ T_wc[:3, :3])
        obs = [LedObservation(i, u, v, 1, 1, 1.0) for i, (u, v) in enumerate(uv)]
        res = estimate_pose(obs, dict(enumerate(pts)), cam)
        assert res.ok and res.reproj_error_px < 1e-3
        assert np.allclose(res.T_world_cam, T_wc, atol=1e-5)


def test_sqpnp_picks_right_candidate_on_four_coplanar_leds():
    cam = default_calibration().event
    board = {i: np.array([sx * 0.25, 0.0, 1.5 + sz * 0.25]) for i, (sx, sz) in
             enumerate([(-1, 1), (1, 1), (1, -1), (-1, -1)])}
    rng = np.random.default_rng(2)
    for az in np.linspace(-50, 50, 11):
        eye = np.array([3 * np.sin(np.radians(az)), 3 * np.cos(np.radians(az)), 1.5])
        T_wc = look_at(eye, np.array([0.0, 0.0, 1.5]))
        pts = np.array(list(board.values()))
        uv = cam.project((pts - T_wc[:3, 3]) @ T_wc[:3, :3]) + rng.normal(0, 0.05, (4, 2))
        obs = [LedObservation(i, u, v, 1, 1, 1.0) for i, (u, v) in enumerate(uv)]
        res = estimate_pose(obs, board, cam)
        assert res.ok and np.linalg.norm(res.position - eye) < 0.05


def test_no_pose_with_two_leds_or_collinear():
    cam = default_calibration().event
    leds = {0: np.array([0.0, 0, 0]), 1: np.array([1.0, 0, 0]), 2: np.array([2.0, 0, 0])}
    obs = [LedObservation(i, 600 + 10 * i, 300, 1, 1, 1.0) for i in range(3)]
    assert "at least 3" in estimate_pose(obs[:2], leds, cam).reason
    assert "collinear" in estimate_pose(obs, leds, cam).reason


def test_localize_static_sequence(static_sequence):
    from evlc_sim.io.sequence import Sequence
    from evlc_sim.localize import localize_sequence

    with Sequence.open(static_sequence) as seq:
        res = localize_sequence(seq)
    s = res["summary"]
    assert s["leds_decoded"] == s["leds_in_map"] and len(s["leds_decoded"]) == 4
    assert s["position_error_median_m"] < 0.05
    assert s["detection_rate"] > 0.8


def test_look_at_keeps_world_up_at_the_image_top():
    """OpenCV camera from look_at: x right, y down; a point above the target images above the centre."""
    from evlc_sim.geometry import invert, look_at

    T = look_at(np.array([0.0, -3.0, 1.5]), np.array([0.0, 0.0, 1.5]))
    assert np.isclose(np.linalg.det(T[:3, :3]), 1.0)
    cam_from_world = invert(T)
    above = cam_from_world @ np.array([0.0, 0.0, 2.0, 1.0])
    right = cam_from_world @ np.array([1.0, 0.0, 1.5, 1.0])  # +x world is to the right looking along +y
    assert above[1] < 0 and abs(above[0]) < 1e-12
    assert right[0] > 0 and abs(right[1]) < 1e-12
