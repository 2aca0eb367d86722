"""The sequence writer: a generator's windows and ground truth into the E-VLC folder layout.

Everything is built under a temporary folder name and renamed when complete (:func:`atomic_dir`).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .. import __version__
from ..calibration import Calibration
from ..config import to_dict, write_yaml
from ..progress import Progress
from ..scene.frame_camera import FrameVideoWriter
from ..scene.trajectory import Trajectory
from ..synth.config import SequenceConfig
from ..synth.edge_events import EdgeEventCounter
from ..synth.generator import SequenceGenerator, WindowOutput
from . import layout
from .atomic import atomic_dir, atomic_path, atomic_write_text, check_sequence_output
from .cvat import write_cvat
from .events_h5 import EventsWriter


def write_led_map(path: Path, leds: dict[int, np.ndarray]) -> None:
    """Write ``references/leds.json``: ``{"LED": {"<id>": [x, y, z]}}`` in world metres."""
    data = {"LED": {str(int(k)): [float(c) for c in v] for k, v in sorted(leds.items())}}
    atomic_write_text(path, json.dumps(data, indent=1) + "\n")


def write_poses(path: Path, t_us: np.ndarray, T_world_body: np.ndarray, calib: Calibration) -> None:
    """Write ``gt_pose.npz`` (keys documented in docs/format.md)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, t_us=np.asarray(t_us, np.int64), T_world_body=np.asarray(T_world_body, np.float64),
                     T_body_event_cam=calib.event.body_from_cam, T_body_frame_cam=calib.frame.body_from_cam)


class InOrderWorker:
    """Calls ``fn`` on every item :meth:`put`, in order, in one worker thread (a bounded queue between).

    Used as a context manager: leaving it waits for the items put so far; an exception of ``fn`` is raised
    in the caller (at the next :meth:`put` or on leaving), and after one no further item is processed.
    """

    def __init__(self, fn, maxsize: int = 4) -> None:
        import queue
        import threading

        self._fn = fn
        self._q: queue.Queue = queue.Queue(maxsize)
        self._error: Exception | None = None  # raised once in the caller
        self._failed = False  # stays set: no item is processed after an error
        self._thread = threading.Thread(target=self._run, name="evlc-writer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is _STOP:
                return
            if not self._failed:
                try:
                    self._fn(item)
                except Exception as exc:  # noqa: BLE001 (raised in the caller)
                    self._error = exc
                    self._failed = True

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def put(self, item) -> None:
        self._raise()
        self._q.put(item)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self._q.put(_STOP)
        self._thread.join()
        if exc_type is None:
            self._raise()


_STOP = object()


def write_sequence(cfg: SequenceConfig, out: str | Path, *, overwrite: bool = False,
                   progress: bool = False, raw: bool = False, trajectory: Trajectory | None = None) -> dict[str, Any]:
    """Generate ``cfg`` into the folder ``out`` (built under a temporary name, renamed when complete).

    With ``raw``, the events and triggers are also written as Prophesee EVT 3.0 (``prophesee0/events.raw``).
    ``trajectory`` replaces the config's motion (see :class:`~evlc_sim.synth.generator.SequenceGenerator`).

    Returns:
        Summary statistics (also stored in ``sequence.yaml``).
    """
    check_sequence_output(out, overwrite=overwrite)  # before the synthesis, not after it
    with SequenceGenerator(cfg, trajectory) as gen:
        return _write(gen, cfg, Path(out), overwrite, progress, raw)


def _write(gen: SequenceGenerator, cfg: SequenceConfig, out: Path, overwrite: bool, progress: bool,
           raw: bool) -> dict[str, Any]:
    cam = gen.calibration.event
    wall0 = time.perf_counter()
    with atomic_dir(out, overwrite=overwrite) as tmp:
        for sub in ("prophesee0", "basler0", "references", "gt"):
            (tmp / sub).mkdir()
        stats = _write_events(gen, cfg, tmp, progress)
        scene_gt = _write_ground_truth(gen, tmp, out.name)
        summary = _summary(gen, cfg, stats, scene_gt, time.perf_counter() - wall0)
        if raw:
            from .convert import hdf5_to_raw

            hdf5_to_raw(tmp / layout.EVENTS, tmp / layout.EVENTS_RAW, cam.width, cam.height)
        write_yaml(tmp / layout.SEQUENCE, {
            "format": "evlc-sim sequence", "format_version": layout.FORMAT_VERSION,
            "evlc_sim_version": __version__, "seed": cfg.seed, "config": to_dict(cfg), "summary": summary,
        })
    return summary


class _WindowStore:
    """Stores windows in the sequence's files: events and triggers (``events.hdf5``), their sources
    (``gt/event_source.hdf5``), the frames (``basler0/frames.mp4``) and the events per LED edge
    (``gt/edge_events.json``), counting what it stores."""

    def __init__(self, gen: SequenceGenerator, cfg: SequenceConfig, tmp: Path) -> None:
        cam = gen.calibration.event
        self.events = EventsWriter(tmp / layout.EVENTS, cam.width, cam.height, writer=f"evlc-sim {__version__}",
                                   allow_unsorted=cfg.readout.misstamps)
        self._fs = h5py.File(tmp / layout.GT_EVENT_SOURCE, "w")
        self._src = self._fs.create_dataset("source", shape=(0,), maxshape=(None,), dtype=np.int32,
                                            chunks=(1 << 16,), compression="gzip", shuffle=True)
        self._fs.attrs["meaning"] = "per event of /raw_events: LED id (>= 0), -1 scene edge, -2 noise, -3 hot pixel"
        self.video = None
        if gen.frame_cam is not None:
            fr = gen.calibration.frame
            self.video = FrameVideoWriter(tmp / layout.FRAMES_MP4, fr.width, fr.height,
                                          cfg.trigger_rate_hz / cfg.frame_every_n_triggers,
                                          cfg.frame_camera.video_quality, cfg.frame_camera.video_codec)
        self.events_on = 0
        self.by_source: dict[int, int] = {}
        self.edge_events = EdgeEventCounter(gen.transmitters, cfg.protocol, cam.width, cfg.sensor.latency_us,
                                            cfg.sensor.latency_jitter_us, gen.t_end_us)
        self._edge_path = tmp / layout.GT_EDGE_EVENTS

    def store(self, win: WindowOutput) -> None:
        for _, _, img in win.frames:
            self.video.write(img)
        self.events.append(win.events)
        n0 = self._src.shape[0]
        self._src.resize((n0 + len(win.source),))
        self._src[n0:] = win.source
        self.events_on += int(np.sum(win.events["p"]))
        ids, counts = np.unique(win.source, return_counts=True)
        for i, c in zip(ids.tolist(), counts.tolist()):
            self.by_source[i] = self.by_source.get(i, 0) + c
        self.edge_events.add(win.events, win.source)

    def finish(self, triggers: tuple[np.ndarray, np.ndarray], t_end_us: int) -> None:
        """Close the video, append the triggers and the index: the files are complete."""
        if self.video is not None:
            self.video.close()
        self.events.append_triggers(*triggers)
        self.events.close(t_end_us)
        self._fs.close()
        atomic_write_text(self._edge_path, json.dumps(self.edge_events.result(), indent=1) + "\n")

    def abandon(self) -> None:
        """Close the files as they are (after an error: their folder is dropped)."""
        self.events.__exit__(None, None, None)
        self._fs.close()


def _write_events(gen: SequenceGenerator, cfg: SequenceConfig, tmp: Path, progress: bool) -> dict[str, Any]:
    """Run the generator to the end, storing every window; returns the event counts."""
    store = _WindowStore(gen, cfg, tmp)
    n = 0
    try:
        bar = Progress(gen.t_end_us, enabled=progress)
        # The windows are stored (compressed HDF5, video) in a writer thread, in order, while the next
        # ones are synthesised: the files are the same as when stored here.
        with InOrderWorker(store.store) as writer:
            while not gen.done:
                win = gen.step()
                writer.put(win)
                n += len(win.events)
                bar.update(win.t1_us, n)
        bar.close()
    except BaseException:
        store.abandon()
        raise
    store.finish(gen.trigger_edges(), gen.t_end_us)
    return {"events": n, "events_on": store.events_on, "events_by_source": store.by_source}


def _write_ground_truth(gen: SequenceGenerator, tmp: Path, name: str) -> dict[str, Any]:
    """Frame times, annotations, poses, LED map, calibration and ``gt/``; returns ``gt/scene.json``'s content."""
    cam = gen.calibration.event
    atomic_write_text(tmp / layout.FRAME_TIMES, "".join(f"{int(t)}\n" for t in gen.frame_times_us))
    write_cvat(tmp / layout.ANNOTATION, gen.annotations(), n_frames=len(gen.on_triggers_us), width=cam.width,
               height=cam.height, name=name)
    t_pose, T_pose = gen.gt_poses()
    reported = gen.errors.calibration  # (the true one when the error budget is ideal)
    write_poses(tmp / layout.GT_POSE, t_pose, T_pose, reported)
    write_led_map(tmp / layout.LEDS, gen.reported_led_map())
    write_yaml(tmp / layout.CALIBRATION, reported.to_dict())
    atomic_write_text(tmp / layout.GT_ERRORS, json.dumps(
        gen.errors.to_dict(gen.calibration, [l.led_id for l in gen.scene.leds]), indent=1) + "\n")
    _write_transmitter_gt(tmp, gen)
    atomic_write_text(tmp / layout.GT_READOUT, json.dumps(gen.readout.stats.to_dict(), indent=1) + "\n")
    atomic_write_text(tmp / layout.GT_NOISE, json.dumps(gen.noise.ground_truth(), indent=1) + "\n")
    scene_gt = gen.scene_ground_truth()
    atomic_write_text(tmp / layout.GT_SCENE, json.dumps(scene_gt, indent=1) + "\n")
    if "aruco_board" in scene_gt["boards"]:
        b = scene_gt["boards"]["aruco_board"]
        atomic_write_text(tmp / layout.ARUCO_BOARD, json.dumps(
            {"T_world_board": b["T_world_gridboard"], "frame": "OpenCV GridBoard object-point frame",
             "dictionary": b["dictionary"], "grid": [b["cols"], b["rows"]], "marker_m": b["marker_m"],
             "gap_m": b["gap_m"]}, indent=1) + "\n")
    return scene_gt


def _summary(gen: SequenceGenerator, cfg: SequenceConfig, stats: dict[str, Any], scene_gt: dict[str, Any],
             wall_s: float) -> dict[str, Any]:
    """The summary statistics of ``sequence.yaml``."""
    return {
        "duration_s": cfg.duration_s,
        "events": stats["events"],
        "events_on": stats["events_on"],
        "event_rate_mev_s": stats["events"] / cfg.duration_s / 1e6,
        "events_by_source": {str(k): v for k, v in sorted(stats["events_by_source"].items())},
        "triggers_on": int(len(gen.on_triggers_us)),
        "frames": int(len(gen.frame_times_us)),
        "annotation_boxes": len(gen.annotator),
        "sensor_model": cfg.sensor.summary(),
        "readout": {k: v for k, v in gen.readout.stats.to_dict().items()
                    if k not in ("drop_spans_us", "misstamp_spans_us")},
        "noise": {k: v for k, v in gen.noise.ground_truth().items()
                  if k in ("background_events_on", "background_events_off", "hot_pixel_events")},
        "scene": scene_gt["scene"],
        "scene_sampling": scene_gt.get("sampling", {}),
        "timing_s": {k: round(v, 3) for k, v in scene_gt["timing"].items()},
        "wall_time_s": round(wall_s, 3),
    }


def _write_transmitter_gt(tmp: Path, gen: SequenceGenerator) -> None:
    """``gt/transmitters.json`` (timing of every LED) and ``gt/symbols.hdf5`` (symbol timeline per LED)."""
    cfg = gen.cfg
    tx_info = [
        {"led_id": tx.led_id, "mcu": tx.mcu, "phase_us": tx.phase_us, "drift_ppm": tx.drift_ppm,
         "jitter_us": tx.jitter_us}
        for tx in gen.transmitters
    ]
    atomic_write_text(tmp / layout.GT_TRANSMITTERS, json.dumps(
        {"base_period_us": cfg.protocol.base_period_us, "num_bits": cfg.protocol.num_bits,
         "transmitters": tx_info}, indent=1) + "\n")
    with h5py.File(tmp / layout.GT_SYMBOLS, "w") as f:
        f.attrs["meaning"] = "per LED: rising-edge times (us) and symbols (0, 1, 2 = start) sent in the sequence"
        for tx in gen.transmitters:
            t, sym = tx.symbol_timeline(cfg.protocol, 0.0, float(gen.t_end_us))
            g = f.create_group(f"LED-{tx.led_id}")
            # One chunk per dataset, allocated at once (the flush): left to the library's cache, the chunks
            # of many small datasets were sometimes laid out in another order (same data, other bytes).
            for name, data in (("t_rise_us", t), ("symbol", sym)):
                g.create_dataset(name, data=data, compression="gzip", chunks=(max(len(data), 1),))
                f.flush()
