"""LED centres of the CMax pipeline: from the motion-compensated events, not the decodes that trail a moving blob."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evlc_sim import Localizer, Sequence
from evlc_sim.geometry import invert
from evlc_sim.pipeline.detection import DetectionConfig, LedObservation, refine_centres
from evlc_sim.pipeline.localize import LocalizeConfig, _intervals, decoder_config_for


def _blob(h: int, w: int, u: float, v: float, sigma: float, peak: float) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:w]
    return np.round(peak * np.exp(-((xx - u) ** 2 + (yy - v) ** 2) / (2 * sigma**2))).astype(np.int64)


@settings(max_examples=60, deadline=None)
@given(u=st.floats(8.0, 32.0), v=st.floats(8.0, 32.0), sigma=st.floats(0.8, 2.0),
       du=st.floats(-2.0, 2.0), dv=st.floats(-2.0, 2.0))
def test_the_centre_moves_onto_a_symmetric_blob(u, v, sigma, du, dv):
    counts = _blob(40, 40, u, v, sigma, 400.0)
    obs = [LedObservation(7, u + du, v + dv, 10, 50, 1.0)]
    (out,) = refine_centres(obs, counts, DetectionConfig())
    assert out.led_id == 7 and out.n_decodes == 50
    assert abs(out.u - u) < 0.1 and abs(out.v - v) < 0.1


def test_too_few_events_or_the_image_edge_keep_the_decode_centre():
    counts = _blob(40, 40, 20.0, 20.0, 1.0, 3.0)  # a handful of events
    obs = [LedObservation(1, 21.0, 20.0, 3, 5, 1.0), LedObservation(2, -30.0, 5.0, 3, 5, 1.0)]
    a, b = refine_centres(obs, counts, DetectionConfig(), min_events=1000)
    assert (a.u, a.v) == (21.0, 20.0) and (b.u, b.v) == (-30.0, 5.0)
    edge = refine_centres([LedObservation(3, 0.0, 0.0, 1, 1, 1.0)], _blob(40, 40, 1.0, 1.0, 1.0, 400.0))
    assert np.hypot(edge[0].u - 1.0, edge[0].v - 1.0) < 1.0


@pytest.fixture(scope="module")
def turning_sequence(tmp_path_factory):
    """The wall's four LEDs while the camera turns (Medium, so LED edges give bursts; no error budget)."""
    from evlc_sim.synth.moving import write_moving_sequence

    out = tmp_path_factory.mktemp("centres") / "turn"
    write_moving_sequence(out, "rotation", "medium", 1200, 0.25, 3, config_overrides=["errors.profile=ideal"])
    return out


def _centre_errors(seq: Sequence, centres: str) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) CMax LED centre minus the GT projection at every frame, and (K, 2) the LED's image velocity."""
    cfg = LocalizeConfig(decoder=decoder_config_for(seq), method="cmax", warp="rotation", centres=centres)
    loc = Localizer.for_sequence(seq, cfg)
    cam, leds = seq.calibration.event, seq.led_map
    frames = [int(t) for t in seq.frame_times_us]
    k, err, vel = 0, [], []

    def project(T, X):
        return cam.project((invert(T) @ np.r_[X, 1.0])[:3][None])[0]

    for t_b, ev in _intervals(seq, loc, cfg.read_block_events):
        loc.feed(ev, t_b, copy=False)
        while k < len(frames) and frames[k] <= t_b:
            t = frames[k]
            k += 1
            T = seq.gt_camera_pose(np.array([t, t - 1000, t + 1000], np.float64))
            for o in loc.estimate(t).leds:
                X = leds[o.led_id]
                err.append(np.array([o.u, o.v]) - project(T[0], X))
                vel.append((project(T[2], X) - project(T[1], X)) / 2.0)
        loc.advance(t_b)
    return np.array(err), np.array(vel)


def test_event_centres_do_not_trail_a_moving_led(turning_sequence):
    with Sequence.open(turning_sequence) as seq:
        e_dec, v = _centre_errors(seq, "decodes")
        e_ev, _ = _centre_errors(seq, "events")
    assert len(e_dec) >= 12 and len(e_ev) == len(e_dec)
    speed = np.linalg.norm(v, axis=1)
    moving = speed > 0.1  # px/ms
    assert moving.sum() >= 8

    def trail(e):  # mean error along the motion, px
        return float(np.mean((e[moving] * v[moving]).sum(1) / speed[moving]))

    assert trail(e_dec) < -0.3  # the decodes trail the blob
    assert abs(trail(e_ev)) < 0.5 * abs(trail(e_dec))
    assert np.sqrt((e_ev**2).sum(1).mean()) < np.sqrt((e_dec**2).sum(1).mean())
