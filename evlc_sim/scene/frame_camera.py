"""The frame camera (Basler acA1300-200um, 1280x1024 monochrome): auto exposure, motion blur, noise, 8 bits.

A frame is taken at the first of every three ON triggers (40 fps at 120 Hz triggers); its exposure starts
at the trigger edge. The image is formed in electrons:

1. **irradiance**: the MuJoCo render of the frame camera at mid-exposure gives the scene-referred
   illuminance ``E = lux * v`` of every pixel (:mod:`evlc_sim.scene.mujoco`; ``v`` is about 0.61 on the
   printed white of the boards, 0.035 on their black ink, 0.52 on the grey walls);
2. **exposure** (:meth:`FrameCameraConfig.exposure_for`): Basler's Exposure Auto (``ExposureAuto =
   Continuous``) brings the frame's mean grey value to ``auto_target_dn`` within ``[exposure_min_us,
   exposure_us]`` (``exposure_us`` is the upper limit, pylon ``AutoExposureTimeUpperLimit``); the
   converged state is modelled (the exposure that meets the target on the frame's own render), the gain
   stays fixed. Indoors (600 and 1200 lx) the target needs more than the limit, so the exposure sits at
   the limit and the frames are dim; outdoors (30 klx) it is about 1.2 ms.
   ``auto_exposure: false`` uses ``exposure_us`` always;
3. **motion blur**: the exposure is integrated over ``n`` taps at evenly spaced times across it; tap
   ``tau`` (relative to mid-exposure) is the mid-exposure image resampled at ``p - flow(p) * tau``, with the
   optical flow from the rendered depth and the camera twist (the same flow formula as the scene sampler,
   on a 16-pixel grid, bilinearly upsampled); ``n`` grows with the blur length (one tap per
   ``blur_px_per_tap`` pixels, at most ``max_blur_taps``); a still camera uses one tap;
4. **signal**: ``electrons = E * exposure_s * electrons_per_lux_s``, where ``electrons_per_lux_s`` follows
   from the optics and the sensor: the image-plane illuminance of a Lambertian scene is
   ``E * lens_transmission / (4 f_number^2)``; one lux at 555 nm is 4.09e3 photons per second per um^2
   (1 lm = 1/683 W, 3.58e-19 J per photon); times the pixel area and the quantum efficiency;
5. **noise**: shot noise (Poisson, drawn as its Gaussian limit above 20 electrons), then the charge
   saturates at the full well, plus Gaussian temporal dark noise ``read_noise_e``;
6. **8 bits**: ``DN = round(black_level_dn + electrons * 255 / full_well_e * gain)`` clipped to 0..255.

**Sensor figures** (onsemi PYTHON 1300, NOIP1SN1300A data sheet: 4.8 um global-shutter pixels, 10-bit
ADC; Basler's EMVA 1288 figures of the acA1300-200um as quoted with the Basler product page as source in
public camera-model code, not read from Basler's page itself here): quantum efficiency about 52 %
(peak), saturation capacity about 10.2 ke-, temporal dark noise about 6.8 e-. Gain 0 dB maps the
saturation capacity to 255 DN in Mono8 (0.025 DN per electron).

**Settings** (the paper names the camera and its hardware-triggered 40 fps, nothing else; one set for
every recording, as the paper changes none): the 8 mm lens (f = 1667 px x 4.8 um) at f/16, gain 0 dB,
black level 2 DN, Exposure Auto with a 24 ms upper limit (nearly the whole 25 ms frame period of 40 fps)
and a target of 77 DN (0.3 of full scale), the lens's diffraction PSF on (``diffraction_psf``: the Airy
core as a Gaussian of sigma 0.42 lambda N = 0.77 px). With these, ``electrons_per_lux_s`` is 43 e- per
lux-second, and the exposure at the limit indoors gives the printed white of the wall board
(``black_level + 0.61 x lux x 24 ms x 43 x 0.025``) about 21 DN at 1200 lx and 11.5 DN at 600 lx, its
black about 3 DN: a black-white step of about 18 DN at 1200 lx and 9 DN at 600 lx. ArUco (OpenCV's
default ``DetectorParameters``) needs about 15-19 DN of step at 3 m and 22 DN at 8 m (noise-free sweep of
``python -m evaluate.frame_photometry``, ``docs/results.md``): its adaptive threshold keeps a pixel that is
``adaptiveThreshConstant`` = 7 DN below its window's mean, which a border pixel beside white is only when
the step is about twice that, and the bit reading needs a marker's standard deviation over
``minOtsuStdDev`` = 5 DN, about a 10 DN step. So 600 lx frames lose the board, 1200 lx frames keep it at
3 m but not at 8 m (2-px cells, mixed with the white, need a larger step), and 30 klx frames (exposure
about 5 ms, white about 95 DN) keep it at 8 m (in half the frames: f/16's diffraction halves the contrast
of the 2-px cells). The paper's three observations bound the indoor white to
about 19-23 DN, that is ``exposure / N^2`` (the photons per pixel) to about 6 ms / 8^2; they do not say
which pair. Table 4 and the rotation rates do: the rates cap the boards' image speed, and the frames
still blur past what ArUco tolerates in most rotation frames, which needs the longest exposure 40 fps
allows (``docs/model.md``, "Frame camera"; ``python -m evaluate.rotation_blur``). f/16 at 24 ms has the
photons of f/8 at 6 ms and four times its blur.

The LEDs are not drawn in the frames (their light reaches the frame camera as a few saturated pixels,
irrelevant to ArUco). Random draws are keyed by frame index, so frames do not depend on the synthesis
window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import EvlcError
from .mujoco import CameraRenderer

#: Photons per second per um^2 in one lux at 555 nm (1 lm = 1/683 W; h c / 555 nm = 3.58e-19 J).
PHOTONS_PER_LUX_S_UM2 = 1.0 / 683.0 / (6.62607015e-34 * 299792458.0 / 555e-9) * 1e-12
#: The wavelength of the photometry (um), also that of the diffraction PSF.
WAVELENGTH_UM = 0.555


#: Encoders of ``basler0/frames.mp4`` (:attr:`FrameCameraConfig.video_codec`).
VIDEO_CODECS = ("mp4v", "h264")


@dataclass(frozen=True)
class FrameCameraConfig:
    """The frame camera.

    Attributes:
        enabled: render frames (``basler0/frames.mp4``); False writes only the timestamps.
        exposure_us: exposure time, starting at the trigger edge; with ``auto_exposure`` its upper limit.
        auto_exposure: Basler Exposure Auto (continuous, converged): the exposure in
            ``[exposure_min_us, exposure_us]`` that brings the frame's mean to ``auto_target_dn``.
        exposure_min_us: lower limit of the auto exposure.
        auto_target_dn: target mean grey value of the auto exposure (DN, 8 bits).
        f_number: lens aperture.
        lens_transmission: lens transmittance.
        quantum_efficiency: sensor quantum efficiency (at 555 nm, taken as the source's peak figure).
        pixel_pitch_um: pixel pitch.
        full_well_e: saturation capacity in electrons.
        gain: analogue gain (1 = 0 dB maps the full well to 255 DN).
        read_noise_e: temporal dark noise (1 sigma, electrons).
        black_level_dn: offset added before quantisation.
        blur_px_per_tap: motion-blur tap spacing in pixels of motion (each tap is a bilinear resample of
            the frame, the largest cost of a frame: 2 px keeps the blur's length and shape to within a
            pixel at half the cost of 1 px).
        max_blur_taps: most taps per frame.
        render_scale: the frame is rendered at this fraction of the camera's resolution and upsampled by
            the lens remap (:class:`evlc_sim.scene.mujoco.CameraRenderer`); 1 renders every pixel.
        video_codec: how ``basler0/frames.mp4`` is encoded. ``"mp4v"``: MPEG-4 part 2 by OpenCV's FFmpeg
            writer, which ignores ``video_quality``; on the dim indoor frames it leaves a mean absolute error
            of about 1 DN, and ArUco's corners reproject to 0.7-1.4 px where the frames as made give 0.3 px
            (docs/results.md, "Which LEDs get a box ...; the frame video"). ``"h264"``: H.264 by libx264
            through PyAV (``pip install av``, the ``video`` extra), full-range 4:2:0, at the constant rate
            factor ``round(0.51 (100 - video_quality))``: quality 100 is CRF 0, lossless for these grey
            frames.
        video_quality: encoder quality 0..100: the H.264 rate factor; for ``mp4v`` OpenCV's
            ``VIDEOWRITER_PROP_QUALITY``, which that encoder ignores.
        diffraction_psf: blur the image-plane illuminance with the lens's diffraction PSF, the Airy core as
            its Gaussian fit (sigma = 0.42 lambda N at 555 nm: :attr:`diffraction_sigma_px`; 0.39 px at f/8,
            0.77 px at f/16, the shipped aperture). False leaves the render's own resampling blur only.
    """

    enabled: bool = True
    exposure_us: float = 24000.0
    auto_exposure: bool = True
    exposure_min_us: float = 20.0
    auto_target_dn: float = 77.0
    f_number: float = 16.0
    lens_transmission: float = 0.9
    quantum_efficiency: float = 0.52
    pixel_pitch_um: float = 4.8
    full_well_e: float = 10200.0
    gain: float = 1.0
    read_noise_e: float = 6.8
    black_level_dn: float = 2.0
    blur_px_per_tap: float = 2.0
    max_blur_taps: int = 8
    video_codec: Literal["mp4v", "h264"] = "mp4v"
    video_quality: int = 100
    render_scale: float = 1.0
    diffraction_psf: bool = True

    def __post_init__(self) -> None:
        for name in ("exposure_us", "exposure_min_us", "full_well_e", "f_number", "lens_transmission",
                     "quantum_efficiency", "pixel_pitch_um", "gain", "auto_target_dn"):
            if not getattr(self, name) > 0:
                raise ValueError(f"frame_camera.{name} must be positive, got {getattr(self, name)}")
        if self.exposure_min_us > self.exposure_us:
            raise ValueError(f"frame_camera.exposure_min_us ({self.exposure_min_us}) exceeds exposure_us "
                             f"({self.exposure_us}), the auto exposure's upper limit")
        if self.lens_transmission > 1 or self.quantum_efficiency > 1:
            raise ValueError("frame_camera.lens_transmission and quantum_efficiency must be at most 1")
        if not 0 < self.render_scale <= 1:
            raise ValueError(f"frame_camera.render_scale must be in (0, 1], got {self.render_scale}")
        if self.max_blur_taps < 1:
            raise ValueError("max_blur_taps must be >= 1")
        if self.video_codec not in VIDEO_CODECS:
            raise ValueError(f"frame_camera.video_codec must be one of {', '.join(VIDEO_CODECS)}, got "
                             f"{self.video_codec!r}")
        if not 0 <= self.video_quality <= 100:
            raise ValueError(f"frame_camera.video_quality must be in 0..100, got {self.video_quality}")

    @property
    def electrons_per_lux_s(self) -> float:
        """Electrons per pixel per lux-second of scene-referred illuminance (optics x pixel x QE)."""
        image_plane = self.lens_transmission / (4.0 * self.f_number ** 2)
        return PHOTONS_PER_LUX_S_UM2 * self.pixel_pitch_um ** 2 * self.quantum_efficiency * image_plane

    @property
    def diffraction_sigma_px(self) -> float:
        """Sigma (pixels) of the Gaussian fit to the Airy core of a diffraction-limited lens at 555 nm:
        0.42 lambda N (the Airy disk's first zero has the diameter 2.44 lambda N)."""
        return 0.42 * WAVELENGTH_UM * self.f_number / self.pixel_pitch_um

    @property
    def dn_per_e(self) -> float:
        """Digital numbers per electron (8 bits)."""
        return 255.0 / self.full_well_e * self.gain

    def exposure_for(self, mean_lux: float) -> float:
        """Exposure (us) of a frame whose scene-referred illuminance averages ``mean_lux`` (lux).

        Without ``auto_exposure`` it is ``exposure_us``; with it, the exposure that makes the mean
        ``auto_target_dn`` (saturation ignored), clipped to ``[exposure_min_us, exposure_us]``.
        """
        if not self.auto_exposure:
            return float(self.exposure_us)
        signal_dn_per_us = float(mean_lux) * self.electrons_per_lux_s * 1e-6 * self.dn_per_e
        want = max(self.auto_target_dn - self.black_level_dn, 0.0)
        if signal_dn_per_us <= 0:
            return float(self.exposure_us)
        return float(min(max(want / signal_dn_per_us, self.exposure_min_us), self.exposure_us))


#: Mean photo-charge below which shot noise is drawn from the Poisson law rather than its Gaussian limit.
_POISSON_BELOW_E = 20.0


def expose(lux_taps: list[np.ndarray], cfg: FrameCameraConfig, rng: np.random.Generator,
           exposure_us: float | None = None) -> np.ndarray:
    """Steps 4-6: from blur taps of scene illuminance to an 8-bit frame.

    Args:
        lux_taps: list of (H, W) float32/64 scene illuminance images across the exposure (averaged).
        cfg: camera settings.
        rng: gives the key of the frame's counter-based shot and read noise draws (one per pixel).
        exposure_us: exposure time (default ``cfg.exposure_us``).

    Returns:
        (H, W) uint8 frame.
    """
    from ..kernels.frame import expose_kernel
    from ..kernels.rng import derive_key

    e_lux = np.mean(np.stack(lux_taps), axis=0) if len(lux_taps) > 1 else np.asarray(lux_taps[0])
    e = np.ascontiguousarray(e_lux, dtype=np.float32).ravel()
    t_us = cfg.exposure_us if exposure_us is None else float(exposure_us)
    scale = t_us * 1e-6 * cfg.electrons_per_lux_s
    out = np.empty(e.shape, np.uint8)
    expose_kernel(e, np.uint64(derive_key(rng)), np.uint64(0), float(scale), float(cfg.full_well_e),
                  float(cfg.read_noise_e), float(cfg.black_level_dn), cfg.dn_per_e, _POISSON_BELOW_E, out)
    return out.reshape(np.shape(e_lux))


class FrameCamera:
    """Renders frames at given trigger times.

    Args:
        renderer: renderer of the frame camera, a :class:`CameraRenderer` or the :class:`RenderThread` whose
            thread calls :meth:`frame` (its calibration gives the resolution).
        lux: scene illuminance scale.
        cam_pose: ``t_us -> (4, 4)`` world-from-frame-camera.
        cam_twist: ``t_us -> (6,)`` frame-camera-frame twist ``[w, v]``.
        cfg: camera settings.
        seed_seq: seed sequence of the frame noise (one child per frame index).
        static: the camera never moves (renders once).
    """

    def __init__(self, renderer: CameraRenderer, lux: float, cam_pose, cam_twist, cfg: FrameCameraConfig,
                 seed_seq: np.random.SeedSequence, static: bool) -> None:
        self.r = renderer
        self.lux = float(lux)
        self.cam_pose = cam_pose
        self.cam_twist = cam_twist
        self.cfg = cfg
        self.entropy = seed_seq.entropy
        self.static = static
        self._still: np.ndarray | None = None
        self._still_psf: np.ndarray | None = None
        self._still_exposure_us = float(cfg.exposure_us)
        self.render_s = 0.0
        #: Exposure time (us) of every frame made, by frame index (what the auto exposure chose).
        self.exposures_us: dict[int, float] = {}
        calib = renderer.calib
        self.W, self.H = calib.width, calib.height

    def frame(self, index: int, t_us: float) -> np.ndarray:
        """(H, W) uint8 frame whose exposure starts at ``t_us``."""
        import time

        w0 = time.perf_counter()
        taps, exposure_us = self._taps(t_us)
        self.render_s += time.perf_counter() - w0
        self.exposures_us[int(index)] = float(exposure_us)
        rng = np.random.default_rng([int(self.entropy) % (2**63), 7, int(index)])
        return expose(taps, self.cfg, rng, exposure_us)

    def _taps(self, t_us: float) -> tuple[list[np.ndarray], float]:
        """:meth:`_blurred_taps` through the lens's diffraction PSF (``cfg.diffraction_psf``)."""
        if self._still_psf is not None:
            return [self._still_psf], self._still_exposure_us
        taps, exposure_us = self._blurred_taps(t_us)
        if not self.cfg.diffraction_psf:
            return taps, exposure_us
        import cv2

        s = self.cfg.diffraction_sigma_px
        psf = [cv2.GaussianBlur(img, (0, 0), s, sigmaY=s, borderType=cv2.BORDER_REPLICATE) for img in taps]
        if self.static:  # a still camera's image is the same every frame (only its noise is drawn anew)
            self._still_psf = psf[0]
        return psf, exposure_us

    def _blurred_taps(self, t_us: float) -> tuple[list[np.ndarray], float]:
        """Blur taps of the exposure starting at ``t_us`` and the exposure time (us) the auto exposure chose
        on the frame's render (rendered at the mid-exposure of the upper limit, again at the chosen
        exposure's middle if that is shorter and the camera moves)."""
        from ..kernels.render import blur_taps
        from .sampling import flow_field_px_s

        if self.static and self._still is not None:
            return [self._still], self._still_exposure_us
        t_mid = t_us + self.cfg.exposure_us / 2
        view = self.r.render(self.cam_pose(t_mid))
        img = (self.lux * view.value).astype(np.float32)
        exposure_us = self.cfg.exposure_for(float(img.mean(dtype=np.float64)))
        if self.static:
            self._still, self._still_exposure_us = img, exposure_us
            return [img], exposure_us
        if exposure_us < self.cfg.exposure_us:
            t_mid = t_us + exposure_us / 2
            view = self.r.render(self.cam_pose(t_mid))
            img = (self.lux * view.value).astype(np.float32)
        du, dv = flow_field_px_s(view.depth_m, self.cam_twist(t_mid), self.r.calib)
        exp_s = exposure_us * 1e-6
        blur_px = float(np.sqrt(du * du + dv * dv).max()) * exp_s
        n = int(min(self.cfg.max_blur_taps, max(1, math.ceil(blur_px / self.cfg.blur_px_per_tap))))
        if n == 1:
            return [img], exposure_us
        # The pixel p at time t_mid + tau sees what was at p - flow * tau at t_mid (first order); the taps
        # are averaged in one pass.
        taus = ((np.arange(n) + 0.5) / n - 0.5) * exp_s
        out = np.empty_like(img)
        blur_taps(img, np.ascontiguousarray(du, np.float32), np.ascontiguousarray(dv, np.float32), taus, out)
        return [out], exposure_us


class FrameWorker:
    """Makes the frames of a :class:`FrameCamera` ahead of time in its renderer's thread.

    The camera renders with the renderer of a :class:`evlc_sim.scene.mujoco.RenderThread`, whose thread makes the
    next ``lookahead`` frames (render, blur, noise) while the caller synthesises events; rendering and the
    numba kernels release the GIL, so the two run on two cores. Frames depend only on their index and
    time, so they are the same bytes as when made in the caller's thread.

    Args:
        thread: the render thread; camera: a frame camera built on ``thread.renderer``.
        times_us: (F,) exposure start of every frame of the sequence.
        lookahead: frames made ahead of the one asked for.
    """

    def __init__(self, thread, camera: FrameCamera, times_us: np.ndarray, lookahead: int = 3) -> None:
        self.thread = thread
        self.cam = camera
        self.times_us = np.asarray(times_us)
        self.lookahead = int(lookahead)
        self._futures: dict = {}
        self._submitted = 0
        self._next = 0  # the first frame not yet passed by frames_in

    def frames_in(self, t0_us: int, t1_us: int) -> list[tuple[int, int, np.ndarray]]:
        """``(index, t_us, frame)`` of the frames whose exposure starts in ``[t0_us, t1_us)`` (intervals in
        order; frames before ``t0_us`` not yet passed are skipped)."""
        out = []
        ft = self.times_us
        while self._next < len(ft) and ft[self._next] < t1_us:
            k = self._next
            self._next += 1
            if ft[k] >= t0_us:
                out.append((k, int(ft[k]), self.frame(k)))
        return out

    @property
    def render_s(self) -> float:
        """Seconds the worker spent rendering and blurring."""
        return self.cam.render_s

    def exposures_us(self) -> list[float | None]:
        """Exposure time (us) of each frame of the sequence, in order (None for a frame not made)."""
        return [self.cam.exposures_us.get(k) for k in range(len(self.times_us))]

    def frame(self, index: int) -> np.ndarray:
        """(H, W) uint8 frame ``index`` (frames must be asked for in increasing order)."""
        if index not in self._futures:
            if index < self._submitted:
                raise ValueError(f"frame {index} was skipped or already taken")
            self._submitted = index
        self._submit_upto(index + 1 + self.lookahead)
        return self._futures.pop(index).result()

    def _submit_upto(self, end: int) -> None:
        end = min(end, len(self.times_us))
        while self._submitted < end:
            k = self._submitted
            self._futures[k] = self.thread.run(self.cam.frame, k, float(self.times_us[k]))
            self._submitted += 1

    def close(self) -> None:
        """Drop the frames made ahead and stop the render thread (its GL context freed in it)."""
        for f in self._futures.values():
            f.cancel()
        self._futures.clear()
        self.thread.close()


class FrameVideoWriter:
    """Streams 8-bit monochrome frames into ``basler0/frames.mp4``.

    Args:
        path: the video file to write.
        width, height: frame size (pixels).
        fps: frame rate written into the file.
        quality: encoder quality 0..100 (:attr:`FrameCameraConfig.video_quality`).
        codec: ``"mp4v"`` (MPEG-4 part 2, OpenCV/FFmpeg) or ``"h264"`` (libx264 through PyAV, full-range
            4:2:0, CRF ``round(0.51 (100 - quality))``; :attr:`FrameCameraConfig.video_codec`).

    Raises:
        EvlcError: if the writer cannot be opened, or ``"h264"`` is asked for without PyAV.
    """

    def __init__(self, path: Path, width: int, height: int, fps: float, quality: int = 100,
                 codec: str = "mp4v") -> None:
        self.path = Path(path)
        self.size = (width, height)
        self.n = 0
        self._w = None
        self._av = None
        if codec == "h264":
            self._open_h264(fps, quality)
        elif codec == "mp4v":
            import cv2

            self._w = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), float(fps), self.size,
                                      params=[cv2.VIDEOWRITER_PROP_IS_COLOR, 0])
            if not self._w.isOpened():
                raise EvlcError(f"cannot open a video writer for {self.path} (OpenCV built without FFmpeg?)")
            # Honoured by some FFmpeg encoders only (MPEG-4 part 2 keeps its default rate control).
            self._w.set(cv2.VIDEOWRITER_PROP_QUALITY, int(quality))
        else:
            raise EvlcError(f"video codec {codec!r}: use one of {', '.join(VIDEO_CODECS)}")

    def _open_h264(self, fps: float, quality: int) -> None:
        try:
            import av
        except ImportError:
            raise EvlcError("frame_camera.video_codec: h264 needs PyAV; install it with `pip install av` (or the "
                            "package's `video` extra), or use video_codec: mp4v") from None
        from fractions import Fraction

        try:
            container = av.open(str(self.path), "w")
            stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1000))
        except (av.FFmpegError, ValueError, OSError) as exc:
            raise EvlcError(f"cannot open an H.264 writer for {self.path} ({exc}); PyAV needs libx264, which its "
                            "PyPI wheels include, or use video_codec: mp4v") from None
        stream.width, stream.height = self.size
        stream.pix_fmt = "yuv420p"
        stream.codec_context.color_range = av.video.reformatter.ColorRange.JPEG
        stream.options = {"crf": str(round(0.51 * (100 - int(quality))))}
        self._av = (av, container, stream)

    def write(self, frame: np.ndarray) -> None:
        if frame.shape != (self.size[1], self.size[0]) or frame.dtype != np.uint8:
            raise ValueError(f"frame must be uint8 {self.size[1]}x{self.size[0]}, got {frame.dtype} {frame.shape}")
        if self._av is not None:
            av, container, stream = self._av
            vf = av.VideoFrame.from_ndarray(frame, format="gray")
            vf.color_range = av.video.reformatter.ColorRange.JPEG
            for packet in stream.encode(vf):
                container.mux(packet)
        else:
            self._w.write(frame)
        self.n += 1

    def close(self) -> None:
        if self._av is not None:
            _, container, stream = self._av
            self._av = None
            for packet in stream.encode():
                container.mux(packet)
            container.close()
        if self._w is not None:
            self._w.release()
            self._w = None


def read_frames(path: str | Path, max_frames: int | None = None) -> np.ndarray:
    """(F, H, W) uint8 frames of a ``frames.mp4`` (first channel of the decoded video)."""
    import cv2

    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise EvlcError(f"cannot read video {path}")
    out = []
    try:
        while max_frames is None or len(out) < max_frames:
            ok, f = cap.read()
            if not ok:
                break
            out.append(f[..., 0] if f.ndim == 3 else f)
    finally:
        cap.release()
    return np.stack(out) if out else np.zeros((0, 0, 0), np.uint8)
