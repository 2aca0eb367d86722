"""evaluate.sensor_effects: the measured noise curve follows the model; the mis-stamp trace is consistent."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repo root, for `evaluate`

from evaluate.sensor_effects import FRAME_H, FRAME_W, N_BANDS, measure_noise_vs_lux, misstamp_trace  # noqa: E402


def test_measured_noise_curve_follows_the_model():
    dur = 2.0
    r = measure_noise_vs_lux("medium", dur)
    px = FRAME_W * FRAME_H / N_BANDS * dur
    for key in ("on", "off"):
        model = np.array(r[f"model_{key}_hz"]) * px
        got = np.array(r[f"measured_{key}_hz"]) * px
        assert np.all(np.abs(got - model) <= 5 * np.sqrt(model) + 3), key
    assert np.all(np.diff(r["model_off_hz"]) < 0) and r["lux"] == sorted(r["lux"])


def test_misstamp_trace_is_consistent():
    ms = misstamp_trace(0, prob=0.2, duration_s=0.03)
    assert ms["misstamped"] > 0 and ms["spans"]
    # Bursts here are much shorter than 4096 us, so every event of a span is stamped below the running max.
    assert ms["n_backwards"] == ms["misstamped"]
