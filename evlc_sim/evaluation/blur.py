"""Frame blur against event rate: where ArUco loses the board, and what that image motion costs in events.

The paper's Table 4 (rotation, 1200 lx) has the ArUco frames find a pose in 374-1038 frames where the
events find one in 2871-4185, "due to motion blur in the frames"; its dataset table has the same rotation
sequences at 5.44 (Medium) and 8.06 Mev/s (High). Both numbers are set by one quantity, the speed of the
boards' image: the frames lose the board when the blur during the exposure, ``speed x exposure``, reaches
about the size of a marker cell, and the boards' edges fire events in proportion to the same speed. This
module measures both ends on the rotation scenario:

* :func:`aruco_against_blur`: frames of the generator's frame camera at poses of the rotation, each blurred
  by a pan / tilt of the camera about its centre of a chosen blur length (pixels at the image centre, over
  the frame's own exposure), through the MPEG-4 round trip of ``basler0/frames.mp4``, then the ArUco
  baseline (:class:`evlc_sim.pipeline.aruco.ArucoBoardLocalizer`): frames with a pose per blur length;
* :func:`event_yield`: the scene events per second of a synthesised sequence against the mean image speed
  of the two boards' centres in the event camera, window by window (Mev/s per px/s);
* :func:`frames_lost_bound`: the most frames ArUco can lose when the events' mean rate is capped.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from collections.abc import Sequence as Seq
from pathlib import Path
from typing import Any

import numpy as np

#: The boards' sites (MJCF ``scenes/common/*_board.xml``) whose image speed :func:`event_yield` measures.
BOARD_SITES = ("aruco_center", "aprilgrid_center")


def aruco_against_blur(cfg, blur_px: Seq[float], n_poses: int = 6, seed: int = 0) -> list[dict[str, Any]]:
    """ArUco on frames of ``cfg``'s frame camera blurred by a camera pan / tilt of given blur lengths.

    The poses are ``n_poses`` frame-camera poses evenly spread over ``cfg``'s trajectory; at each the camera
    turns about its own x / y axes (direction drawn per pose from ``seed``, the same for every blur length) at
    ``blur_px / (f x exposure)`` rad/s, so that a point at the image centre smears by ``blur_px`` pixels during
    the frame's exposure (the camera's auto exposure on the still render). The frame camera's blur, noise
    and diffraction settings are ``cfg.frame_camera``'s; the frames of each blur length go through an MPEG-4
    file as the generator writes them.

    Args:
        cfg: a resolved :class:`evlc_sim.synth.config.SequenceConfig` of a rendered, moving scenario.
        blur_px: blur lengths (pixels at the image centre).
        n_poses: frames per blur length.
        seed: seed of the pan / tilt directions and the frames' noise.

    Returns:
        One dict per blur length: ``blur_px``, ``frames``, ``with_pose``, ``markers`` (list per frame),
        ``exposure_us`` (median), ``speed_px_s`` (image speed at the centre, median).
    """
    from ..pipeline.aruco import ArucoBoardLocalizer
    from ..scene.frame_camera import FrameCamera, FrameVideoWriter, read_frames
    from ..synth.generator import SequenceGenerator

    fc = dataclasses.replace(cfg.frame_camera, enabled=True)
    cfg = dataclasses.replace(cfg, frame_camera=dataclasses.replace(fc, enabled=False))
    rng = np.random.default_rng(seed)
    out = []
    with SequenceGenerator(cfg) as gen:
        calib = gen.calibration.frame
        r = gen.scene.renderer(calib, "frame_cam", render_scale=fc.render_scale)
        try:
            loc = ArucoBoardLocalizer(calib)
            times = np.linspace(0.05, 0.95, n_poses) * cfg.duration_s * 1e6
            poses = [gen.rig.frame_camera_pose(float(t)) for t in times]
            dirs = rng.uniform(0.0, 2.0 * np.pi, n_poses)
            exposures = [fc.exposure_for(float((cfg.lux * r.render(P).value).mean(dtype=np.float64)))
                         for P in poses]
            for b in blur_px:
                frames, speeds = [], []
                for k, (P, th, exp_us) in enumerate(zip(poses, dirs, exposures)):
                    w = float(b) / (calib.fx * exp_us * 1e-6)
                    twist = np.array([w * math.sin(th), w * math.cos(th), 0.0, 0.0, 0.0, 0.0])
                    cam = FrameCamera(r, cfg.lux, lambda t, P=P: P, lambda t, tw=twist: tw, fc,
                                      np.random.SeedSequence(1000 * seed + k), False)
                    frames.append(cam.frame(k, float(times[k])))
                    speeds.append(w * calib.fx)
                with tempfile.TemporaryDirectory() as tmp:
                    path = Path(tmp) / "frames.mp4"
                    wr = FrameVideoWriter(path, calib.width, calib.height, 40.0, fc.video_quality, fc.video_codec)
                    for f in frames:
                        wr.write(f)
                    wr.close()
                    back = read_frames(path)
                est = [loc.estimate(f) for f in back]
                out.append({"blur_px": float(b), "frames": len(est), "with_pose": sum(e.ok for e in est),
                            "markers": [int(e.n_markers) for e in est],
                            "exposure_us": float(np.median(exposures)), "speed_px_s": float(np.median(speeds))})
        finally:
            r.close()
    return out


def blur_at_loss(rows: list[dict[str, Any]], fraction: float = 0.5) -> float | None:
    """The smallest blur length (pixels) of :func:`aruco_against_blur` rows at which at most ``fraction`` of
    the frames have a pose (``None`` if none)."""
    for r in sorted(rows, key=lambda r: r["blur_px"]):
        if r["frames"] and r["with_pose"] <= fraction * r["frames"]:
            return float(r["blur_px"])
    return None


def event_yield(cfg) -> dict[str, Any]:
    """Scene events of a synthesised sequence against the image speed of the boards (window by window).

    Args:
        cfg: a resolved :class:`evlc_sim.synth.config.SequenceConfig` whose scene has the
            :data:`BOARD_SITES` (frames are not needed: turn ``frame_camera.enabled`` off to save time).

    Returns:
        ``total_mev_s``, ``led_mev_s``, ``scene_mev_s`` (rates over the sequence), ``speed_px_s_median`` and
        ``speed_px_s_mean`` (the boards' centres' mean image speed in the event camera, per window, sampled
        at 6 times in each), ``yield_mev_per_px_s`` (scene Mev/s per px/s: the scene events over the
        sequence divided by its mean speed), ``windows``.
    """
    from ..events import SOURCE_SCENE
    from ..geometry import invert
    from ..synth.generator import SequenceGenerator

    n_total = n_led = n_scene = 0
    speeds, dts = [], []
    with SequenceGenerator(cfg) as gen:
        cam = gen.calibration.event
        pts = np.array([gen.scene.site_pose(s)[:3, 3] for s in BOARD_SITES])

        def project(t_us: float) -> np.ndarray:
            T = invert(gen.rig.camera_pose(t_us))
            p = pts @ T[:3, :3].T + T[:3, 3]
            return np.stack([cam.fx * p[:, 0] / p[:, 2], cam.fy * p[:, 1] / p[:, 2]], axis=1)

        while not gen.done:
            t0 = gen.t_us
            src = gen.step().source
            t1 = gen.t_us
            n_total += len(src)
            n_led += int((src >= 0).sum())
            n_scene += int((src == SOURCE_SCENE).sum())
            v = [np.linalg.norm(project(t + 500.0) - project(t - 500.0), axis=1).mean() / 1e-3
                 for t in np.linspace(t0, t1, 6)]
            speeds.append(float(np.mean(v)))
            dts.append((t1 - t0) * 1e-6)
    d = float(np.sum(dts))
    sp = np.asarray(speeds)
    mean_speed = float(np.sum(sp * np.asarray(dts)) / d)
    return {"total_mev_s": n_total / d / 1e6, "led_mev_s": n_led / d / 1e6, "scene_mev_s": n_scene / d / 1e6,
            "speed_px_s_median": float(np.median(sp)), "speed_px_s_mean": mean_speed,
            "yield_mev_per_px_s": n_scene / d / 1e6 / mean_speed if mean_speed > 0 else float("nan"),
            "windows": len(sp), "duration_s": d}


def frames_lost_bound(yield_mev_per_px_s: float, led_mev_s: float, cap_mev_s: float, loss_blur_px: float,
                      exposure_s: float) -> float:
    """The largest fraction of frames ArUco can lose to blur while the mean event rate stays under a cap.

    A frame is lost when the boards' image moves at least ``loss_blur_px / exposure_s`` px/s during it; the
    scene then fires at least ``yield x`` that speed. With the LEDs' rate on top and nothing from the other
    frames (a lower bound on the cost), a fraction ``p`` of lost frames costs ``led + p x yield x speed``.

    Returns:
        ``p`` in [0, 1].
    """
    cost = yield_mev_per_px_s * loss_blur_px / exposure_s
    room = max(cap_mev_s - led_mev_s, 0.0)
    return 1.0 if cost <= 0 else float(min(1.0, room / cost))
