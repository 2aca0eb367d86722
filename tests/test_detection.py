"""LED detection on synthetic decode sets: blobs, glare streaks, reflections, neighbours, bit errors."""

import numpy as np
import pytest

from evlc_sim.pipeline.detection import DetectionConfig, detect_leds


def blob(rng, u, v, led, n=400, sigma=1.2):
    """Decodes of one LED: pixels around (u, v), more decodes near the centre."""
    x = np.round(rng.normal(u, sigma, n)).astype(np.int64)
    y = np.round(rng.normal(v, sigma, n)).astype(np.int64)
    return x, y, np.full(n, led)


def cat(*parts):
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


def test_centre_of_a_round_blob_is_sub_pixel():
    rng = np.random.default_rng(0)
    obs = detect_leds(*blob(rng, 300.3, 200.7, 7))
    assert len(obs) == 1 and obs[0].led_id == 7
    assert abs(obs[0].u - 300.3) < 0.15 and abs(obs[0].v - 200.7) < 0.15
    assert obs[0].n_clusters == 1 and obs[0].confidence > 0.95


def test_glare_streak_does_not_drag_the_centre():
    rng = np.random.default_rng(1)
    core = blob(rng, 500.0, 300.0, 3)
    # a one-sided streak of 60 pixels to the right, each decoding a few times
    sx = np.repeat(np.arange(503, 563), 3)
    streak = (sx, np.full(len(sx), 300), np.full(len(sx), 3))
    x, y, ids = cat(core, streak)
    naive = x.mean()
    obs = detect_leds(x, y, ids)
    assert naive > 503  # a plain centroid is dragged by more than 3 px
    assert abs(obs[0].u - 500.0) < 0.3 and abs(obs[0].v - 300.0) < 0.3


def test_reflection_with_the_same_id_is_a_second_cluster():
    rng = np.random.default_rng(2)
    x, y, ids = cat(blob(rng, 400.0, 100.0, 9), blob(rng, 420.0, 400.0, 9, n=120))
    obs = detect_leds(x, y, ids)
    assert len(obs) == 1 and obs[0].n_clusters == 2
    assert abs(obs[0].u - 400.0) < 0.3 and abs(obs[0].v - 100.0) < 0.3
    assert 0.6 < obs[0].confidence < 0.9


def test_two_leds_close_together_stay_apart():
    rng = np.random.default_rng(3)
    x, y, ids = cat(blob(rng, 600.0, 350.0, 1, sigma=0.8), blob(rng, 605.0, 350.0, 2, sigma=0.8))
    obs = {o.led_id: o for o in detect_leds(x, y, ids)}
    assert set(obs) == {1, 2}
    assert abs(obs[1].u - 600.0) < 0.3 and abs(obs[2].u - 605.0) < 0.3


def test_bit_errors_on_top_of_an_led_are_voted_out_and_unknown_ids_dropped():
    rng = np.random.default_rng(4)
    good = blob(rng, 700.0, 500.0, 11)
    wrong = blob(rng, 700.0, 500.0, 11 ^ 4, n=30)  # a bit flip decoded at the same pixels
    far_unknown = blob(rng, 100.0, 100.0, 999, n=200)
    x, y, ids = cat(good, wrong, far_unknown)
    obs = detect_leds(x, y, ids, known_ids={11, 11 ^ 4})
    assert [o.led_id for o in obs] == [11]
    assert detect_leds(x[:0], y[:0], ids[:0]) == []
    assert detect_leds(*far_unknown, known_ids={11}) == []


def test_min_decodes_rejects_single_spurious_decodes():
    x, y, ids = np.array([10, 500]), np.array([10, 500]), np.array([5, 6])
    assert detect_leds(x, y, ids, cfg=DetectionConfig(min_decodes=2)) == []
    assert len(detect_leds(x, y, ids)) == 2


@pytest.mark.kernel_reference
def test_clusters_match_a_brute_force_reference():
    from evlc_sim.pipeline.detection import _clusters

    rng = np.random.default_rng(5)
    for _ in range(20):
        n = int(rng.integers(1, 60))
        px, py = rng.integers(0, 40, n).astype(float), rng.integers(0, 40, n).astype(float)
        lab = _clusters(px, py, 4.0)
        # reference: flood fill over the full distance matrix
        d2 = (px[:, None] - px[None]) ** 2 + (py[:, None] - py[None]) ** 2
        ref = -np.ones(n, int)
        for s in range(n):
            if ref[s] >= 0:
                continue
            stack, ref[s] = [s], s
            while stack:
                i = stack.pop()
                for j in np.flatnonzero((d2[i] <= 16.0) & (ref < 0)):
                    ref[j] = s
                    stack.append(j)
        same = lab[:, None] == lab[None]
        assert np.array_equal(same, ref[:, None] == ref[None])
