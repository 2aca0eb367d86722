"""Image speed of the rotation's LEDs against the speed at which Prophesee's per-pixel rule can still decode them.

For a scenario (default the rotation), samples the camera pose every 5 ms (poses 1 ms apart for the speed)
and reports, over the LEDs in view, the image speed (px/ms, event camera) against each LED's decodable speed
(:func:`evlc_sim.sim.emission.decodable_speed_px_ms`: its PSF core, ``trajectory.look_core_log`` over half
the scene's 1200 lux, crossed in 1.5 longest words, as the dynamic walk's planner uses it). No events are
synthesised, so a run takes seconds: the cheap check before ``python -m evaluate.annotations_check``.

Run ``python -m evaluate.rotation_led_speeds [--sensitivity medium] [--duration 1] [--seed 7]
[--set KEY=VALUE ...]`` (docs/results.md, "Rotation: decodes against frame loss (branch rot7)").
"""

from __future__ import annotations

import argparse

import numpy as np

from evaluate._report import run_main


def led_speeds(scenario: str, sensitivity: str, duration_s: float, seed: int,
               overrides: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Image speeds and decodable speeds (px/ms) of the LEDs in view, every 5 ms.

    Args:
        scenario, sensitivity, duration_s, seed: the sequence (1200 lux).
        overrides: config overrides (``KEY=VALUE``).

    Returns:
        (speed, limit): one entry per LED in view per sample.
    """
    from evlc_sim import SequenceGenerator, resolve_config
    from evlc_sim.scene.trajectory import camera_pose
    from evlc_sim.sim.emission import image_leds
    from evlc_sim.synth.leds import decodable_px_ms

    cfg = resolve_config(scenario, sensitivity, 1200.0, duration_s, seed,
                         overrides=["frame_camera.enabled=false", *overrides])
    with SequenceGenerator(cfg) as gen:
        cam, traj = gen.calibration.event, gen.trajectory
        pos = np.array([led.position for led in gen.scene.leds])
        nrm = np.array([led.normal for led in gen.scene.leds])
    t_us = np.arange(0.0, duration_s * 1e6, 5000.0)
    speed, limit = [], []
    for a, b in zip(camera_pose(traj, t_us, cam.body_from_cam), camera_pose(traj, t_us + 1000.0, cam.body_from_cam)):
        ia, ib = image_leds(pos, nrm, a, cam, cfg.optics), image_leds(pos, nrm, b, cam, cfg.optics)
        ok = ia.visible & ib.visible
        speed.append(np.linalg.norm(ib.uv - ia.uv, axis=1)[ok])
        limit.append(decodable_px_ms(ia, cfg)[ok])
    return np.concatenate(speed), np.concatenate(limit)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.rotation_led_speeds", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="rotation")
    ap.add_argument("--sensitivity", default="medium", choices=["low", "medium", "high"])
    ap.add_argument("--duration", type=float, default=1.0, metavar="S")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override (repeatable)")
    a = ap.parse_args(argv)
    speed, limit = led_speeds(a.scenario, a.sensitivity, a.duration, a.seed, a.set)
    print(f"samples {len(speed)}; image speed p10/50/90 [px/ms] "
          + " / ".join(f"{v:.3f}" for v in np.percentile(speed, [10, 50, 90]))
          + "; decodable p10/50/90 " + " / ".join(f"{v:.3f}" for v in np.percentile(limit, [10, 50, 90]))
          + f"; share under its own limit {np.mean(speed < limit):.3f}")
    return 0


if __name__ == "__main__":
    run_main(main, "evaluate.rotation_led_speeds")
