"""Slow, obviously correct reference implementations that the fast kernels are compared with."""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erf

from evlc_sim.sim.emission import FootprintImager, LedOpticsConfig, scene_floor_lux


def prophesee_decode(events, width, num_bits, base_us=200, tolerance=0.1, gate="prophesee"):
    """Per-event Python version of Prophesee's ModulatedLightDetector acceptance rule.

    Returns a list of decoded IDs (or -1) per event.
    """
    tol = int(base_us * tolerance)
    gate_us = base_us - (tol if gate == "paper" else 0)
    last, nbits, cand = {}, {}, {}
    out = []
    for e in events:
        x, y, t, p = int(e["x"]), int(e["y"]), int(e["t"]), int(e["p"])
        if p == 0:
            out.append(-1)
            continue
        i = (x, y)
        dt = t - last.get(i, -(10**18))
        if dt <= gate_us:
            out.append(-1)
            continue
        last[i] = t
        res = -1
        if 2 * base_us - tol < dt < 2 * base_us + tol:
            nbits[i] = nbits.get(i, 0) + 1
        elif 3 * base_us - tol < dt < 3 * base_us + tol:
            n = nbits.get(i, 0)
            cand[i] = cand.get(i, 0) | (1 << n)
            nbits[i] = n + 1
        elif 4 * base_us - tol < dt < 4 * base_us + tol:
            if nbits.get(i, 0) == num_bits:
                res = cand.get(i, 0)
            nbits[i] = 0
            cand[i] = 0
        else:
            nbits[i] = 0
            cand[i] = 0
        out.append(res)
    return out


def brute_force_pixel(levels_t, levels_L, t_end, theta_on, theta_off, tau_of_L, dt=0.002):
    """Step one pixel with exact exponential updates every ``dt`` us; no hpf, noise or refractory.

    Args:
        levels_t: increasing times of input changes (first one is the start).
        levels_L: log input after each change.
        tau_of_L: function giving the photoreceptor time constant for a log input.

    Returns:
        (crossing times, polarities) as lists.
    """
    times, pols = [], []
    v = r = levels_L[0]
    t = levels_t[0]
    seg = 0
    while t < t_end:
        if seg + 1 < len(levels_t) and t >= levels_t[seg + 1]:
            seg += 1
        L = levels_L[seg]
        v = L + (v - L) * math.exp(-dt / tau_of_L(L))
        t += dt
        r = _esim_crossings(v, r, t, theta_on, theta_off, times, pols)
    return times, pols


def _esim_crossings(v, r, t, theta_on, theta_off, times, pols):
    """Move the reference r by +-theta towards v, appending one event per step; returns the new r."""
    while v - r >= theta_on:
        r += theta_on
        times.append(t)
        pols.append(1)
    while v - r <= -theta_off:
        r -= theta_off
        times.append(t)
        pols.append(0)
    return r


def ideal_led_events(t_edges, levels, x=0, y=0):
    """One ON event at each rising edge and one OFF at each falling edge of one pixel (integer us)."""
    from evlc_sim.events import make_events

    t = np.floor(np.asarray(t_edges)).astype(np.int64)
    p = np.asarray(levels, dtype=np.uint8)
    return make_events(np.full(len(t), x), np.full(len(t), y), t, p)


def evt3_decode_reference(words, width=1280, height=720):
    """Decode EVT 3.0 words one by one in plain Python, following the format page literally.

    Returns:
        (events as a list of (x, y, t, p), triggers as a list of (t, value, id)).
    """
    evs, trig = [], []
    th = tl = loops = y = base_x = vpol = 0
    have_th = False
    cd = False  # no row is known before the first ADDR_Y: such CD words are dropped
    for w in (int(v) for v in words):
        typ, payload = w >> 12, w & 0xFFF
        if typ == 0x8:
            if have_th and payload < th and th - payload >= 4095 - 10:
                loops += 1
            th, tl, have_th = payload, 0, True
            continue
        if not have_th:
            continue
        t = loops * (1 << 24) + th * 4096 + tl
        if typ == 0x6:
            tl = payload
        elif typ in (0x0, 0x1):
            y, cd = payload & 0x7FF, typ == 0x0
        elif typ == 0x2 and cd:
            x = payload & 0x7FF
            if x < width and y < height:
                evs.append((x, y, t, (payload >> 11) & 1))
        elif typ == 0x3:
            base_x, vpol = payload & 0x7FF, (payload >> 11) & 1
        elif typ in (0x4, 0x5):
            nb = 12 if typ == 0x4 else 8
            for b in range(nb):
                if cd and (payload >> b) & 1 and base_x + b < width and y < height:
                    evs.append((base_x + b, y, t, vpol))
            base_x += nb
        elif typ == 0xA:
            trig.append((t, payload & 1, (payload >> 8) & 0xF))
    return evs, trig


def evt2_decode_reference(words, width=1280, height=720):
    """Decode EVT 2.0 words one by one in plain Python (see :func:`evt3_decode_reference`)."""
    evs, trig = [], []
    th = loops = 0
    have_th = False
    for w in (int(v) for v in words):
        typ = w >> 28
        if typ == 0x8:
            v = w & 0x0FFFFFFF
            if have_th and v < th and th - v >= (1 << 28) - 1 - 10:
                loops += 1
            th, have_th = v, True
            continue
        if not have_th:
            continue
        t = loops * (1 << 34) + th * 64 + ((w >> 22) & 0x3F)
        if typ in (0, 1):
            x, y = (w >> 11) & 0x7FF, w & 0x7FF
            if x < width and y < height:
                evs.append((x, y, t, typ))
        elif typ == 0xA:
            trig.append((t, w & 1, (w >> 8) & 0x1F))
    return evs, trig


def brute_force_ramp_pixel(knots_t, knots_L, theta_on, theta_off, tau_us, k2=0.0, dt=0.001):
    """One pixel driven by a piecewise-linear log input, stepped every ``dt`` us (no noise, no refractory).

    The photoreceptor follows ``dV/dt = (L - V) / tau_us`` (constant tau), the reference leaks towards it
    with rate ``k2`` (1/us) and is moved by +-theta at each crossing (ESIM rule).

    Args:
        knots_t: increasing knot times (us); the input is linear between knots.
        knots_L: log input at the knots.

    Returns:
        (crossing times, polarities) as lists.
    """
    times, pols = [], []
    t = knots_t[0]
    v = r = knots_L[0]
    n = int(round((knots_t[-1] - knots_t[0]) / dt))
    grid = knots_t[0] + dt * np.arange(n + 1)
    L = np.interp(grid, knots_t, knots_L)
    a = math.exp(-dt / tau_us)
    for k in range(n):
        t = grid[k + 1]
        Lm = 0.5 * (L[k] + L[k + 1])
        v = Lm + (v - Lm) * a
        r += k2 * (v - r) * dt
        r = _esim_crossings(v, r, t, theta_on, theta_off, times, pols)
    return times, pols


def noise_bins_reference(key, b0, nb, bin_us, gcdf, gx0, gy0, gw, gh, gbound, gon, e_lux, width, params):
    """Per-candidate Python version of the thinned background-noise draw (kernels/noise.py).

    Returns a list of (t_us, flat pixel, polarity, group) tuples in bin then candidate order.
    """
    from evlc_sim.kernels.rng import uniform
    from evlc_sim.sim.noise import background_rates_hz

    total = float(gcdf[-1])
    lam = total * bin_us * 1e-6
    out = []
    for b in range(b0, b0 + nb):
        # Poisson count: chunks of mean <= 8, each by CDF inversion.
        n, c, rest = 0, 0, lam
        while rest > 0:
            lc = min(rest, 8.0)
            rest -= lc
            u = uniform(key, 2 * b, c)
            c += 1
            k, p = 0, math.exp(-lc)
            cdf = p
            while u > cdf and k < 200:
                k += 1
                p *= lc / k
                cdf += p
            n += k
        s = 2 * b + 1
        for j in range(n):
            u = [uniform(key, s, 8 * j + r) for r in range(6)]
            g = int(np.searchsorted(gcdf, u[0] * total, side="right"))
            x = int(gx0[g]) + min(int(u[1] * gw[g]), int(gw[g]) - 1)
            y = int(gy0[g]) + min(int(u[2] * gh[g]), int(gh[g]) - 1)
            t = b * bin_us + min(int(u[3] * bin_us), bin_us - 1)
            pix = y * width + x
            if gon[g] >= 0:
                p = int(u[5] < gon[g])
            else:
                on, off = background_rates_hz(np.array([e_lux[pix]]), params)
                r = float(on[0] + off[0])
                if u[4] * gbound[g] >= r:
                    continue
                p = int(u[5] * r < float(on[0]))
            out.append((t, pix, p, g))
    return out


def emit_sorted_reference(t, pix, p, src, t1, width):
    """Python version of ``kernels.emit.emit_sorted``: a stable sort by (t, pix, p), split at ``t1``.

    Returns:
        ``(records, pending)``: lists of (t, x, y, p, src) before ``t1`` and (t, pix, p, src) from ``t1`` on.
    """
    rows = sorted(range(len(t)), key=lambda i: (int(t[i]), int(pix[i]), int(p[i]), i))
    records = [(int(t[i]), int(pix[i]) % width, int(pix[i]) // width, int(p[i]), int(src[i]))
               for i in rows if t[i] < t1]
    pending = [(int(t[i]), int(pix[i]), int(p[i]), int(src[i])) for i in rows if t[i] >= t1]
    return records, pending


# -- LED footprints: the NumPy definition of what kernels/emission.footprints_kernel computes -------------
def psf_weights(du: np.ndarray, dv: np.ndarray, cfg: LedOpticsConfig, sigma_px: float | None = None) -> np.ndarray:
    """Share of an LED's flux landing on pixels at offsets (du, dv) from the LED centre.

    Args:
        du, dv: pixel-centre offsets from the sub-pixel LED centre, in pixels (any equal shapes).
        sigma_px: the LED's Gaussian core (with its defocus); default ``cfg.psf_sigma_px`` (in focus).

    Returns:
        Array of the same shape: Gaussian core integrated over the pixel area plus the halo and the
        diffraction spikes sampled at the pixel centre (each part integrates to its share of 1 over the
        plane).
    """
    s = (cfg.psf_sigma_px if sigma_px is None else sigma_px) * math.sqrt(2.0)
    gx = 0.5 * (erf((du + 0.5) / s) - erf((du - 0.5) / s))
    gy = 0.5 * (erf((dv + 0.5) / s) - erf((dv - 0.5) / s))
    a = cfg.halo_radius_px
    beta = 1.5
    halo = (beta - 1) / (math.pi * a * a) * (1 + (du * du + dv * dv) / (a * a)) ** (-beta)
    core = (1 - cfg.halo_fraction - cfg.streak_share) * gx * gy
    return core + cfg.halo_fraction * halo + cfg.streak_share * streak_weights(du, dv, cfg)


def streak_weights(du: np.ndarray, dv: np.ndarray, cfg: LedOpticsConfig) -> np.ndarray:
    """Density of the diffraction spikes at offsets (du, dv), normalised to 1 over the plane.

    Each of the ``streak_count`` rays carries ``1 / streak_count`` of it: linear density
    ``(falloff - 1) / s0 * (1 + s / s0) ** -falloff`` along the ray (``s >= 0``), times a unit Gaussian
    across it.

    Args:
        du, dv: pixel-centre offsets from the LED centre in pixels (equal shapes).

    Returns:
        Array of the same shape (per pixel, i.e. per unit area).
    """
    du = np.asarray(du, np.float64)
    dv = np.asarray(dv, np.float64)
    out = np.zeros(np.broadcast(du, dv).shape)
    n = cfg.streak_count
    if n == 0:
        return out
    s0, fall, sig = cfg.streak_scale_px, cfg.streak_falloff, cfg.streak_width_px
    norm = (fall - 1) / s0 / (math.sqrt(2 * math.pi) * sig) / n
    for phi in cfg.streak_angles_rad:
        c, sn = math.cos(phi), math.sin(phi)
        along = du * c + dv * sn
        across = dv * c - du * sn
        w = norm * (1 + np.maximum(along, 0.0) / s0) ** (-fall) * np.exp(-0.5 * (across / sig) ** 2)
        out += np.where(along >= 0, w, 0.0)
    return out


def streak_length_px(total_lux: float, need_lux: float, cfg: LedOpticsConfig) -> float:
    """Distance along a ray at which the spike's peak illuminance falls to ``need_lux`` (0 if never)."""
    n = cfg.streak_count
    if n == 0 or cfg.streak_fraction <= 0 or total_lux <= 0:
        return 0.0
    s0, fall, sig = cfg.streak_scale_px, cfg.streak_falloff, cfg.streak_width_px
    peak = total_lux * cfg.streak_fraction * (fall - 1) / s0 / (math.sqrt(2 * math.pi) * sig) / n
    if peak <= need_lux:
        return 0.0
    return min(s0 * ((peak / need_lux) ** (1 / fall) - 1), float(cfg.streak_max_length_px))


def _ray_pixels(u: float, v: float, phi: float, s_from: float, s_to: float, half_width: float,
                width: int, height: int) -> np.ndarray:
    """Flat indices of the pixels within ``half_width`` of a ray between distances ``s_from`` and ``s_to``."""
    c, sn = math.cos(phi), math.sin(phi)
    x_major = abs(c) >= abs(sn)
    # Walk the major axis one pixel at a time; cover the band across it on the minor axis.
    cm, cn = (c, sn) if x_major else (sn, c)
    p_m, p_n = (u, v) if x_major else (v, u)
    a, b = p_m + s_from * cm, p_m + s_to * cm
    major = np.arange(math.floor(min(a, b)), math.ceil(max(a, b)) + 1)
    centre = p_n + (major - p_m) * cn / cm
    hw = int(math.ceil(half_width / abs(cm))) + 1
    minor = np.round(centre)[:, None].astype(np.int64) + np.arange(-hw, hw + 1)[None, :]
    major = np.broadcast_to(major[:, None], minor.shape)
    xs, ys = (major, minor) if x_major else (minor, major)
    ok = (xs >= 0) & (xs < width) & (ys >= 0) & (ys < height)
    return (ys[ok] * width + xs[ok]).astype(np.int64)


def footprint(
    uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
    cfg: LedOpticsConfig, cutoff_log: float | None = None, e_floor_lux: float | None = None,
    sigma_px: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pixels one LED lights and the illuminance it adds to each.

    Args:
        uv: (2,) sub-pixel LED centre (x column, y row).
        total_lux: scene-referred illuminance summed over all pixels (from :func:`evlc_sim.sim.emission.image_leds`).
        scene_lux: (H*W,) scene illuminance per pixel (for the log-change cut-off).
        width, height: image size.
        cfg: optics parameters.
        cutoff_log: smallest kept log change (default ``cfg.cutoff_log``).
        e_floor_lux: darkest scene illuminance, which sizes the search square (default: the minimum of
            ``scene_lux``; pass it when imaging many LEDs on one scene to compute it once).
        sigma_px: the LED's Gaussian core (``LedImages.sigma_px``); default ``cfg.psf_sigma_px`` (in focus).

    Returns:
        ``(pix, lux)``: (K,) int64 flat pixel indices and (K,) float64 added illuminance, K may be 0.
    """
    cut = cfg.cutoff_log if cutoff_log is None else cutoff_log
    sigma = cfg.psf_sigma_px if sigma_px is None else float(sigma_px)
    if total_lux <= 0 or not np.all(np.isfinite(uv)):
        return np.zeros(0, np.int64), np.zeros(0)
    (x0, x1, y0, y1), rays = _footprint_extent(uv, total_lux, scene_lux, width, height, cfg, cut, e_floor_lux,
                                               sigma)
    u, v = float(uv[0]), float(uv[1])
    parts = []
    if x1 >= x0 and y1 >= y0:
        XX, YY = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
        parts.append((YY * width + XX).ravel().astype(np.int64))
    parts += rays
    if not parts:
        return np.zeros(0, np.int64), np.zeros(0)
    pix = np.unique(np.concatenate(parts)) if len(parts) > 1 else parts[0]
    if len(pix) == 0:
        return np.zeros(0, np.int64), np.zeros(0)
    w = total_lux * psf_weights((pix % width) - u, (pix // width) - v, cfg, sigma)
    keep = np.log1p(w / scene_lux[pix]) >= cut
    return pix[keep].astype(np.int64), w[keep]


def _footprint_extent(uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
                      cfg: LedOpticsConfig, cut: float, e_floor_lux: float | None, sigma_px: float
                      ) -> tuple[tuple[int, int, int, int], list[np.ndarray]]:
    """Where one LED's footprint can reach: the square ``(x0, x1, y0, y1)`` and the ray pixels beyond it.

    The square's radius is where the halo alone still exceeds the cut-off against the darkest scene
    illuminance within ``max_radius_px`` of the LED (the square never reaches farther); each diffraction
    spike reaching beyond it is rasterised as far as it can pass the cut-off against ``e_floor_lux`` (the
    darkest scene of the image, as the spikes are not bounded by the radius).
    """
    if e_floor_lux is None:
        e_floor_lux = scene_floor_lux(scene_lux)
    need = (math.exp(cut) - 1.0) * e_floor_lux
    u, v = float(uv[0]), float(uv[1])
    R = int(cfg.max_radius_px)
    cu, cv = int(math.floor(u)), int(math.floor(v))
    xs0, xs1, ys0, ys1 = max(cu - R, 0), min(cu + R + 1, width - 1), max(cv - R, 0), min(cv + R + 1, height - 1)
    need_sq = need
    if xs1 >= xs0 and ys1 >= ys0:
        local = float(scene_lux.reshape(height, width)[ys0:ys1 + 1, xs0:xs1 + 1].min())
        need_sq = (math.exp(cut) - 1.0) * max(local, e_floor_lux)
    a = cfg.halo_radius_px
    peak_halo = cfg.halo_fraction * total_lux * 0.5 / (math.pi * a * a)
    r_halo = a * math.sqrt(max((peak_halo / need_sq) ** (2 / 3) - 1, 0.0)) if peak_halo > need_sq else 0.0
    r = int(min(cfg.max_radius_px, max(4.0 * sigma_px + 2, r_halo + 1)))
    x0, x1 = max(int(math.floor(u)) - r, 0), min(int(math.floor(u)) + r + 1, width - 1)
    y0, y1 = max(int(math.floor(v)) - r, 0), min(int(math.floor(v)) + r + 1, height - 1)
    length = streak_length_px(total_lux, need, cfg)
    rays = []
    if length > r:
        rays = [_ray_pixels(u, v, float(phi), r - 1.0, length + 1.0, 3.0 * cfg.streak_width_px, width, height)
                for phi in cfg.streak_angles_rad]
    return (x0, x1, y0, y1), rays


def footprint_fast(
    uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
    cfg: LedOpticsConfig, cutoff_log: float | None = None, e_floor_lux: float | None = None,
    sigma_px: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`footprint` of one LED computed by the numba kernel (:class:`evlc_sim.sim.emission.FootprintImager`)."""
    pix, _, w = FootprintImager(width, height, cfg).footprints(
        np.asarray(uv, np.float64)[None, :], np.array([float(total_lux)]), scene_lux, cutoff_log, e_floor_lux,
        None if sigma_px is None else np.array([float(sigma_px)]))
    return pix, w


def brute_force_pixel_hpf(edges_t, edges_L, L0, t_end, theta_on, theta_off, k1_of_L, k2, refractory_us=0.0,
                          reset_mode=True, dt=0.02):
    """One pixel stepped every ``dt`` us: exact photoreceptor updates, the high-pass leak of the reference,
    the change detector's reset (reference to the photoreceptor level at each event) and its refractory
    period; no noise, no latency.

    Args:
        edges_t: increasing times (us) of the input changes; edges_L: log input after each.
        L0: log input before the first change (the pixel starts settled there).
        k1_of_L: photoreceptor rate (1/us) for a log input; k2: high-pass rate (1/us).
        reset_mode: hold the detector in reset for the refractory period (the reference follows the
            photoreceptor), as the IMX636 pixel; otherwise crossings inside the period are dropped.

    Returns:
        (event times (us), polarities) as lists.
    """
    times, pols = [], []
    v = r = L = L0
    t = 0.0
    e = 0
    last = -1e300
    leak = 1.0 - math.exp(-k2 * dt)
    while t < t_end:
        while e < len(edges_t) and edges_t[e] <= t:
            L = edges_L[e]
            e += 1
        v_new = L + (v - L) * math.exp(-dt * k1_of_L(L))
        r += (0.5 * (v + v_new) - r) * leak
        v = v_new
        t += dt
        if reset_mode and t < last + refractory_us:
            r = v
            continue
        d = v - r
        if d >= theta_on or d <= -theta_off:
            if t - last >= refractory_us:
                times.append(t)
                pols.append(1 if d > 0 else 0)
                last = t
            r = v
    return times, pols


def expose_reference(e_lux, key, scale, full_well_e, read_noise_e, black_dn, dn_per_e, poisson_below_e):
    """Pixel-by-pixel Python version of the frame kernel (kernels/frame.py: expose_kernel, stream 0).

    Each pixel: one hash of (key, 0, i); low 32 bits a normal deviate, high 32 bits a uniform; Poisson shot
    noise by CDF inversion below ``poisson_below_e`` electrons, its Gaussian limit above; saturation at the
    full well; 8-bit rounding of black level + electrons x gain.
    """
    from evlc_sim.kernels.rng import hash3, normal_from_bits

    out = np.empty(len(e_lux), np.uint8)
    for i, e in enumerate(np.asarray(e_lux, np.float64)):
        z = int(hash3(key, 0, i))
        g = float(normal_from_bits(np.uint64(z & 0xFFFFFFFF)))
        m = min(float(np.float32(e)) * scale, 4.0 * full_well_e)
        if m < poisson_below_e:
            u = (z >> 32) / 4294967296.0
            k, p = 0, math.exp(-m)
            c = p
            while u >= c and p > 0.0:
                k += 1
                p *= m / k
                c += p
            el = k + read_noise_e * g
        else:
            el = m + math.sqrt(m + read_noise_e**2) * g
        dn = black_dn + min(el, full_well_e) * dn_per_e
        out[i] = int(min(max(math.floor(dn + 0.5), 0.0), 255.0))
    return out
