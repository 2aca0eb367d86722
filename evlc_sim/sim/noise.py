"""Background activity and hot pixels of the IMX636, as functions of the pixel's illuminance.

Model (per pixel, scene-referred illuminance ``E`` in lux; rates in events per second):

* **shot noise**, dominant in the dark: ``r_shot(E) = r_ref * ((E_ref + E_floor) / (E + E_floor)) ** a``
  for each polarity, so ``r_shot(E_ref) = r_ref``. Defaults from the IEBCS noise maps measured by Joubert et
  al. 2021 (``neuromorphicsystems/IEBCS``, ``data/noise_{pos,neg}_*.npy``; per-pixel medians derived in
  ``../shared/reference/sensor-and-simulators.md`` section 5): ON about 5 Hz and OFF about 4 Hz at 0.1 lux,
  ON about 0.1 Hz and OFF almost 0 at 161 lux. ``a_on = 0.56`` fits 5 Hz -> 0.1 Hz over 0.1 -> 161 lux;
  ``a_off = 1.0`` makes OFF noise fall like ``1/E`` (0.004 Hz at 161 lux), as the maps show OFF noise
  vanishing in bright light [derived]. The ON/OFF ratio is therefore 1.25 at 0.1 lux and grows with light
  (about 100 at 1000 lux).
* **leak events** (ON only), dominant in bright light: the reset switch's junction leaks a parasitic
  photocurrent proportional to light, which drifts the detector's reference and fires ON events at
  ``r_leak(E) = leak_ref * E / E_leak_ref`` (Nozaki & Delbruck 2017, "Temperature and parasitic
  photocurrent effects in dynamic vision sensors", IEEE TED 64(8), leak rate linear in illuminance). Default
  0.08 Hz at 3000 lux, so that ON noise at 3 klux totals about 0.1 Hz as in the IEBCS maps (v2e's "typical"
  leak is 0.01-0.1 Hz).
* **threshold dependence**: both shot rates scale with ``(theta_ref / theta) ** theta_exponent`` (v2e's
  linear ``theta_nominal / theta_pixel`` factor by default), the leak rate with ``theta_ref / theta_on``
  (a constant drift crosses a larger threshold less often). ``theta_ref_log`` is the threshold at zero
  bias offsets, the setting the defaults describe; the paper's Low preset (OFF threshold about 0.96) thus
  has about 7x less OFF noise.
* **hot pixels**: a fixed set (``hot_pixel_fraction`` of the array, drawn once from the seed) fires at
  rates drawn log-uniformly in ``[hot_rate_min_hz, hot_rate_max_hz]`` with ``hot_on_fraction`` ON
  events, on top of its background (Prophesee's glossary: "Pixel generating spontaneous background
  activity"; the count and rates are assumptions, no public IMX636 figure is known).

``E`` is the scene illuminance of the pixel (``lux * albedo``): the LEDs' own pixels are dominated by LED
events and keep the background of the surface behind them. Noise events do not interact with the pixel's
change-detector state (no reset, no refractory), and bias_hpf does not change them. Events are drawn by
:mod:`evlc_sim.kernels.noise` (thinned Poisson per fixed time bin, keyed per bin), so a sequence gives
the same noise however it is cut into windows, at a cost proportional to the noise events (plus one pass
over the pixels whenever the illuminance map changes, to bound the rate of each 16 x 16 tile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..events import EVENT_DTYPE, SOURCE_HOT_PIXEL, SOURCE_NOISE
from ..kernels import noise as kn
from ..kernels.emit import EventBuffers, emit_sorted, empty_event_buffers
from ..kernels.rng import derive_key


@dataclass(frozen=True)
class NoiseConfig:
    """Background activity and hot pixels (see the module docstring for the model and its sources).

    Attributes:
        enabled: draw noise events at all.
        shot_on_hz_at_ref, shot_off_hz_at_ref: shot-noise rate per pixel at ``e_shot_ref_lux`` (Hz).
        e_shot_ref_lux: illuminance of the reference shot-noise rates.
        e_floor_lux: dark-current equivalent illuminance that caps the rates in total darkness.
        shot_on_exponent, shot_off_exponent: power-law exponents of the shot-noise rates in illuminance.
        leak_on_hz_at_ref: leak (ON) rate per pixel at ``e_leak_ref_lux`` (Hz), linear in illuminance.
        e_leak_ref_lux: illuminance of the reference leak rate.
        theta_ref_log: contrast threshold at which the reference rates hold (log units).
        theta_exponent: shot rates scale with ``(theta_ref_log / theta) ** theta_exponent``.
        tile_px: side of the tiles whose rate bounds drive the thinning (a speed knob; no effect on the
            statistics).
        hot_pixel_fraction: share of pixels that are hot.
        hot_rate_min_hz, hot_rate_max_hz: hot-pixel rates are log-uniform in this range.
        hot_on_fraction: share of ON events of a hot pixel.
    """

    enabled: bool = True
    shot_on_hz_at_ref: float = 5.0
    shot_off_hz_at_ref: float = 4.0
    e_shot_ref_lux: float = 0.1
    e_floor_lux: float = 0.05
    shot_on_exponent: float = 0.56
    shot_off_exponent: float = 1.0
    leak_on_hz_at_ref: float = 0.08
    e_leak_ref_lux: float = 3000.0
    theta_ref_log: float = 0.13
    theta_exponent: float = 1.0
    tile_px: int = 16
    hot_pixel_fraction: float = 2e-5
    hot_rate_min_hz: float = 10.0
    hot_rate_max_hz: float = 1000.0
    hot_on_fraction: float = 0.5

    def __post_init__(self) -> None:
        for name in ("shot_on_hz_at_ref", "shot_off_hz_at_ref", "leak_on_hz_at_ref", "shot_on_exponent",
                     "shot_off_exponent", "theta_exponent"):
            if getattr(self, name) < 0:
                raise ValueError(f"noise.{name} must be >= 0, got {getattr(self, name)}")
        for name in ("e_shot_ref_lux", "e_floor_lux", "e_leak_ref_lux", "theta_ref_log"):
            if getattr(self, name) <= 0:
                raise ValueError(f"noise.{name} must be > 0, got {getattr(self, name)}")
        if self.tile_px < 1:
            raise ValueError(f"noise.tile_px must be >= 1, got {self.tile_px}")
        if not 0 <= self.hot_pixel_fraction <= 0.01:
            raise ValueError(f"noise.hot_pixel_fraction must be in [0, 0.01], got {self.hot_pixel_fraction}")
        if not 0 < self.hot_rate_min_hz <= self.hot_rate_max_hz:
            raise ValueError("noise: need 0 < hot_rate_min_hz <= hot_rate_max_hz")
        if not 0 <= self.hot_on_fraction <= 1:
            raise ValueError(f"noise.hot_on_fraction must be in [0, 1], got {self.hot_on_fraction}")

    def rate_params(self, theta_on_log: float, theta_off_log: float) -> np.ndarray:
        """The kernel's rate-parameter vector for the given nominal thresholds (log units)."""
        p = np.zeros(kn.N_RATE_PARAMS)
        p[kn.R_SHOT_ON] = self.shot_on_hz_at_ref * (self.theta_ref_log / theta_on_log) ** self.theta_exponent
        p[kn.R_SHOT_OFF] = self.shot_off_hz_at_ref * (self.theta_ref_log / theta_off_log) ** self.theta_exponent
        p[kn.R_E_REF] = self.e_shot_ref_lux
        p[kn.R_E_FLOOR] = self.e_floor_lux
        p[kn.R_EXP_ON] = self.shot_on_exponent
        p[kn.R_EXP_OFF] = self.shot_off_exponent
        p[kn.R_LEAK_PER_LUX] = self.leak_on_hz_at_ref / self.e_leak_ref_lux * (self.theta_ref_log / theta_on_log)
        return p


def background_rates_hz(e_lux: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised background rates (the same formula as :func:`evlc_sim.kernels.noise.rate_on_off`).

    Args:
        e_lux: illuminance per pixel (any shape), lux.
        params: rate parameters from :meth:`NoiseConfig.rate_params`.

    Returns:
        ``(on_hz, off_hz)`` arrays of the shape of ``e_lux``.
    """
    e = np.maximum(np.asarray(e_lux, np.float64), 0.0)
    x = (params[kn.R_E_REF] + params[kn.R_E_FLOOR]) / (e + params[kn.R_E_FLOOR])
    on = params[kn.R_SHOT_ON] * x ** params[kn.R_EXP_ON] + params[kn.R_LEAK_PER_LUX] * e
    off = params[kn.R_SHOT_OFF] * x ** params[kn.R_EXP_OFF]
    return on, off


#: The pending outputs of :func:`emit_sorted`, unused here (every noise event lies before the interval end).
_NO_PENDING = empty_event_buffers()


@dataclass
class NoiseStats:
    """Ground-truth counters (events the pixels produced, before the readout)."""

    background_on: int = 0
    background_off: int = 0
    candidates: int = 0

    def to_dict(self) -> dict:
        return {"background_on": self.background_on, "background_off": self.background_off,
                "candidates": self.candidates}


class NoiseModel:
    """Background-activity and hot-pixel event source for one sequence.

    Args:
        cfg: noise configuration.
        width, height: sensor size in pixels.
        theta_on_log, theta_off_log: the sensor's nominal thresholds (log units).
        bin_us: length of the fixed time bins (the generator's footprint-update grid); the illuminance is
            constant inside a bin.
        rng: generator for the hot-pixel set and the hash key.
    """

    def __init__(self, cfg: NoiseConfig, width: int, height: int, theta_on_log: float, theta_off_log: float,
                 bin_us: int, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.width, self.height = int(width), int(height)
        self.bin_us = int(bin_us)
        self.params = cfg.rate_params(theta_on_log, theta_off_log)
        self.key = np.uint64(derive_key(rng))
        npx = self.width * self.height
        n_hot = int(round(cfg.hot_pixel_fraction * npx)) if cfg.enabled else 0
        self.hot_pix = np.sort(rng.choice(npx, size=n_hot, replace=False)).astype(np.int64)
        lo, hi = math.log(cfg.hot_rate_min_hz), math.log(cfg.hot_rate_max_hz)
        self.hot_rate_hz = np.exp(rng.uniform(lo, hi, n_hot))
        self.hot_events = np.zeros(n_hot, np.int64)
        self.stats = NoiseStats()
        t = cfg.tile_px
        self._tx, self._ty = (self.width + t - 1) // t, (self.height + t - 1) // t
        gx, gy = np.meshgrid(np.arange(self._tx) * t, np.arange(self._ty) * t)
        gx0 = np.concatenate([gx.ravel(), self.hot_pix % self.width]).astype(np.int64)
        gy0 = np.concatenate([gy.ravel(), self.hot_pix // self.width]).astype(np.int64)
        self._gx0, self._gy0 = gx0, gy0
        n_tiles = self._tx * self._ty
        self._gw = np.concatenate([np.minimum(t, self.width - gx0[:n_tiles]), np.ones(n_hot, np.int64)])
        self._gh = np.concatenate([np.minimum(t, self.height - gy0[:n_tiles]), np.ones(n_hot, np.int64)])
        self._gon = np.concatenate([np.full(n_tiles, kn.BACKGROUND), np.full(n_hot, cfg.hot_on_fraction)])
        self._n_tiles = n_tiles
        self._groups_for: np.ndarray | None = None
        self._gbound = np.zeros(0)
        self._gcdf = np.zeros(0)
        self._g_on_hz = self._g_off_hz = np.zeros(0)

    def _groups(self, e_lux: np.ndarray) -> None:
        """Rate bounds of the tiles for this illuminance map (cached while the same array comes back)."""
        if self._groups_for is e_lux:
            return
        emin = np.empty(self._n_tiles)
        emax = np.empty(self._n_tiles)
        kn.tile_extrema(e_lux, self.width, self.height, self.cfg.tile_px, emin, emax)
        # r_on is a power-law decrease plus a linear increase and r_off decreases, so shot(E_min) +
        # leak(E_max) bounds every pixel of a tile.
        on_lo, off_lo = background_rates_hz(emin, self.params)
        leak_extra = self.params[kn.R_LEAK_PER_LUX] * (np.maximum(emax, 0) - np.maximum(emin, 0))
        bound = on_lo + off_lo + leak_extra
        self._gbound = np.concatenate([bound * (1 + 1e-9), self.hot_rate_hz])
        self._gcdf = np.cumsum(self._gbound * self._gw * self._gh)
        n_hot = len(self.hot_pix)
        r_on, r_off = np.empty(self._n_tiles + n_hot), np.empty(self._n_tiles + n_hot)
        kn.uniform_tile_rates(emin, emax, self.params, r_on[: self._n_tiles], r_off[: self._n_tiles])
        r_on[self._n_tiles:] = np.nan
        r_off[self._n_tiles:] = np.nan
        self._g_on_hz, self._g_off_hz = r_on, r_off
        self._groups_for = e_lux

    def process(self, scene_lux: np.ndarray, t0_us: int, t1_us: int) -> tuple[np.ndarray, np.ndarray]:
        """Noise events in ``[t0_us, t1_us)``, both multiples of ``bin_us``.

        Args:
            scene_lux: (H*W,) float64 scene illuminance, constant over the interval.
            t0_us, t1_us: interval bounds in microseconds.

        Returns:
            ``(events, source)``: events sorted by (t, y, x, p) and (N,) int32 sources (SOURCE_NOISE or
            SOURCE_HOT_PIXEL).
        """
        if t0_us % self.bin_us or t1_us % self.bin_us:
            raise ValueError(f"noise interval [{t0_us}, {t1_us}) is not on the {self.bin_us} us bin grid")
        nb = (t1_us - t0_us) // self.bin_us
        if not self.cfg.enabled or nb <= 0:
            return np.zeros(0, EVENT_DTYPE), np.zeros(0, np.int32)
        e_lux = np.ascontiguousarray(scene_lux, dtype=np.float64)
        self._groups(e_lux)
        b0 = t0_us // self.bin_us
        counts = np.empty(nb, np.int64)
        kn.bin_counts(self.key, b0, float(self._gcdf[-1]) * self.bin_us * 1e-6, counts)
        m = int(counts.sum())
        out_t = np.empty(m, np.int64)
        out_pix = np.empty(m, np.int64)
        out_p = np.empty(m, np.uint8)
        out_g = np.empty(m, np.int64)
        n = kn.fill_bins(self.key, b0, counts, self.bin_us, self._gcdf, self._gx0, self._gy0, self._gw,
                         self._gh, self._gbound, self._gon, self._g_on_hz, self._g_off_hz, e_lux, self.width,
                         self.params,
                         out_t, out_pix, out_p, out_g)
        self.stats.candidates += m
        g = out_g[:n]
        hot = g >= self._n_tiles
        src = np.where(hot, np.int32(SOURCE_HOT_PIXEL), np.int32(SOURCE_NOISE))
        if len(self.hot_pix):
            self.hot_events += np.bincount(g[hot] - self._n_tiles, minlength=len(self.hot_pix))
        n_bg = n - int(np.count_nonzero(hot))
        n_on = int(np.count_nonzero(out_p[:n][~hot]))
        self.stats.background_on += n_on
        self.stats.background_off += n_bg - n_on
        # Sorted by (t, pixel, p), stably: the order of (t, y, x, p).
        ev = np.empty(n, EVENT_DTYPE)
        src_out = np.empty(n, np.int32)
        emit_sorted(EventBuffers(out_t[:n], out_pix[:n], out_p[:n], src), t1_us, self.width, ev, src_out, _NO_PENDING)
        return ev, src_out

    def ground_truth(self) -> dict:
        """The content of ``gt/noise.json``: model, hot-pixel list and event counts."""
        lux = [0.1, 1.0, 10.0, 100.0, 1000.0, 10000.0]
        on, off = background_rates_hz(np.array(lux), self.params)
        return {
            "enabled": self.cfg.enabled,
            "bin_us": self.bin_us,
            "rate_hz_per_pixel": [{"lux": l, "on": float(a), "off": float(b)} for l, a, b in zip(lux, on, off)],
            "background_events_on": self.stats.background_on,
            "background_events_off": self.stats.background_off,
            "hot_pixel_events": int(self.hot_events.sum()),
            "hot_pixels": [
                {"x": int(p % self.width), "y": int(p // self.width), "rate_hz": float(r),
                 "on_fraction": self.cfg.hot_on_fraction, "events": int(c)}
                for p, r, c in zip(self.hot_pix, self.hot_rate_hz, self.hot_events)
            ],
            "note": "counts of events the pixels produced, before the readout (which may drop some); "
                    "gt/event_source.hdf5 tags the written events (-2 noise, -3 hot pixel)",
        }
