"""Camera pose from LED observations with OpenCV SQPnP."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..calibration import CameraCalibration
from ..geometry import invert, make_transform
from .detection import LedObservation


@dataclass
class PoseResult:
    """Outcome of one pose estimate.

    Attributes:
        ok: a pose was found.
        reason: why not, when ``ok`` is False.
        T_world_cam: (4, 4) world-from-camera pose (None when not ok).
        reproj_error_px: RMS reprojection error of the chosen candidate.
        n_leds: LEDs used.
        n_candidates: solutions SQPnP returned.
    """

    ok: bool
    reason: str = ""
    T_world_cam: np.ndarray | None = None
    reproj_error_px: float = float("nan")
    n_leds: int = 0
    n_candidates: int = 0

    @property
    def position(self) -> np.ndarray | None:
        return None if self.T_world_cam is None else self.T_world_cam[:3, 3]


def estimate_pose(obs: list[LedObservation], led_map: dict[int, np.ndarray], cam: CameraCalibration,
                  prev_T_world_cam: np.ndarray | None = None, continuity_weight_px_per_m: float = 0.0,
                  *, ransac: bool = False, ransac_min_leds: int = 6, ransac_reproj_px: float = 3.0,
                  ) -> PoseResult:
    """SQPnP on the observed LEDs with known 3-D positions.

    All candidates of ``cv2.solvePnPGeneric(..., SOLVEPNP_SQPNP)`` (the image points are undistorted with
    the calibration inside OpenCV), plus for 3 LEDs the (up to four) P3P solutions and for 4 or more
    coplanar LEDs the two planar solutions of IPPE, are
    scored by RMS reprojection error (plus, when a previous pose is
    given, ``continuity_weight_px_per_m`` times the jump in position), and the best is returned. With
    ``ransac`` and at least ``ransac_min_leds`` LEDs, ``cv2.solvePnPRansac`` (SQPnP inside) first drops
    LEDs whose reprojection error exceeds ``ransac_reproj_px`` (the paper does not use RANSAC with 4 LEDs).

    Returns:
        :class:`PoseResult`; ``ok`` is False with a reason when fewer than 3 known LEDs are seen or the
        points are degenerate (collinear).
    """
    use = [o for o in obs if o.led_id in led_map]
    if ransac and len(use) >= max(ransac_min_leds, 4):
        obj = np.array([led_map[o.led_id] for o in use], dtype=np.float64)
        img = np.array([[o.u, o.v] for o in use], dtype=np.float64)
        try:
            ok, _, _, inl = cv2.solvePnPRansac(obj.reshape(-1, 1, 3), img.reshape(-1, 1, 2), cam.K, cam.dist_array,
                                               reprojectionError=ransac_reproj_px, iterationsCount=100,
                                               flags=cv2.SOLVEPNP_SQPNP)
        except cv2.error:
            ok, inl = False, None
        if ok and inl is not None and len(inl) >= 3:
            use = [use[i] for i in np.asarray(inl).ravel()]
    if len(use) < 3:
        return PoseResult(False, f"{len(use)} known LED(s) seen, need at least 3", n_leds=len(use))
    obj = np.array([led_map[o.led_id] for o in use], dtype=np.float64)
    img = np.array([[o.u, o.v] for o in use], dtype=np.float64)
    centred = obj - obj.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] < 1e-6 * max(sv[0], 1e-12):
        return PoseResult(False, "LEDs are collinear", n_leds=len(use))
    try:
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(
            obj.reshape(-1, 1, 3), img.reshape(-1, 1, 2), cam.K, cam.dist_array, flags=cv2.SOLVEPNP_SQPNP
        )
    except cv2.error as exc:
        return PoseResult(False, f"SQPnP failed: {str(exc).strip().splitlines()[-1]}", n_leds=len(use))
    if n == 0:
        return PoseResult(False, "SQPnP returned no solution", n_leds=len(use))
    rvecs, tvecs = list(rvecs), list(tvecs)
    if len(use) == 3:
        # Three points fit up to four poses exactly (the P3P ambiguity) and SQPnP returns one of them: add
        # them all, so that continuity with the previous pose can choose.
        try:
            _, rv3, tv3 = cv2.solveP3P(obj.reshape(-1, 1, 3), img.reshape(-1, 1, 2), cam.K, cam.dist_array,
                                       flags=cv2.SOLVEPNP_P3P)
            rvecs += list(rv3)
            tvecs += list(tv3)
        except cv2.error:
            pass
    if len(use) >= 4 and sv[2] < 1e-6 * sv[0]:
        # Coplanar LEDs: the planar pose ambiguity (a flip about the plane) often leaves the right pose out
        # of SQPnP's candidates; IPPE returns both planar solutions, and the choice below picks one.
        try:
            _, rv2, tv2, _ = cv2.solvePnPGeneric(obj.reshape(-1, 1, 3), img.reshape(-1, 1, 2), cam.K,
                                                 cam.dist_array, flags=cv2.SOLVEPNP_IPPE)
            rvecs += list(rv2)
            tvecs += list(tv2)
        except cv2.error:
            pass
    best, best_score, best_err = None, np.inf, np.nan
    for rv, tv in zip(rvecs, tvecs):
        proj, _ = cv2.projectPoints(obj, rv, tv, cam.K, cam.dist_array)
        err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, axis=1))))
        T = invert(make_transform(cv2.Rodrigues(rv)[0], tv.ravel()))
        score = err
        if prev_T_world_cam is not None and continuity_weight_px_per_m > 0:
            score += continuity_weight_px_per_m * float(np.linalg.norm(T[:3, 3] - prev_T_world_cam[:3, 3]))
        if score < best_score:
            best, best_score, best_err = T, score, err
    return PoseResult(True, "", best, best_err, len(use), len(rvecs))
