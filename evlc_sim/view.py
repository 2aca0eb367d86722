"""``evlc-sim view``: accumulated event frames with the GT LED boxes, and the trajectory from above.

Each output frame is the event camera's image over an accumulation window (``window_ms``): every pixel with
an event takes the colour of its *last* event's polarity (Prophesee's convention, in a Metavision-like dark
palette: ON whitish, OFF blue on a dark background), with the annotation boxes of the ON trigger nearest to
the window's centre drawn over it with their LED IDs. A panel on the right shows the camera path from above
(world x-y from the GT poses, the event camera's centre), the LED map, the current position and viewing
direction, with the LEDs that have a box in the frame highlighted.

A PNG holds one representative frame (the window centred on the middle of ``[t0, t1]``); an MP4 (OpenCV
``mp4v``) holds a frame every ``1 / fps`` seconds of sequence time, so it plays in real time. Events are read
one window at a time, so memory stays bounded whatever the sequence length.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .errors import EvlcError
from .io.atomic import atomic_path, check_output
from .io.sequence import Sequence

#: BGR colours (OpenCV order): background, ON, OFF; a Metavision-like dark palette.
BACKGROUND_BGR = (52, 37, 30)
ON_BGR = (236, 223, 216)
OFF_BGR = (201, 126, 64)
BOX_BGR = (60, 220, 60)
#: Width of the trajectory panel in pixels (its height is the event camera's).
PANEL_WIDTH = 480
_TRIGGER_PERIOD_US = 1e6 / 120
#: Largest time (ms) a view option may give (a year), and the highest video rate.
MAX_TIME_MS = 365 * 86400e3
MAX_FPS = 1000.0


@dataclass(frozen=True)
class ViewConfig:
    """What to render.

    Attributes:
        t0_ms: start of the rendered span in ms (default: the first event's millisecond).
        t1_ms: end of the span in ms (default: the last event).
        window_ms: accumulation window of one frame, ms.
        fps: output frames per second of sequence time (MP4).
        boxes: draw the GT boxes and IDs.
    """

    t0_ms: float | None = None
    t1_ms: float | None = None
    window_ms: float = 10.0
    fps: float = 30.0
    boxes: bool = True

    def __post_init__(self) -> None:
        for name in ("t0_ms", "t1_ms", "window_ms", "fps"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and abs(v) <= MAX_TIME_MS):
                raise EvlcError(f"--{name.replace('_', '-')} must be a finite number of at most {MAX_TIME_MS:g}, "
                                f"got {v}")
        if self.window_ms <= 0 or not 0 < self.fps <= MAX_FPS:
            raise EvlcError(f"--window-ms and --fps must be positive (--fps at most {MAX_FPS:g}), got {self.window_ms:g} and "
                            f"{self.fps:g}")


def event_image(events: np.ndarray, width: int, height: int, out: np.ndarray | None = None) -> np.ndarray:
    """(H, W, 3) uint8 BGR image: each pixel with events in the colour of its last event's polarity.

    Args:
        events: structured array with ``x``, ``y``, ``p`` (EVENT_DTYPE), in arrival order.
        width, height: image size in pixels.
        out: optional (H, W, 3) uint8 buffer to fill.
    """
    if out is None:
        out = np.empty((height, width, 3), np.uint8)
    flat = out.reshape(-1, 3)
    flat[:] = BACKGROUND_BGR
    if len(events) == 0:
        return out
    idx = events["y"].astype(np.int64) * width + events["x"].astype(np.int64)
    last = np.full(width * height, -1, np.int64)
    np.maximum.at(last, idx, np.arange(len(events), dtype=np.int64))
    hit = np.flatnonzero(last >= 0)
    on = events["p"][last[hit]] > 0
    flat[hit[on]] = ON_BGR
    flat[hit[~on]] = OFF_BGR
    return out


def box_pixels(box: np.ndarray) -> tuple[int, int, int, int]:
    """CVAT pixel-edge box (xtl, ytl, xbr, ybr) -> inclusive pixel rectangle (c0, r0, c1, r1)."""
    return (int(np.floor(box[0])), int(np.floor(box[1])), int(np.ceil(box[2])) - 1, int(np.ceil(box[3])) - 1)


def draw_boxes(img: np.ndarray, ids: np.ndarray, boxes: np.ndarray, color: tuple[int, int, int] = BOX_BGR) -> None:
    """Draw (B, 4) CVAT boxes, one pixel outside their pixels, with their (B,) LED IDs, into ``img`` in place.

    Args:
        img: (H, W, 3) uint8 image (BGR for :func:`event_image`'s palette).
        ids: (B,) LED ids.
        boxes: (B, 4) ``(xtl, ytl, xbr, ybr)`` in CVAT pixel-edge coordinates.
        color: line and text colour in the image's channel order.
    """
    for i, b in zip(ids, boxes):
        c0, r0, c1, r1 = box_pixels(b)
        cv2.rectangle(img, (c0 - 1, r0 - 1), (c1 + 1, r1 + 1), color, 1)
        ty = r0 - 6 if r0 > 20 else r1 + 16
        cv2.putText(img, str(int(i)), (c0, ty), cv2.FONT_HERSHEY_SIMPLEX, 0.45, color, 1, cv2.LINE_AA)


def _room_rects(seq: Sequence) -> list[np.ndarray]:
    """Room then obstacle rectangles (x_min, y_min, x_max, y_max) from ``sequence.yaml``'s trajectory, if any."""
    traj = ((seq.meta or {}).get("config") or {}).get("trajectory")
    if not isinstance(traj, dict) or traj.get("kind") != "dynamic":
        return []
    try:
        rects = [np.asarray(traj["room_m"], float)] + [np.asarray(o, float) for o in traj.get("obstacles_m", [])]
    except (KeyError, TypeError, ValueError):
        return []
    return [r for r in rects if r.shape == (4,)]


class _TopView:
    """The trajectory panel: a static background drawn once, the current pose drawn per frame."""

    def __init__(self, seq: Sequence, height: int) -> None:
        self.height = height
        self.bg = np.full((height, PANEL_WIDTH, 3), 24, np.uint8)
        gt = seq.gt_poses
        self.leds = seq.led_map
        self.t_us: np.ndarray | None = None
        if gt is not None and len(gt[0]):
            self.t_us = gt[0]
            T_cam = gt[1] @ seq.calibration.event.body_from_cam
            self.xy = T_cam[:, :2, 3]
            self.fwd = T_cam[:, :2, 2]
        self.rects = _room_rects(seq)
        pts = [p[:2] for p in self.leds.values()] + ([self.xy] if self.t_us is not None else [])
        pts += [np.reshape(r, (2, 2)) for r in self.rects[:1]]  # the room, if known, is in view
        pts = np.vstack([np.atleast_2d(p) for p in pts]) if pts else np.zeros((1, 2))
        lo, hi = pts.min(0), pts.max(0)
        span = np.maximum(hi - lo, 1.0)
        lo, hi = lo - 0.15 * span - 0.5, hi + 0.15 * span + 0.5
        top = 40  # title band
        self.scale = min((PANEL_WIDTH - 20) / (hi[0] - lo[0]), (height - top - 30) / (hi[1] - lo[1]))
        self.origin = np.array([10 + ((PANEL_WIDTH - 20) - self.scale * (hi[0] - lo[0])) / 2,
                                top + ((height - top - 30) + self.scale * (hi[1] - lo[1])) / 2])
        self.lo = lo
        self._draw_background(lo, hi)

    def px(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) world x-y metres -> (N, 2) int32 panel pixels (x right, world y up)."""
        xy = np.atleast_2d(xy)
        u = self.origin[0] + (xy[:, 0] - self.lo[0]) * self.scale
        v = self.origin[1] - (xy[:, 1] - self.lo[1]) * self.scale
        return np.round(np.stack([u, v], 1)).astype(np.int32)

    def _draw_background(self, lo: np.ndarray, hi: np.ndarray) -> None:
        img = self.bg
        step = 1.0 if max(hi - lo) < 12 else 2.0
        for x in np.arange(np.ceil(lo[0] / step) * step, hi[0], step):
            a, b = self.px(np.array([[x, lo[1]], [x, hi[1]]]))
            cv2.line(img, tuple(a), tuple(b), (48, 48, 48), 1)
        for y in np.arange(np.ceil(lo[1] / step) * step, hi[1], step):
            a, b = self.px(np.array([[lo[0], y], [hi[0], y]]))
            cv2.line(img, tuple(a), tuple(b), (48, 48, 48), 1)
        cv2.putText(img, "trajectory, top view (world x-y)", (10, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                    (220, 220, 220), 1, cv2.LINE_AA)
        cv2.putText(img, f"grid {step:g} m", (10, self.height - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (160, 160, 160), 1, cv2.LINE_AA)
        for k, r in enumerate(self.rects):  # room outline, then obstacles
            a, b = self.px(np.array([[r[0], r[1]], [r[2], r[3]]]))
            cv2.rectangle(img, tuple(a), tuple(b), (150, 150, 150) if k == 0 else (90, 90, 140), 1)
        if self.t_us is not None:
            cv2.polylines(img, [self.px(self.xy).reshape(-1, 1, 2)], False, (110, 110, 110), 1, cv2.LINE_AA)
        else:
            cv2.putText(img, "no GT poses", (10, 60), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (160, 160, 160), 1)
        for p in self.leds.values():
            cv2.circle(img, tuple(self.px(p[:2])[0]), 3, (0, 200, 255), -1, cv2.LINE_AA)

    def render(self, t_us: float, visible_leds: set[int]) -> np.ndarray:
        """The panel at time ``t_us`` with ``visible_leds`` (IDs with a box) ringed."""
        img = self.bg.copy()
        for i in visible_leds:
            if i in self.leds:
                cv2.circle(img, tuple(self.px(self.leds[i][:2])[0]), 7, BOX_BGR, 1, cv2.LINE_AA)
        if self.t_us is not None:
            k = int(np.clip(np.searchsorted(self.t_us, t_us), 0, len(self.t_us) - 1))
            if k > 0:
                cv2.polylines(img, [self.px(self.xy[: k + 1]).reshape(-1, 1, 2)], False, (0, 170, 255), 2,
                              cv2.LINE_AA)
            p = self.px(self.xy[k])[0]
            f = self.fwd[k]
            n = float(np.linalg.norm(f))
            if n > 1e-6:
                tip = p + np.round(f / n * 30 * min(1.0, n * 1.5)).astype(np.int32) * np.array([1, -1])
                cv2.arrowedLine(img, tuple(p), tuple(int(v) for v in tip), (255, 255, 255), 2, cv2.LINE_AA,
                                tipLength=0.3)
            cv2.circle(img, tuple(p), 6, (0, 0, 255), -1, cv2.LINE_AA)
        return img


class Viewer:
    """Renders frames of one sequence (see the module docstring).

    Args:
        seq: an open sequence.
        cfg: what to render.

    Raises:
        EvlcError: for an empty or inverted time span or a non-positive window or rate.
    """

    def __init__(self, seq: Sequence, cfg: ViewConfig) -> None:
        self.seq = seq
        self.cfg = cfg
        cam = seq.calibration.event
        self.width, self.height = cam.width, cam.height
        ev = seq.events
        first = ev.t_first_us if ev.t_first_us is not None else 0
        last = ev.t_last_us if ev.t_last_us is not None else 0
        self.t0_us = int(round(cfg.t0_ms * 1e3)) if cfg.t0_ms is not None else int(first) // 1000 * 1000
        self.t1_us = int(round(cfg.t1_ms * 1e3)) if cfg.t1_ms is not None else int(last) + 1
        if self.t1_us <= self.t0_us:
            raise EvlcError(f"empty time span [{self.t0_us / 1e3:g}, {self.t1_us / 1e3:g}) ms: "
                            "--t1-ms must be after --t0-ms (and the sequence must hold events)")
        self.window_us = max(1, int(round(cfg.window_ms * 1e3)))
        ann = seq.annotations
        order = np.argsort(ann.frame, kind="stable")
        self._ann_frame = ann.frame[order]
        self._ann_id = ann.led_id[order]
        self._ann_box = ann.box[order]
        self._on_us = seq.on_triggers_us
        self.top = _TopView(seq, self.height)
        self._buf = np.empty((self.height, self.width, 3), np.uint8)

    @property
    def frame_size(self) -> tuple[int, int]:
        """(width, height) of every output image."""
        return self.width + PANEL_WIDTH, self.height

    def frame_starts_us(self) -> np.ndarray:
        """Start times of the MP4's frames: every ``1 / fps`` s while a whole window fits in ``[t0, t1)``."""
        span = self.t1_us - self.t0_us
        step = 1e6 / self.cfg.fps
        n = 1 if span <= self.window_us else int(np.floor((span - self.window_us) / step)) + 1
        return self.t0_us + np.round(np.arange(n) * step).astype(np.int64)

    def boxes_at(self, t_us: float) -> tuple[np.ndarray, np.ndarray]:
        """LED ids (B,) and CVAT boxes (B, 4) of the ON trigger nearest ``t_us`` (none if none is near)."""
        none = np.zeros(0, np.int64), np.zeros((0, 4))
        on = self._on_us
        if not len(on) or not len(self._ann_frame):
            return none
        j = int(np.searchsorted(on, t_us))
        k = min((i for i in (j - 1, j) if 0 <= i < len(on)), key=lambda i: abs(on[i] - t_us))
        if abs(on[k] - t_us) > max(self.window_us / 2, _TRIGGER_PERIOD_US):
            return none
        a, b = np.searchsorted(self._ann_frame, [k, k + 1])
        return self._ann_id[a:b], self._ann_box[a:b]

    def render(self, t_start_us: int) -> np.ndarray:
        """(H, W + PANEL_WIDTH, 3) uint8 BGR frame for the window starting at ``t_start_us``."""
        t_end = min(t_start_us + self.window_us, max(self.t1_us, t_start_us + 1))
        ev = self.seq.events.window(int(t_start_us), int(t_end))
        img = event_image(ev, self.width, self.height, self._buf)
        mid = 0.5 * (t_start_us + t_end)
        ids, boxes = self.boxes_at(mid) if self.cfg.boxes else (np.zeros(0, np.int64), np.zeros((0, 4)))
        draw_boxes(img, ids, boxes)
        n_on = int(np.count_nonzero(ev["p"])) if len(ev) else 0
        label = (f"{self.seq.name}  t = {t_start_us / 1e3:.1f}-{t_end / 1e3:.1f} ms  "
                 f"{len(ev):,} events (ON {n_on:,}, OFF {len(ev) - n_on:,})  {len(ids)} LED boxes")
        cv2.putText(img, label, (10, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (230, 230, 230), 1, cv2.LINE_AA)
        return np.concatenate([img, self.top.render(mid, {int(i) for i in ids})], axis=1)

    def frames(self) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(t_start_us, frame)`` for :meth:`frame_starts_us`, one window of events at a time."""
        for t in self.frame_starts_us():
            yield int(t), self.render(int(t))


_PROGRESS_LAST = [0.0]  # wall time of the last progress line (one view runs at a time)


def _progress(done: int, total: int, t_wall0: float, enabled: bool) -> None:
    _last = _PROGRESS_LAST
    now = time.perf_counter()
    if not enabled or (now - _last[0] < 0.2 and done < total):
        return
    _last[0] = now
    frac = done / max(total, 1)
    rate = done / max(time.perf_counter() - t_wall0, 1e-9)
    sys.stderr.write(f"\r[{'#' * int(30 * frac):<30}] {done}/{total} frames  {rate:5.1f} frames/s")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def write_view(path: str | Path, out: str | Path, cfg: ViewConfig = ViewConfig(), *,
               progress: bool = False) -> dict:
    """Render a sequence folder to a PNG (one frame) or an MP4 (``mp4v``), atomically.

    Args:
        path: the sequence folder.
        out: output file; its suffix (``.png`` or ``.mp4``) picks the format.
        cfg: what to render.
        progress: show a progress bar on stderr (MP4).

    Returns:
        ``{"out", "frames", "width", "height", "t0_us", "t1_us"}``.

    Raises:
        EvlcError: for an unknown suffix, a bad span, or when OpenCV cannot write the file.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".png", ".mp4"):
        raise EvlcError(f"--out {out}: the file must end in .png (one frame) or .mp4 (a video)")
    if not out.parent.is_dir():
        raise EvlcError(f"--out {out}: folder {out.parent} does not exist")
    check_output(out)
    with Sequence.open(path) as seq:
        viewer = Viewer(seq, cfg)
        w, h = viewer.frame_size
        if suffix == ".png":
            mid = (viewer.t0_us + viewer.t1_us) / 2
            t = int(max(viewer.t0_us, round(mid - viewer.window_us / 2)))
            img = viewer.render(t)
            ok, data = cv2.imencode(".png", img)
            if not ok:
                raise EvlcError(f"--out {out}: OpenCV could not encode the PNG")
            with atomic_path(out) as tmp:
                tmp.write_bytes(data.tobytes())
            n = 1
        else:
            starts = viewer.frame_starts_us()
            with atomic_path(out) as tmp:
                vw = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), float(cfg.fps), (w, h))
                if not vw.isOpened():
                    raise EvlcError(f"--out {out}: OpenCV cannot open an mp4v video writer here")
                t_wall0 = time.perf_counter()
                try:
                    for n, (_, img) in enumerate(viewer.frames(), start=1):
                        vw.write(img)
                        _progress(n, len(starts), t_wall0, progress)
                finally:
                    vw.release()
            n = len(starts)
    return {"out": str(out), "frames": n, "width": w, "height": h, "t0_us": viewer.t0_us, "t1_us": viewer.t1_us}
