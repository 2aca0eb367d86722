"""Scoring against bit-level ground truth, checked on hand-made detections with known scores."""

import numpy as np
import pytest

from evlc_sim import Sequence
from evlc_sim.pipeline.decoders import Detections, Symbols, load_decoder
from evlc_sim.pipeline.scoring import GroundTruth, ScoringConfig, run_decoder, score_detections, score_symbols


@pytest.fixture(scope="module")
def gt(wall_sequence):
    with Sequence.open(wall_sequence) as seq:
        yield GroundTruth(seq)


def _at_words(gt, delay_us=10, id_of=lambda led: led):
    """One detection per word in view, ``delay_us`` after its end, at its box centre."""
    t, x, y, ids = [], [], [], []
    for led, w in gt.leds.items():
        for te, iv in zip(w.t_end_us, w.in_view):
            if not iv:
                continue
            k = int(gt.nearest_trigger(np.array([te]))[0])
            b_id, boxes = gt.boxes_at(k)
            b = boxes[list(b_id).index(led)]
            t.append(int(np.ceil(te + delay_us)))
            x.append(int((b[0] + b[2]) / 2))
            y.append(int((b[1] + b[3]) / 2))
            ids.append(id_of(led))
    return Detections(t, x, y, ids)


def _expected_dr(gt, det, lookback_us=25_000):
    """The paper's DR computed directly: boxes with a detection of their LED in the look-back."""
    hit = tot = 0
    for k, t_k in enumerate(gt.on_us):
        for led in gt.boxes_at(k)[0]:
            tot += 1
            m = (det.led_id == led) & (det.t_us > t_k - lookback_us) & (det.t_us <= t_k)
            hit += bool(m.any())
    return hit / tot


def test_ground_truth_words_match_the_protocol(gt):
    assert len(gt.leds) == 4 and gt.protocol.num_bits == 16
    for w in gt.leds.values():
        assert len(w.t_end_us) >= 8 and w.in_view.all()
        # a 16-bit word lasts 36p..52p; its end is one start interval (4p) after the next word's start
        d = w.t_end_us - w.t_start_us
        assert np.all((d >= 40 * 200 - 5) & (d <= 56 * 200 + 5))
        assert np.all(w.lit_pixels > 0)


def test_right_id_everywhere_scores_perfectly(gt):
    det = _at_words(gt)
    s = score_detections(gt, det)["summary"]
    assert s["word_rate"] == 1.0 and s["words_decoded"] == s["words_in_view"] > 30
    assert 10 <= s["latency_us"]["median"] < 11
    assert s["id_error_rate"] == 0.0 and s["word_wrong_id_rate"] == 0.0
    assert s["false_detections"] == 0 and s["false_per_s"] == 0.0
    assert s["pixels_per_word"] == 1.0
    assert s["detection_rate"] == pytest.approx(_expected_dr(gt, det))
    assert s["ber"] is None  # no symbols exposed


def test_nothing_reported_scores_zero(gt):
    s = score_detections(gt, Detections.empty())["summary"]
    assert s["word_rate"] == 0.0 and s["words_in_view"] > 30
    assert s["detection_rate"] == 0.0
    assert s["id_error_rate"] is None and s["latency_us"]["median"] is None
    assert s["false_per_s"] == 0.0 and s["frames_with_pose"] == 0


def test_wrong_id_is_an_id_error_not_a_detection(gt):
    bad = max(gt.leds) + 1
    s = score_detections(gt, _at_words(gt, id_of=lambda led: bad))["summary"]
    assert s["word_rate"] == 0.0 and s["detection_rate"] == 0.0
    assert s["id_error_rate"] == 1.0 and s["word_wrong_id_rate"] == 1.0
    assert s["false_detections"] == 0


def test_detections_away_from_leds_are_false(gt):
    det = Detections(np.linspace(1000, 140_000, 30).astype(np.int64), np.zeros(30), np.zeros(30), np.full(30, 7))
    s = score_detections(gt, det)["summary"]
    assert s["false_detections"] == 30
    assert s["false_per_s"] == pytest.approx(30 / 0.15)
    assert s["id_errors"] == 0 and s["word_rate"] == 0.0


def _gt_symbols(gt, corrupt_every=0):
    t, x, y, sym = [], [], [], []
    for led, w in gt.leds.items():
        for j in range(1, len(w.t_rise_us)):
            k = int(gt.nearest_trigger(np.array([w.t_rise_us[j]]))[0])
            if k < 0:
                continue
            b_id, boxes = gt.boxes_at(k)
            if led not in b_id:
                continue
            b = boxes[list(b_id).index(led)]
            s = int(w.symbol[j - 1])
            if corrupt_every and j % corrupt_every == 0 and s <= 1:
                s = 1 - s
            t.append(int(w.t_rise_us[j] + 50)), x.append(int(b[0] + 1)), y.append(int(b[1] + 1)), sym.append(s)
    return Symbols(t, x, y, sym)


def test_bit_error_rate_of_a_symbol_stream(gt):
    exact = score_symbols(gt, _gt_symbols(gt))
    assert exact["symbols"] > 300 and exact["ber"] == 0.0 and exact["symbol_error_rate"] == 0.0
    half = score_symbols(gt, _gt_symbols(gt, corrupt_every=2))
    assert half["ber"] == pytest.approx(0.5, abs=0.05)
    assert score_symbols(gt, None)["ber"] is None


def test_builtin_decoder_decodes_every_word_of_a_clean_sequence(wall_sequence, gt):
    with Sequence.open(wall_sequence) as seq:
        det, wall = run_decoder(seq, load_decoder("timemap"), gt.protocol)
    res = score_detections(gt, det, ScoringConfig(warmup_us=30_000, words=True))
    s = res["summary"]
    assert s["word_rate"] == 1.0 and s["id_error_rate"] == 0.0 and s["detection_rate"] == 1.0
    assert 30 < s["latency_us"]["median"] < 200  # the sensor's latency
    assert s["ber"] is not None and s["ber"] < 0.05
    assert s["error_m"]["median"] < 0.1
    assert len(res["words"]) == sum(len(w.t_end_us) for w in gt.leds.values())
    assert set(res["per_led"]) == {str(i) for i in gt.leds}
