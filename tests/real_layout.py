"""A sequence rewritten into the real E-VLC release's layout and its quirks (shared by the tests)."""

import shutil

import h5py
import numpy as np

from evlc_sim.io.sequence import Sequence


def _events(src):
    with Sequence.open(src) as s:
        return s.events.read(0, s.events.n_events), s.triggers


def make_real(src, dst, *, t_dtype="float64", xy_dtype="int32", p_dtype="bool", swap_xy=False,
              frame_offset=33441, pose="inverted_R_T", raw=False, bad_xy=0, backwards=0, keep_calibration=False,
              drop_annotation=False):
    """Rewrite the synthetic sequence ``src`` into ``dst`` the way the real release could look."""
    ev, (trig_t, trig_k) = _events(src)
    ev = ev.copy()
    dst.mkdir(parents=True)
    (dst / "prophesee0").mkdir()
    if backwards:
        idx = np.linspace(len(ev) // 10, len(ev) - 10, backwards).astype(int)
        ev["t"][idx] -= 700  # mis-stamped 0.7 ms early
    if raw:
        from evlc_sim.io.raw import RawWriter

        with RawWriter(dst / "prophesee0" / "recording_2025-02-20.raw", triggers=(trig_t, trig_k)) as w:
            w.append(ev)
    else:
        with h5py.File(dst / "prophesee0" / "events.hdf5", "w") as h:
            x = ev["x"].astype(xy_dtype)
            y = ev["y"].astype(xy_dtype)
            if bad_xy:
                x[:bad_xy] = 5000
            for k, v in (("x", y if swap_xy else x), ("y", x if swap_xy else y), ("t", ev["t"].astype(t_dtype)),
                         ("p", ev["p"].astype(p_dtype))):
                h.create_dataset(f"raw_events/{k}", data=v, maxshape=(None,), compression="gzip")
            h["trigger/t"] = trig_t.astype(t_dtype)
            h["trigger/type"] = trig_k.astype(np.int64)
    shutil.copytree(src / "references", dst / "references")
    if keep_calibration:
        shutil.copy(src / "calibration.yaml", dst / "calibration.yaml")
    # Annotations with a CVAT task offset and no start_frame.
    if not drop_annotation:
        text = (src / "annotation.yaml").read_text()
        import re

        text = re.sub(r'frame="(\d+)"', lambda m: f'frame="{int(m.group(1)) + frame_offset}"', text)
        text = re.sub(r"<start_frame>0</start_frame>", "", text)
        (dst / "annotation.yaml").write_text(text)
    with np.load(src / "gt_pose.npz") as z:
        t_us, T = z["t_us"], z["T_world_body"]
    if pose == "inverted_R_T":  # body-from-world as R and T, times in float seconds
        Ti = np.linalg.inv(T)
        np.savez(dst / "pose_250220_121732.npz", R=Ti[:, :3, :3], T=Ti[:, :3, 3], timestamps=t_us / 1e6)
    elif pose == "matrices":
        np.savez(dst / "pose.npz", poses=T, t=t_us)
    elif pose == "mm":  # millimetres, integer microsecond stamps under another key
        Tm = T.copy()
        Tm[:, :3, 3] *= 1000
        np.savez(dst / "pose.npz", T_world_body=Tm, timestamps_us=t_us)
    elif pose == "bad":
        np.savez(dst / "pose.npz", something=np.zeros(3))
    return ev
