"""The annotation rule: an LED gets a box only when its brightest pixel changes by the sensor's ON threshold."""

from __future__ import annotations

import numpy as np
import pytest

from evlc_sim import SequenceGenerator, resolve_config


def _run(sensitivity: str, cd: float):
    cfg = resolve_config("static", sensitivity, 1200.0, 0.05, 0,
                         overrides=["frame_camera.enabled=false", "scene.backend=analytic",
                                    f"optics.luminous_intensity_cd={cd}"])
    with SequenceGenerator(cfg) as gen:
        scene = gen.schedule.scene_lux
        (pix, led, w), _ = gen.geometry.footprints(0.0, scene, cfg.optics.box_cutoff_log)
        peak = np.log1p(w / scene[pix])
        while not gen.done:
            gen.step()
        ann = gen.annotations()
    return cfg, peak, led, ann


@pytest.mark.parametrize("sensitivity", ["medium", "high"])
def test_a_box_needs_an_led_bright_enough_to_fire(sensitivity):
    """1.48 mcd at 3 m lifts its brightest pixel by about 0.235 in log intensity: between High's ON threshold
    (0.214) and Medium's (0.253). High annotates the four LEDs at every trigger, Medium none; the boxes still
    span every pixel changed by ``box_cutoff_log``."""
    cfg, peak, led, ann = _run(sensitivity, 1.48e-3)
    assert np.unique(led).size == 4  # the LEDs light pixels above box_cutoff_log in both cases
    assert 0.214 < peak.max() < 0.253
    fires = peak.max() >= cfg.sensor.theta_on_log
    assert fires == (sensitivity == "high")
    n_trig = 6  # 120 Hz ON triggers in 0.05 s
    assert len(ann) == (4 * n_trig if fires else 0)
