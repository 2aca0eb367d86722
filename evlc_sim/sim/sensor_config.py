"""IMX636 event-sensor configuration: the bias offsets and their mapping to the pixel model's parameters.

The mapping from the IMX636 bias offsets to model parameters is not public; :class:`BiasMapping` is one
documented, parameterised guess that a sim-to-real fit can replace:

* contrast thresholds (log units): ``theta = theta_at_zero * exp(bias / code_scale)`` separately for
  ``bias_diff_on`` and ``bias_diff_off`` (a larger offset is a less sensitive pixel). One mapping for all
  presets, its two shared parameters fitted to the paper's static (LED-only) event rates of the three presets
  at once (``docs/model.md``, "Bias -> threshold mapping"): 0.10 log at the factory bias and 40 codes per
  e-fold. The steep scale is what the paper's presets need: Low and Medium share ``bias_diff_on`` 60, yet
  the paper's static Low rate is 6.7x below Medium's; Low's ``bias_diff_off`` 180 puts the IMX636's diff_off
  register near the top of its 0..255 DAC range (factory code 73 on an EVK4 + 180 = 253; the offsets are
  added to the factory register and clamped, ``prophesee-ai/openeb``
  ``hal_psee_plugins/src/devices/imx636/imx636_ll_biases.cpp``; the recommended offset range ends at 190,
  ``imx636_bias_settings.h``), where the OFF threshold (9 log at 40 codes per e-fold) is above any LED's
  log step, so Low fires ON events only and its ON detector re-arms through the high-pass (below). The
  former 90 codes per e-fold gave Low an OFF threshold of 0.96 and 2.4x Medium's rate, not 6.7x;
* high-pass filter cut-off: ``f_hpf = hpf_hz_at_zero * exp(bias_hpf / hpf_code_scale)``, applied as a leak
  of the detector's reference towards the photoreceptor with ``tau_hpf = 1 / (2 pi f_hpf)``. The defaults
  (0.1 Hz, 15 codes) give 0.74 / 5.5 / 300 Hz for the High / Medium / Low presets (bias_hpf 30 / 60 / 120),
  chosen so that, as the paper describes its presets, Low fires on LED edges (rise times of tens of us)
  but hardly on scene edges (transitions of milliseconds at walking speed: about 1/100 of Medium's rate on
  the moving objects scene), while Medium and High fire on both. With Low's OFF detector silent, the
  high-pass is what re-arms its ON detector: during the LED's 200 us off gap (one base period of the
  interval protocol) the reference leaks down by ``1 - exp(-200 us / 534 us)`` = 31 % of the LED's log step,
  so a rising edge fires where that part exceeds ``theta_on``; the leak never crosses a threshold itself
  (it only moves ``V - R`` towards 0), so it makes no event of its own;
* refractory period: ``refractory_us_at_zero * exp(-bias_refr / refr_code_scale)`` (5 us at the factory
  bias, which the paper's presets and its published ``.bias`` files keep: ``bias_refr 0``). During it the
  change detector is held in reset and its reference restarts at the photoreceptor level when it ends
  (refractory mode "reset": Prophesee's bias manual, "the change detector is switched off after generating
  an event", https://docs.prophesee.ai/stable/hw/manuals/biases.html; IEBCS resets its reference at the end
  of refractory, ``neuromorphicsystems/IEBCS`` ``src/dvs_sensor.py``). No numeric IMX636 refractory is
  public; the value is derived from the events per LED edge. A step of log contrast ``dL`` into a settled
  pixel with photoreceptor constant ``tau`` fires at ``u1 = tau ln(dL / (dL - theta))``, and after each
  event again once the detector is released, while the rise left, ``dL exp(-(u + refr) / tau)``, still
  exceeds ``theta``: about ``min(dL / theta, 1 + (tau ln(dL / theta) - u1) / refr)`` events. A bright LED
  centre at 3 m (``dL`` about 7.5 over a 1200 lux room, ``tau`` = ``tau_min`` 3 us, theta_on 0.45 at
  Medium) needs ``refr`` below about 8 us (10 us with the former mapping's 0.25) for the bursts that real IMX636 LED recordings show and the
  paper expects (Sec. 4.1: an LED change "may generate more than one event"); a dim or far LED (``dL`` near
  theta) still fires once. 5 us gives 2 ON events per rising edge at that centre with margin for the
  threshold spread; it sits below the 10 us default (and lower bound of the 10-1000 us randomisation) of
  Prophesee's own event simulator (``prophesee-ai/openeb``,
  ``sdk/modules/core_ml/python/pypkg/metavision_core_ml/video_to_event/gpu_simulator.py``) and far below
  IEBCS's 100 us and v2e's 0.5 ms examples, which model slower (DAVIS-class) pixels. It is the main knob
  of the events per edge (with ``refr_code_scale`` and ``biases.bias_refr``); the former 40 us gave exactly
  one ON event per rising edge, and none when a falling edge's OFF tail still held the detector;
* fastest photoreceptor time constant (bias_fo): ``tau_min_us_at_zero * exp(-bias_fo / fo_code_scale)``.

The photoreceptor time constant depends on the pixel's current scene-referred illuminance ``E`` (lux for
a white Lambertian surface): ``tau = tau_at_ref_us * (E_ref / (E + E_dark)) ** tau_exponent`` clipped to
``[tau_min, tau_max]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..calibration import EVENT_HEIGHT, EVENT_WIDTH
from ..config import check_min
from ..errors import EvlcError
from ..kernels import pixel as kp


@dataclass(frozen=True)
class Biases:
    """IMX636 bias offsets from the factory default (Metavision ``.bias`` values)."""

    bias_diff_on: int = 0
    bias_diff_off: int = 0
    bias_hpf: int = 0
    bias_fo: int = 0
    bias_refr: int = 0

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("bias_diff_on", -150, 200), ("bias_diff_off", -150, 200), ("bias_hpf", 0, 255),
            ("bias_fo", -150, 200), ("bias_refr", -50, 255),
        ):
            v = getattr(self, name)
            if not lo <= v <= hi:
                raise ValueError(f"{name} = {v} is outside the IMX636's allowed range {lo}..{hi}")


@dataclass(frozen=True)
class BiasMapping:
    """Parameters of the bias-to-model mapping (see the module docstring)."""

    theta_on_at_zero_log: float = 0.10
    theta_off_at_zero_log: float = 0.10
    diff_code_scale: float = 40.0
    hpf_hz_at_zero: float = 0.1
    hpf_code_scale: float = 15.0
    refractory_us_at_zero: float = 5.0
    refr_code_scale: float = 80.0
    tau_min_us_at_zero: float = 3.0
    fo_code_scale: float = 60.0


@dataclass(frozen=True)
class SensorConfig:
    """The event sensor.

    Attributes:
        width, height: resolution in pixels.
        biases: bias offsets (the sensitivity presets set diff_on, diff_off and hpf).
        mapping: bias-to-model mapping.
        threshold_mismatch_frac: per-pixel fixed-pattern spread of thresholds (fraction, 1 sigma).
        threshold_noise_frac: per-crossing temporal threshold noise (fraction, 1 sigma).
        tau_at_ref_us: photoreceptor time constant at ``e_ref_lux``.
        e_ref_lux: reference illuminance of ``tau_at_ref_us``.
        tau_exponent: how fast the time constant falls with illuminance (1 = tau proportional to 1/E).
        tau_max_us: slowest photoreceptor time constant.
        e_dark_lux: dark-current equivalent illuminance added to every pixel.
        latency_us: fixed pixel and readout latency added to every timestamp.
        latency_jitter_us: timestamp jitter (1 sigma).
        refractory_mode: "reset" (the detector restarts from the photoreceptor level when the period
            ends, as in the real pixel) or "esim" (crossings inside the period move the reference).
        crossing: how the pixel kernel follows the photoreceptor through crossings: "fast" (the default:
            the crossing solver's own exponentials reused, its usual first step in closed form; within the
            timestamp resolution of "exact" on every case checked, see ``docs/crossing.md``) or "exact" (a
            fresh exp for the level at every crossing and refractory release; the reference in tests).
        scene_change_min_rel: smallest relative change of a pixel's scene illuminance that makes a new
            scene sample visit it (rendered scenes; 1e-3 is about 0.001 in log units).
        scene_band_frac: a pixel without LEDs is left alone while its scene stays inside a band of this
            fraction of its smallest possible threshold around its state (no crossing can happen there;
            when it is visited again its photoreceptor is taken to have followed the input). 0 visits a
            pixel on every change above ``scene_change_min_rel`` (slowest, exact); 0.9 (the default)
            visits mostly the pixels near an edge.
    """

    width: int = EVENT_WIDTH
    height: int = EVENT_HEIGHT
    biases: Biases = field(default_factory=Biases)
    mapping: BiasMapping = field(default_factory=BiasMapping)
    threshold_mismatch_frac: float = 0.03
    threshold_noise_frac: float = 0.02
    tau_at_ref_us: float = 40.0
    e_ref_lux: float = 1000.0
    tau_exponent: float = 0.5
    tau_max_us: float = 20000.0
    e_dark_lux: float = 0.05
    latency_us: float = 50.0
    latency_jitter_us: float = 1.0
    refractory_mode: Literal["reset", "esim"] = "reset"
    crossing: Literal["fast", "exact"] = "fast"
    scene_change_min_rel: float = 1e-3
    scene_band_frac: float = 0.9

    @property
    def theta_on_log(self) -> float:
        """Nominal ON threshold in log units."""
        m = self.mapping
        return m.theta_on_at_zero_log * math.exp(self.biases.bias_diff_on / m.diff_code_scale)

    @property
    def theta_off_log(self) -> float:
        """Nominal OFF threshold in log units."""
        m = self.mapping
        return m.theta_off_at_zero_log * math.exp(self.biases.bias_diff_off / m.diff_code_scale)

    @property
    def hpf_hz(self) -> float:
        """High-pass cut-off in Hz."""
        m = self.mapping
        return m.hpf_hz_at_zero * math.exp(self.biases.bias_hpf / m.hpf_code_scale)

    @property
    def refractory_us(self) -> float:
        """Refractory period in microseconds."""
        m = self.mapping
        return m.refractory_us_at_zero * math.exp(-self.biases.bias_refr / m.refr_code_scale)

    @property
    def tau_min_us(self) -> float:
        """Fastest photoreceptor time constant in microseconds."""
        m = self.mapping
        return m.tau_min_us_at_zero * math.exp(-self.biases.bias_fo / m.fo_code_scale)

    def tau_us(self, e_lux: np.ndarray) -> np.ndarray:
        """Photoreceptor time constant at a constant pixel illuminance, as the kernel has it
        (:func:`evlc_sim.kernels.pixel.k1_of`).

        Args:
            e_lux: (...) float64 scene-referred pixel illuminance (lux), the dark current not included.

        Returns:
            (...) float64 ``tau_at_ref_us * (e_ref_lux / (e_lux + e_dark_lux)) ** tau_exponent``, clipped to
            ``[tau_min_us, tau_max_us]`` (us).
        """
        e = np.asarray(e_lux, np.float64) + self.e_dark_lux
        tau = self.tau_at_ref_us * (self.e_ref_lux / e) ** self.tau_exponent
        return np.clip(tau, self.tau_min_us, self.tau_max_us)

    def params(self) -> np.ndarray:
        """The kernel's parameter vector (:mod:`evlc_sim.kernels.pixel` indices)."""
        p = np.zeros(kp.N_PARAMS)
        p[kp.P_E_DARK] = self.e_dark_lux
        p[kp.P_TAU_REF] = self.tau_at_ref_us
        p[kp.P_E_REF] = self.e_ref_lux
        p[kp.P_TAU_EXP] = self.tau_exponent
        p[kp.P_TAU_MIN] = self.tau_min_us
        p[kp.P_TAU_MAX] = self.tau_max_us
        p[kp.P_K2] = 2 * math.pi * self.hpf_hz * 1e-6 if self.hpf_hz > 0 else 0.0
        p[kp.P_REFRACTORY] = self.refractory_us
        p[kp.P_SIGMA_THETA] = self.threshold_noise_frac
        p[kp.P_LATENCY] = self.latency_us
        p[kp.P_LATENCY_JITTER] = self.latency_jitter_us
        p[kp.P_MIN_THETA_FRAC] = max(0.2, 1.0 - 6.0 * self.threshold_noise_frac)
        p[kp.P_REFR_MODE] = kp.REFR_RESET if self.refractory_mode == "reset" else kp.REFR_ESIM
        p[kp.P_BAND_FRAC] = self.scene_band_frac
        p[kp.P_REL_EPS] = self.scene_change_min_rel
        p[kp.P_LN_E_REF] = math.log(self.e_ref_lux)
        p[kp.P_CROSSING] = kp.CROSSING_FAST if self.crossing == "fast" else kp.CROSSING_EXACT
        return p

    def summary(self) -> dict[str, float]:
        """Derived model parameters, for reports and ``sequence.yaml``."""
        return {
            "theta_on_log": self.theta_on_log, "theta_off_log": self.theta_off_log, "hpf_hz": self.hpf_hz,
            "refractory_us": self.refractory_us, "tau_min_us": self.tau_min_us,
        }


def check_sensor_config(cfg: SensorConfig) -> None:
    """Raise EvlcError for physically meaningless settings."""
    if cfg.width <= 0 or cfg.height <= 0:
        raise EvlcError(f"sensor resolution must be positive, got {cfg.width}x{cfg.height}")
    if not (0 <= cfg.latency_us <= 1e6 and 0 <= cfg.latency_jitter_us <= 1e6):
        raise EvlcError("sensor.latency_us and sensor.latency_jitter_us must be in 0..1e6 us")
    if not 0.0 <= cfg.scene_band_frac < 1.0:
        raise EvlcError(f"sensor.scene_band_frac must be in [0, 1), got {cfg.scene_band_frac}")
    if cfg.scene_change_min_rel < 0:
        raise EvlcError(f"sensor.scene_change_min_rel must be >= 0, got {cfg.scene_change_min_rel}")
    check_min(cfg, ("tau_at_ref_us", "tau_max_us", "e_ref_lux"), where="sensor")
    check_min(cfg, ("e_dark_lux", "tau_exponent", "threshold_mismatch_frac", "threshold_noise_frac"), strict=False,
              where="sensor")
    if not cfg.tau_at_ref_us <= cfg.tau_max_us <= 1e7:
        raise EvlcError(f"sensor: need tau_at_ref_us <= tau_max_us <= 1e7 us, got {cfg.tau_at_ref_us} and "
                        f"{cfg.tau_max_us}")
