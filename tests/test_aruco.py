"""The ArUco frame baseline on board images rendered with cv2.aruco and warped by the true homography."""

import cv2
import numpy as np
import pytest

from evlc_sim.calibration import default_calibration
from evlc_sim.geometry import exp_so3, invert, make_transform
from evlc_sim.pipeline.aruco import ArucoBoardLocalizer, a1_board, localize_frames

CAM = default_calibration().frame
BOARD = a1_board()
PX_PER_M = 2000


def render(T_cam_board, blur_px=0.0, noise=0.0, gain=1.0, seed=0):
    """Frame-camera image of the board (white sheet around the grid) at a known pose, then degraded."""
    obj = BOARD.getObjPoints()
    pts = np.concatenate(obj).reshape(-1, 3)
    w_m, h_m = pts[:, 0].max(), pts[:, 1].max()
    margin_m = 0.04
    W, H = int((w_m + 2 * margin_m) * PX_PER_M), int((h_m + 2 * margin_m) * PX_PER_M)
    tex = BOARD.generateImage((W, H), marginSize=int(margin_m * PX_PER_M), borderBits=1)
    # texture pixel (c, r) is board point ((c + 0.5) / s - margin, (r + 0.5) / s - margin, 0)
    S = np.array([[1 / PX_PER_M, 0, 0.5 / PX_PER_M - margin_m], [0, 1 / PX_PER_M, 0.5 / PX_PER_M - margin_m],
                  [0, 0, 1]])
    R, t = T_cam_board[:3, :3], T_cam_board[:3, 3]
    Hm = CAM.K @ np.column_stack([R[:, 0], R[:, 1], t]) @ S
    img = cv2.warpPerspective(tex, Hm, (CAM.width, CAM.height), flags=cv2.INTER_AREA, borderValue=110)
    img = img.astype(np.float64) * gain
    if blur_px > 0:
        k = int(2 * round(3 * blur_px) + 1)
        img = cv2.GaussianBlur(img, (k, 1), blur_px)  # horizontal motion blur-like smear
    img += np.random.default_rng(seed).normal(0, noise, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def pose(distance, yaw_deg=0.0, pitch_deg=0.0):
    R = exp_so3(np.radians([pitch_deg, yaw_deg, 0.0]))
    centre = np.array([0.3, 0.3, 0.0])  # about the middle of the grid
    t = np.array([0.0, 0.0, distance]) - R @ centre
    return make_transform(R, t)


@pytest.mark.parametrize("distance,yaw,blur,noise", [(2.0, 0, 0, 0), (3.0, 25, 0, 2), (2.5, -15, 1.0, 4)])
def test_board_pose_is_recovered(distance, yaw, blur, noise):
    T = pose(distance, yaw, 10)
    res = ArucoBoardLocalizer(CAM).estimate(render(T, blur, noise))
    assert res.ok and res.n_markers >= 30
    cam_gt = invert(T)[:3, 3]
    cam_est = invert(res.T_cam_board)[:3, 3]
    assert np.linalg.norm(cam_est - cam_gt) < 0.01 * distance
    assert res.reproj_error_px < 1.0


def test_dark_or_smeared_frames_give_no_pose_and_say_why():
    T = pose(2.5)
    loc = ArucoBoardLocalizer(CAM)
    dark = loc.estimate(render(T, gain=0.02, noise=3.0))
    smeared = loc.estimate(render(T, blur_px=12.0, noise=2.0))
    for r in (dark, smeared):
        assert not r.ok and "marker" in r.reason and r.T_cam_board is None


def test_localize_frames_reports_camera_locations_in_the_world():
    T_world_board = make_transform(exp_so3(np.array([np.pi / 2, 0, 0])), np.array([1.0, 0.0, 1.2]))
    poses = [pose(d, y) for d, y in ((2.0, 0), (2.5, 10), (3.0, -10))]
    gt = np.array([T_world_board @ invert(T) for T in poses])
    res = localize_frames(iter([render(T) for T in poses] + [render(poses[0], gain=0.01)]),
                          np.arange(4) * 25_000, CAM, T_world_board,
                          gt_pose_fn=lambda t: np.concatenate([gt, gt[:1]])[(np.asarray(t) // 25_000)])
    s = res["summary"]
    assert s["detected_frames"] == 3 and s["frames"] == 4
    assert s["error_m"]["median"] < 0.02
