"""The incremental Localizer: fed in uneven windows it gives localize_sequence's per-frame results."""

import numpy as np
import pytest

from evlc_sim import EvlcError, Localizer, Sequence, localize_sequence
from evlc_sim.pipeline.localize import LocalizeConfig, decoder_config_for, frame_record
from evlc_sim.pipeline.localizer import LocalizerSetup, MotionWindows


@pytest.fixture(scope="module")
def rotating_sequence(tmp_path_factory):
    """A short hand-held rotation (the baseline finds no pose on it, CMax does)."""
    from evaluate.moving import write_moving_sequence

    out = tmp_path_factory.mktemp("loc") / "rot"
    write_moving_sequence(out, "rotation", "low", 1200, 0.2, 3)
    return out


def _without_timing(rec):
    if isinstance(rec, dict):
        return {k: _without_timing(v) for k, v in rec.items() if k != "wall_ms"}
    return rec


def _drive_unevenly(seq, cfg, seed):
    """Feed the sequence in random index cuts (ties at one microsecond split too) and ask at every ON
    trigger as soon as the Localizer can answer; returns the frame records and the boxes hit."""
    loc = Localizer.for_sequence(seq, cfg)
    ends = np.array(loc.setup.windows.ends_us)
    on = seq.on_triggers_us
    frame_set = {int(t) for t in seq.frame_times_us}
    ann = seq.annotations
    ev_file = seq.events
    rng = np.random.default_rng(seed)
    frames, hit, k_on = [], 0, 0
    i = ev_file.index_at(loc.setup.windows.t_start_us)
    while k_on < len(on):
        n = int(rng.choice([1, 7, 300, 4000, 30000, 120000]))
        chunk = ev_file.read(i, min(i + n, ev_file.n_events))
        i += len(chunk)
        if i >= ev_file.n_events:
            loc.feed(chunk, int(ends[-1]) if len(chunk) == 0 else max(int(chunk["t"][-1]), int(ends[-1])))
        elif rng.random() < 0.3 and len(chunk) and int(ev_file.read(i, i + 1)["t"][0]) > int(chunk["t"][-1]):
            loc.feed(chunk, int(ev_file.read(i, i + 1)["t"][0]) - 1)  # the window's end, given explicitly
        else:
            loc.feed(chunk)
        while k_on < len(on):
            t_k = int(on[k_on])
            ready = t_k if cfg.method == "baseline" else int(ends[np.searchsorted(ends, t_k)])
            if ready > loc.t_fed_us:
                break
            decodes = loc.decodes_at(t_k)
            sel = np.flatnonzero(ann.frame == k_on)
            hit += int(decodes.box_hits(ann.box[sel], ann.led_id[sel]).sum())
            if t_k in frame_set:
                gt = seq.gt_camera_pose(np.array([t_k]))[0][:3, 3]
                frames.append(frame_record(loc.estimate(t_k), gt))
            k_on += 1
    return frames, hit, loc


@pytest.mark.parametrize("which,method,warp", [("static", "baseline", "auto"), ("rotating", "baseline", "auto"),
                                              ("rotating", "cmax", "rotation"), ("rotating", "cmax", "flow")])
def test_uneven_windows_give_localize_sequence_frames(static_sequence, rotating_sequence, which, method, warp):
    path = static_sequence if which == "static" else rotating_sequence
    with Sequence.open(path) as seq:
        # a narrow canvas margin: CMax re-anchors the canvas (and moves the decodes) every few windows
        cfg = LocalizeConfig(decoder=decoder_config_for(seq), method=method, warp=warp, canvas_margin_px=24)
        ref = localize_sequence(seq, cfg)
        frames, hit, loc = _drive_unevenly(seq, cfg, seed=len(which) + len(warp))
    s = ref["summary"]
    assert len(frames) == s["frames"] > 0 and s["annotation_boxes_detected"] > 0
    # The poses are exercised: on the static sequence and with CMax on the rotating one (the uncompensated
    # baseline on the rotating one finds a pose in few frames or none: 1 with the defocused LED blobs, 0 in focus).
    assert s["frames_with_pose"] > 0 or (which == "rotating" and method == "baseline")
    assert [_without_timing(f) for f in frames] == [_without_timing(f) for f in ref["frames"]]
    assert hit == s["annotation_boxes_detected"]
    if method == "cmax":
        assert loc.stats.windows >= len(frames) and all("motion" in f for f in frames)


def test_motion_windows_as_fed_match_explicit_ends(rotating_sequence):
    """One feed per frame interval with no window ends given is the same as the frame intervals given."""
    with Sequence.open(rotating_sequence) as seq:
        cfg = LocalizeConfig(decoder=decoder_config_for(seq), method="cmax", warp="rotation", canvas_margin_px=24)
        ref = Localizer.for_sequence(seq, cfg)
        w = ref.setup.windows
        fed = Localizer(LocalizerSetup(seq.calibration.event, seq.led_map, MotionWindows(w.t_start_us), "rotation"),
                        cfg)
        i0 = seq.events.index_at(w.t_start_us)
        for t_b in w.ends_us:
            i1 = seq.events.index_at(t_b + 1)
            ev = seq.events.read(i0, i1)
            i0 = i1
            a, b = [], []
            for loc, out in ((ref, a), (fed, b)):
                loc.feed(ev, t_b)
                est = loc.estimate(t_b)
                out.append((est.ok, None if est.position is None else est.position.tolist(),
                            [(o.led_id, o.u, o.v) for o in est.leds], est.motion.theta.tolist()))
            assert a == b
    assert ref.stats.windows == fed.stats.windows == len(w.ends_us)


def test_localizer_refuses_times_it_cannot_answer(static_sequence):
    with Sequence.open(static_sequence) as seq:
        cfg = LocalizeConfig(decoder=decoder_config_for(seq), method="cmax", warp="flow")
        loc = Localizer.for_sequence(seq, cfg)
        w = loc.setup.windows
        ev = seq.events.read(seq.events.index_at(w.t_start_us), seq.events.index_at(w.ends_us[4] + 1))
    t3, t4 = w.ends_us[3], w.ends_us[4]
    first, second = ev[ev["t"] <= t3], ev[ev["t"] > t3]
    loc.feed(first, t3)
    with pytest.raises(EvlcError, match="fed only through"):
        loc.estimate(t3 + 1)
    est = loc.estimate(t3)
    assert est.t_us == t3 and len(est.leds) == 4 and est.ok and est.motion is not None
    with pytest.raises(EvlcError, match="sorted"):
        loc.feed(second[::-1].copy())
    half = second[: len(second) // 2]
    loc.feed(half)  # the motion window is not complete: CMax cannot answer inside it yet
    with pytest.raises(EvlcError, match="whole window"):
        loc.estimate(loc.t_fed_us)
    with pytest.raises(EvlcError, match="come after"):
        loc.feed(first[-5:])
    loc.feed(second[len(half):], t4)
    assert loc.estimate(t4).ok
    with pytest.raises(EvlcError, match="go back"):
        loc.estimate(t3)
    with pytest.raises(EvlcError, match="dtype"):
        loc.feed(np.zeros(3, [("t", np.int64)]))


def test_localizer_results_are_frozen_and_read_only(static_sequence):
    with Sequence.open(static_sequence) as seq:
        loc = Localizer.for_sequence(seq)
        t = int(seq.frame_times_us[2])
        loc.feed(seq.events.read(0, seq.events.index_at(t + 1)), t)
        gt = seq.gt_camera_pose(np.array([t]))[0][:3, 3]
        led_ids = set(seq.led_map)
    dec = loc.decodes_at(t)
    assert len(dec.led_id) > 0 and set(dec.led_id.tolist()) <= led_ids
    with pytest.raises(ValueError):
        dec.x_px[0] = 0.0
    est = loc.estimate(t)
    assert est.ok and est.motion is None and est.n_leds_used == 4 and est.wall_ms >= 0
    assert est.T_world_cam.shape == (4, 4) and np.allclose(est.position, gt, atol=0.05)
    with pytest.raises(ValueError):
        est.T_world_cam[0, 3] = 1.0  # the pose prior is not writable through the result
    with pytest.raises(AttributeError):
        est.t_us = 0  # type: ignore[misc]


def test_motion_windows_after_the_given_ends():
    w = MotionWindows(100, (199, 299), period_us=50)
    assert [w.end_after(t) for t in (99, 199, 250, 299, 349, 360)] == [199, 299, 299, 349, 399, 399]
    assert MotionWindows(100).end_after(500) is None
    with pytest.raises(EvlcError, match="increase"):
        MotionWindows(100, (300, 200))
    with pytest.raises(EvlcError, match="warp"):
        from evlc_sim.calibration import default_calibration

        Localizer(LocalizerSetup(default_calibration().event, {}, MotionWindows(0)),
                  LocalizeConfig(method="cmax", warp="auto"))
