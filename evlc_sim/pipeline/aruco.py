"""The frame-based baseline: detect the A1 ArUco board in the frame camera's images and estimate its pose.

This is the paper's "Frame" row of its events-versus-frames table: 36 markers (6 x 6, ``DICT_6X6_250``)
on an A1 sheet, detected with ``cv2.aruco.ArucoDetector``; the detected corners are matched to the board's
object points (``Board.matchImagePoints``) and the pose solved with SQPnP (``cv2.SOLVEPNP_SQPNP``) using the
frame camera's calibration (undistortion inside OpenCV), then refined with Levenberg-Marquardt. The camera
location follows from the board's world pose: ``T_world_cam = T_world_board @ inv(T_cam_board)``.

Frames come from ``basler0/frames.mp4`` (read with ``cv2.VideoCapture``) at the times of
``basler0/timestamps.txt``; a sequence without the video has no frame baseline.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..calibration import CameraCalibration
from ..errors import EvlcError
from ..geometry import invert, make_transform

#: The board of the paper (A1 sheet, 36 markers): dictionary, markers per row and column, marker side and
#: gap in metres. The scenes' texture generator uses the same numbers (``evlc_sim.scene.markers.ARUCO_A1`` once
#: the scenes land; :func:`a1_board` prefers it when present).
A1_DICTIONARY = "DICT_6X6_250"
A1_GRID = (6, 6)
A1_MARKER_M = 0.080
A1_GAP_M = 0.016
#: Corner refinement window, in marker modules (bits), and its cap in pixels (OpenCV
#: ``relativeCornerRefinmentWinSize`` and ``cornerRefinementWinSize``).
ARUCO_REFINE_MODULES = 1.0
ARUCO_REFINE_MAX_PX = 20


def a1_board() -> Any:
    """The A1 board as a ``cv2.aruco.GridBoard`` (object points in metres, OpenCV board frame)."""
    try:
        from ..scene.markers import aruco_board  # type: ignore[attr-defined]

        return aruco_board()
    except ImportError:
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, A1_DICTIONARY))
        return cv2.aruco.GridBoard(A1_GRID, A1_MARKER_M, A1_GAP_M, d)


@dataclass
class BoardPose:
    """One frame's board detection.

    Attributes:
        ok: a pose was estimated.
        reason: why not.
        n_markers: markers detected.
        T_cam_board: (4, 4) camera-from-board transform.
        reproj_error_px: RMS reprojection error of the board corners used.
    """

    ok: bool
    reason: str = ""
    n_markers: int = 0
    T_cam_board: np.ndarray | None = None
    reproj_error_px: float = float("nan")


class ArucoBoardLocalizer:
    """Board detection and pose for one camera.

    Args:
        cam: the frame camera's calibration.
        board: a ``cv2.aruco.Board`` (default: :func:`a1_board`).
        min_markers: fewest markers for a pose (3: the corners of one or two 80 mm markers at 2-3 m span
            too little of the image to tell a planar pose from its mirror; on the blurred rotation frames
            such poses were 0.9-1.4 m off where three or more gave 0.10-0.24 m, docs/results.md, "Rotation:
            frame blur against event rate"; the events' pose tracker says "ambiguous" in the same case).
    """

    def __init__(self, cam: CameraCalibration, board: Any = None, min_markers: int = 3) -> None:
        self.cam = cam
        self.board = a1_board() if board is None else board
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        # A refinement window of one marker module (OpenCV's default is 0.3 of one, at most 5 px): on the
        # dim indoor frames (white paper about 20-30 DN) the default left 2.0-2.3 px RMS reprojection error
        # on the rendered rotation frames, one module gives 0.7-0.8 px (docs/results.md, "ArUco corners").
        params.relativeCornerRefinmentWinSize = ARUCO_REFINE_MODULES
        params.cornerRefinementWinSize = ARUCO_REFINE_MAX_PX
        self.detector = cv2.aruco.ArucoDetector(self.board.getDictionary(), params)
        self.min_markers = min_markers

    def estimate(self, image: np.ndarray) -> BoardPose:
        """Detect the board in a grey or BGR image and solve its pose."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        n = 0 if ids is None else len(ids)
        if n < self.min_markers:
            return BoardPose(False, f"{n} marker(s) detected, need {self.min_markers}", n)
        obj, img = self.board.matchImagePoints(corners, ids)
        if obj is None or len(obj) < 4:
            return BoardPose(False, "detected markers are not on the board", n)
        obj = obj.reshape(-1, 3).astype(np.float64)
        img = img.reshape(-1, 2).astype(np.float64)
        K, dist = self.cam.K, self.cam.dist_array
        try:
            ok, rv, tv = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_SQPNP)
            if ok:
                rv, tv = cv2.solvePnPRefineLM(obj, img, K, dist, rv, tv)
        except cv2.error as exc:
            return BoardPose(False, f"pose failed: {str(exc).strip().splitlines()[-1]}", n)
        if not ok:
            return BoardPose(False, "pose failed", n)
        proj, _ = cv2.projectPoints(obj, rv, tv, K, dist)
        err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, axis=1))))
        return BoardPose(True, "", n, make_transform(cv2.Rodrigues(rv)[0], tv.ravel()), err)


def iter_video_frames(path: str | Path) -> Iterator[np.ndarray]:
    """Grey frames of a video file, in order.

    Raises:
        EvlcError: if the file cannot be opened.
    """
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise EvlcError(f"{path}: cannot open the frame video (is it a complete MP4?)")
    try:
        while True:
            ok, frame = cap.read()
            if not ok:
                return
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if frame.ndim == 3 else frame
    finally:
        cap.release()


def localize_frames(frames: Iterator[np.ndarray], frame_times_us: np.ndarray, cam: CameraCalibration,
                    T_world_board: np.ndarray, gt_pose_fn=None, board: Any = None) -> dict[str, Any]:
    """The frame baseline over a sequence: per-frame board poses and camera locations.

    Args:
        frames: grey images, one per entry of ``frame_times_us``.
        frame_times_us: (F,) int64 frame times.
        cam: frame camera calibration.
        T_world_board: (4, 4) world-from-board transform (OpenCV board frame).
        gt_pose_fn: optional ``t_us (N,) -> (N, 4, 4)`` GT world-from-frame-camera poses.
        board: the board (default A1).

    Returns:
        ``{"frames": [...], "summary": {...}}`` with the detected-frame count and the location errors.
    """
    from .metrics import location_errors, summarize_frames

    loc = ArucoBoardLocalizer(cam, board)
    recs = []
    for t, img in zip(np.asarray(frame_times_us, np.int64), frames):
        r = loc.estimate(img)
        rec: dict[str, Any] = {"t_us": int(t), "ok": r.ok, "n_markers": r.n_markers}
        if r.ok:
            T_wc = T_world_board @ invert(r.T_cam_board)
            rec["position_m"] = [float(v) for v in T_wc[:3, 3]]
            rec["reproj_error_px"] = r.reproj_error_px
            if gt_pose_fn is not None:
                gt = gt_pose_fn(np.array([t]))[0][:3, 3]
                rec["error_l1_m"], rec["error_m"] = location_errors(T_wc[:3, 3], gt)
        else:
            rec["reason"] = r.reason
        recs.append(rec)
    s = summarize_frames(recs, 0, 0)
    s["detected_frames"] = s.pop("frames_with_pose")
    for k in ("detection_rate", "annotation_boxes", "annotation_boxes_detected"):
        s.pop(k)
    return {"frames": recs, "summary": s}
