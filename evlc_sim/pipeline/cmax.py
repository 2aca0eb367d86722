"""Contrast Maximization (paper Sec. 4.2): motion estimation per window, and motion compensation.

Estimation (:class:`ContrastMaximizer`): the events of a window are warped to its middle with

* ``"flow"``: 2-DOF feature flow, ``x' = x - tn v``, v in pixels per window (raw pixel coordinates);
* ``"rotation"``: 3-DOF rotation, ``x'^h ~ exp(tn omega^) x^h`` on calibrated (undistorted, normalised)
  coordinates, omega the camera's angular velocity in radians per window (exponential map), projected
  with the pinhole K;

where ``tn = (t - t_mid) / window`` is the time normalised per window. The image of warped events uses
the Gaussian approximation of the delta (epsilon = ``sigma_px`` = 1 px), the objective is its variance,
the gradient is analytic (:mod:`evlc_sim.kernels.cmax`), and SciPy's Newton-CG (at most ``max_iter`` = 50
iterations, the paper's setting) maximises it, with Hessian-vector products by a forward difference of
the analytic gradient along the unit direction (``hessp_step``; the Gaussian IWE is smooth, so the
difference is accurate). The solver sees parameters scaled so that a unit step moves the events by one
pixel RMS, which balances the rotation's roll against its pan and tilt. Each window starts from the better of zero and the previous
window's estimate; a cold start, or a warm one whose gain collapses against the previous window's (a motion
that reverses), is also solved coarse to fine from zero and the higher variance kept. At most ``max_events`` events per window are used (every k-th), sorted by pixel for
cache locality.

Compensation (:class:`MotionCompensator`): the per-window estimates are chained into a continuous map
from sensor pixels at time t to a *stabilised canvas* (the sensor plus a margin), so that a static LED
keeps its canvas pixel across windows and the decoder's per-pixel state keeps working on warped events.
When the canvas drifts by more than half its margin it is re-anchored and the decoder's live pixels
(those that can still continue a word) are moved with it (:meth:`MotionCompensator.reanchor_decoder`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..calibration import CameraCalibration
from ..errors import EvlcError
from ..events import EVENT_DTYPE
from ..geometry import exp_so3
from ..kernels.cmax import (
    bearing_table_kernel,
    canvas_events_kernel,
    iwe_variance_grad_kernel,
    rotate_points_kernel,
    splat_gaussian_kernel,
    warp_flow_kernel,
    warp_rotation_kernel,
)

Warp = Literal["flow", "rotation"]
WARPS: tuple[str, ...] = ("flow", "rotation")
N_PARAMS = {"flow": 2, "rotation": 3}
#: Canvas margin (pixels) around the sensor for the IWE; events warped beyond it are left out.
IWE_MARGIN_PX = 256


@dataclass(frozen=True)
class CMaxConfig:
    """Contrast Maximization parameters.

    Attributes:
        warp: motion model, "flow" (2-DOF) or "rotation" (3-DOF).
        sigma_px: standard deviation of the Gaussian that replaces the delta in the IWE (pixels).
        truncate_sigmas: the Gaussian is cut (continuously, by subtracting its value there) at this many
            sigmas: the footprint is ``2r+1`` pixels wide with ``r = round(truncate * sigma - 1/2)``; 2.5
            (a 5 x 5 footprint at sigma = 1) costs half of 3.5 (7 x 7) per event.
        max_events: events used per window (every k-th event when there are more).
        max_iter: Newton-CG iteration cap.
        xtol: Newton-CG convergence on the summed update, in pixels of event displacement (the solver
            works on parameters scaled so that a unit step moves the events by one pixel RMS).
        hessp_step: step of the finite-difference Hessian-vector product, in the same scaled units.
        min_events: fewer events than this give no estimate (zero motion, ``success`` False).
        coarse_sigmas_px: a cold start (no warm start better than zero motion) first solves on IWEs blurred
            by these sigmas in turn, coarse to fine, widening the basin of the right optimum for large
            motions (tens of pixels per window); the result competes with a plain solve from zero.
        restart_gain_frac: a warm start (the previous window's estimate) whose optimum gains less over zero
            motion (``variance / variance_zero - 1``) than this fraction of the previous window's gain is
            solved again cold (coarse to fine from zero) and the higher variance kept: a hand-held motion
            that reverses within a window leaves the warm start on a wrong local optimum.
    """

    warp: Warp = "flow"
    sigma_px: float = 1.0
    truncate_sigmas: float = 2.5
    max_events: int = 6000
    max_iter: int = 50
    xtol: float = 0.1
    hessp_step: float = 0.05
    min_events: int = 50
    coarse_sigmas_px: tuple[float, ...] = (16.0, 8.0, 4.0)
    restart_gain_frac: float = 0.5

    @property
    def footprint_radius_px(self) -> int:
        return self.radius_px(self.sigma_px)

    def radius_px(self, sigma_px: float) -> int:
        """Footprint half-width of the IWE Gaussian with ``sigma_px``."""
        return max(1, int(round(self.truncate_sigmas * sigma_px - 0.5)))

    def __post_init__(self) -> None:
        if not 1.5 <= self.truncate_sigmas <= 5:
            raise ValueError(f"truncate_sigmas must be in [1.5, 5], got {self.truncate_sigmas}")
        if self.warp not in WARPS:
            raise ValueError(f"warp must be one of {', '.join(WARPS)}, got {self.warp!r}")
        if not 0.2 <= self.sigma_px <= 5:
            raise ValueError(f"sigma_px must be in [0.2, 5], got {self.sigma_px}")
        if self.max_events < 10 or self.max_iter < 1:
            raise ValueError("max_events must be >= 10 and max_iter >= 1")
        if any(not 0.2 <= c <= 64 for c in self.coarse_sigmas_px):
            raise ValueError(f"coarse_sigmas_px must lie in [0.2, 64], got {self.coarse_sigmas_px}")
        if not 0 <= self.restart_gain_frac <= 1:
            raise ValueError(f"restart_gain_frac must be in [0, 1], got {self.restart_gain_frac}")


@dataclass
class CMaxResult:
    """One window's motion estimate.

    Attributes:
        warp: the motion model.
        theta: (2,) flow in pixels per window, or (3,) angular velocity in radians per window.
        t0_us, t1_us: the window.
        variance: IWE variance at ``theta``; variance_zero: at zero motion (the gain is their ratio).
        n_events: events used.
        n_iter, n_eval: Newton-CG iterations and objective evaluations (incl. Hessian products).
        success: the solver converged (at an optimum with a higher variance than zero motion; a cold start
            also tried coarse to fine and kept the better optimum).
        wall_ms: wall time of the estimate.
    """

    warp: str
    theta: np.ndarray
    t0_us: int
    t1_us: int
    variance: float = float("nan")
    variance_zero: float = float("nan")
    n_events: int = 0
    n_iter: int = 0
    n_eval: int = 0
    success: bool = False
    message: str = ""
    wall_ms: float = 0.0

    @property
    def window_us(self) -> int:
        return self.t1_us - self.t0_us

    @property
    def rate_per_s(self) -> np.ndarray:
        """``theta`` per second (px/s or rad/s)."""
        return self.theta * (1e6 / max(self.window_us, 1))

    def to_dict(self) -> dict:
        return {"warp": self.warp, "theta_per_window": [float(v) for v in self.theta],
                "rate_per_s": [float(v) for v in self.rate_per_s], "variance": self.variance,
                "variance_zero": self.variance_zero, "n_events": self.n_events, "n_iter": self.n_iter,
                "n_eval": self.n_eval, "success": self.success, "wall_ms": self.wall_ms}


@dataclass
class _Window:
    a: np.ndarray  # x (flow) or bearing x (rotation), float64
    b: np.ndarray
    tn: np.ndarray
    xw: np.ndarray = field(default=None)  # type: ignore[assignment]
    yw: np.ndarray = field(default=None)  # type: ignore[assignment]
    jac: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = len(self.tn)
        self.xw = np.empty(n)
        self.yw = np.empty(n)


class BearingTable:
    """Undistorted normalised coordinates of every sensor pixel (a look-up table built once).

    Args:
        cam: the camera.
    """

    def __init__(self, cam: CameraCalibration) -> None:
        self.cam = cam
        #: (H*W, 2) float32 interleaved (x/z, y/z): one look-up touches one cache line, and the 7 MB table
        #: stays in cache far better than float64 (float32 keeps 1e-4 px at f = 1650 px)
        self.table = np.empty((cam.width * cam.height, 2), np.float32)
        bearing_table_kernel(cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy, *map(float, cam.dist),
                             self.table)

    def lookup(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N,) integer pixels -> (N,) float64 normalised coordinates ``(x/z, y/z)``."""
        i = y.astype(np.int64) * self.cam.width + x.astype(np.int64)
        b = self.table[i]
        return b[:, 0].astype(np.float64), b[:, 1].astype(np.float64)


class ContrastMaximizer:
    """Per-window motion estimation by Contrast Maximization.

    Args:
        cam: event-camera calibration (intrinsics for the rotation warp; its area normalises the variance).
        cfg: parameters.
        bearings: a shared :class:`BearingTable` (built on first use of the rotation warp otherwise).
    """

    def __init__(self, cam: CameraCalibration, cfg: CMaxConfig = CMaxConfig(),
                 bearings: BearingTable | None = None) -> None:
        self.cam, self.cfg = cam, cfg
        self.area = float(cam.width * cam.height)
        self._bearings = bearings
        m = IWE_MARGIN_PX
        self._img = np.zeros((cam.height + 2 * m, cam.width + 2 * m))
        self._origin = (-m, -m)
        self._work = np.empty((4, 0, 0))
        self._foot = np.empty((2, 0), np.int64)
        self._prev: np.ndarray | None = None
        self._prev_gain = 0.0  # the previous window's variance gain over zero motion

    @property
    def n_params(self) -> int:
        return N_PARAMS[self.cfg.warp]

    @property
    def bearings(self) -> BearingTable:
        if self._bearings is None:
            self._bearings = BearingTable(self.cam)
        return self._bearings

    def reset(self) -> None:
        """Forget the previous window's estimate (the warm start)."""
        self._prev = None
        self._prev_gain = 0.0

    # -- windows ---------------------------------------------------------------------------------------
    def prepare(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, t0_us: int, t1_us: int) -> _Window:
        """Subsample, sort by pixel and normalise the time of one window's events.

        Args:
            x, y: (N,) pixel coordinates (integers of the sensor grid).
            t_us: (N,) int64 times inside ``[t0_us, t1_us]``.
            t0_us, t1_us: the window; times are normalised to ``(t - mid) / (t1 - t0)``.
        """
        if t1_us <= t0_us:
            raise EvlcError(f"CMax window must have positive length, got [{t0_us}, {t1_us}] us")
        n = len(t_us)
        step = max(1, -(-n // self.cfg.max_events))
        sel = slice(None, None, step)
        xs = np.asarray(x[sel])
        ys = np.asarray(y[sel])
        ts = np.asarray(t_us[sel], np.int64)
        order = np.argsort(ys.astype(np.int64) * self.cam.width + xs.astype(np.int64), kind="stable")
        xs, ys, ts = xs[order], ys[order], ts[order]
        mid = 0.5 * (t0_us + t1_us)
        tn = (ts - mid) / float(t1_us - t0_us)
        if self.cfg.warp == "flow":
            win = _Window(xs.astype(np.float64), ys.astype(np.float64), tn)
        else:
            bx, by = self.bearings.lookup(xs, ys)
            win = _Window(bx, by, tn)
        win.jac = np.empty((len(tn), 2, self.n_params))
        return win

    def warp(self, theta: np.ndarray, win: _Window) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Warp a prepared window: ``(x', y', d x'/d theta)`` with shapes (N,), (N,), (N, 2, D)."""
        th = np.asarray(theta, np.float64)
        if self.cfg.warp == "flow":
            warp_flow_kernel(win.a, win.b, win.tn, th[0], th[1], win.xw, win.yw, win.jac)
        else:
            c = self.cam
            warp_rotation_kernel(win.a, win.b, win.tn, th[0], th[1], th[2], c.fx, c.fy, c.cx, c.cy,
                                 win.xw, win.yw, win.jac)
        return win.xw, win.yw, win.jac

    def objective(self, theta: np.ndarray, win: _Window, sigma_px: float | None = None) -> tuple[float, np.ndarray]:
        """IWE variance and its analytic gradient at ``theta`` (the IWE blurred by ``sigma_px``, default
        ``cfg.sigma_px``).

        Returns:
            ``(variance, gradient)``: float and (D,) float64.
        """
        sigma = self.cfg.sigma_px if sigma_px is None else float(sigma_px)
        xw, yw, jac = self.warp(theta, win)
        grad = np.empty(self.n_params)
        ox, oy = self._origin
        n = len(xw)
        r = self.cfg.radius_px(sigma)
        nt = 2 * r + 1
        if self._work.shape[1] < n or self._work.shape[2] < nt:
            self._work = np.empty((4, max(n, self.cfg.max_events), nt))
            self._foot = np.empty((2, self._work.shape[1]), np.int64)
        var = iwe_variance_grad_kernel(xw, yw, jac, sigma, r, self.area, self._img, ox, oy, grad,
                                       self._work, self._foot)
        return float(var), grad

    def iwe(self, theta: np.ndarray, win: _Window) -> np.ndarray:
        """The image of warped events on the sensor grid, (height, width) float64 (for display)."""
        xw, yw, _ = self.warp(theta, win)
        img = np.zeros((self.cam.height, self.cam.width))
        splat_gaussian_kernel(xw, yw, self.cfg.sigma_px, self.cfg.footprint_radius_px, img, 0, 0)
        return img

    # -- estimation ------------------------------------------------------------------------------------
    def estimate(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, t0_us: int, t1_us: int,
                 theta0: np.ndarray | None = None) -> CMaxResult:
        """Estimate the window's motion.

        Args:
            x, y, t_us: (N,) the window's events.
            t0_us, t1_us: the window.
            theta0: initial guess; default: the better of zero and the previous window's estimate.

        Returns:
            :class:`CMaxResult`.
        """
        tic = time.perf_counter()
        D = self.n_params
        res = CMaxResult(self.cfg.warp, np.zeros(D), int(t0_us), int(t1_us), n_events=0)
        if len(t_us) < self.cfg.min_events:
            res.message = f"{len(t_us)} events, need {self.cfg.min_events}"
            res.wall_ms = (time.perf_counter() - tic) * 1e3
            return res
        win = self.prepare(x, y, t_us, t0_us, t1_us)
        res.n_events = len(win.tn)
        var0, _ = self.objective(np.zeros(D), win)
        res.variance_zero = var0
        # Parameters are scaled so that a unit step moves the events by about one pixel (RMS), which makes
        # ``xtol`` a displacement in pixels and balances e.g. roll against pan in the rotation warp.
        pscale = np.sqrt(np.mean(np.sum(win.jac * win.jac, axis=1), axis=0))
        pscale = np.where(pscale > 1e-12, pscale, 1.0)
        start, best = np.zeros(D), var0
        for c in (theta0, self._prev):
            if c is None:
                continue
            c = np.asarray(c, np.float64).copy()
            v, _ = self.objective(c, win)
            if v > best:
                start, best = c, v
        n_eval = 1 + sum(c is not None for c in (theta0, self._prev))
        theta, var, nit, ok, msg, ne = self._solve(win, start, pscale, None)
        n_eval += ne
        gain = var / var0 - 1 if var0 > 0 else 0.0
        weak = best != var0 and gain < self.cfg.restart_gain_frac * self._prev_gain
        if (best == var0 or weak) and self.cfg.coarse_sigmas_px:
            # A cold start (or a weak warm one): coarse to fine on blurred IWEs from zero, kept when it
            # reaches a higher variance.
            th = np.zeros(D)
            for sigma in self.cfg.coarse_sigmas_px:
                th, _, _, _, _, ne = self._solve(win, th, pscale, sigma)
                n_eval += ne
            th, v, nit_c, ok_c, msg_c, ne = self._solve(win, th, pscale, None)
            n_eval += ne
            if v > var:
                theta, var, nit, ok, msg = th, v, nit_c, ok_c, msg_c + " (coarse to fine)"
        res.theta = theta
        res.variance = var
        res.n_iter = nit
        res.n_eval = n_eval
        res.success = ok and var > var0
        res.message = msg
        self._prev = theta.copy()
        self._prev_gain = var / var0 - 1 if var0 > 0 else 0.0
        res.wall_ms = (time.perf_counter() - tic) * 1e3
        return res


    def _solve(self, win: _Window, start: np.ndarray, pscale: np.ndarray, sigma_px: float | None):
        """Newton-CG from ``start`` on the IWE blurred by ``sigma_px``: ``(theta, variance, iterations,
        converged, message, evaluations)``; never worse than the start."""
        from scipy.optimize import minimize

        best, g_best = self.objective(start, win, sigma_px)
        fscale = 1.0 / max(best, 1e-300)
        n_eval = [1]
        cache: dict[bytes, tuple[float, np.ndarray]] = {
            (start * pscale).tobytes(): (-best * fscale, -g_best * fscale / pscale)}

        def fg(z):
            key = z.tobytes()
            if key not in cache:
                n_eval[0] += 1
                v, g = self.objective(z / pscale, win, sigma_px)
                cache.clear()
                cache[key] = (-v * fscale, -g * fscale / pscale)
            return cache[key]

        h = self.cfg.hessp_step

        def hessp(z, p):
            norm = float(np.linalg.norm(p))
            if norm == 0.0:
                return np.zeros_like(p)
            g0 = fg(z)[1].copy()
            n_eval[0] += 1
            _, g1 = self.objective((z + (h / norm) * p) / pscale, win, sigma_px)
            return (-g1 * fscale / pscale - g0) * (norm / h)

        # Already converged (a warm start on steady motion)? The Newton step along the gradient, with the
        # curvature measured there, is below xtol: then the solver's line search would only fail slowly.
        z0 = start * pscale
        g = fg(z0)[1]
        curv = float(g @ hessp(z0, g))
        if curv > 0 and float(g @ g) / curv * float(np.abs(g).sum()) < self.cfg.xtol:
            return start, best, 0, True, "converged at the start", n_eval[0]
        out = minimize(fg, z0, jac=True, hessp=hessp, method="Newton-CG",
                       options={"maxiter": self.cfg.max_iter, "xtol": self.cfg.xtol})
        theta = np.asarray(out.x, np.float64) / pscale
        var = -float(out.fun) / fscale
        if var < best:  # never return something worse than the start
            theta, var = start, best
        return theta, var, int(out.nit), bool(out.success), str(out.message), n_eval[0]


class MotionCompensator:
    """Chains per-window motion estimates into stabilised canvas coordinates for the decoder.

    The canvas is the sensor grown by ``margin_px`` on each side. ``"flow"`` canvas coordinates are
    ``x - o(t) + margin`` with ``o`` the integrated flow (continuous, piecewise linear in time);
    ``"rotation"`` canvas coordinates are the pinhole projection of ``R_anchor_cam(t) b(x)`` plus the
    margin, with ``b`` the undistorted bearing and ``R_anchor_cam`` the integrated rotation.

    Args:
        cam: the event camera.
        warp: "flow" or "rotation".
        margin_px: canvas margin.
        bearings: shared bearing table (rotation).
    """

    def __init__(self, cam: CameraCalibration, warp: Warp, margin_px: int = 96,
                 bearings: BearingTable | None = None) -> None:
        if warp not in WARPS:
            raise EvlcError(f"unknown warp {warp!r}; choose one of {', '.join(WARPS)}")
        self.cam, self.warp, self.margin = cam, warp, int(margin_px)
        self.width = cam.width + 2 * self.margin
        self.height = cam.height + 2 * self.margin
        self.offset = np.zeros(2)  # flow: o at the start of the current window
        self.R = np.eye(3)  # rotation: R_anchor_cam at the start of the current window
        self._bearings = bearings
        self._theta = np.zeros(N_PARAMS[warp])
        self._t0 = 0
        self._T = 1
        self._out = np.empty(0, EVENT_DTYPE)
        self._empty = np.zeros((1, 2), np.float32)

    @property
    def bearings(self) -> BearingTable:
        if self._bearings is None:
            self._bearings = BearingTable(self.cam)
        return self._bearings

    def begin_window(self, t0_us: int, t1_us: int, theta: np.ndarray) -> None:
        """Set the motion of the window ``[t0_us, t1_us]`` (``theta`` per window, from :class:`ContrastMaximizer`)."""
        self._t0, self._T = int(t0_us), max(int(t1_us - t0_us), 1)
        self._theta = np.asarray(theta, np.float64)

    def end_window(self) -> None:
        """Integrate the current window's motion into the anchor."""
        if self.warp == "flow":
            self.offset = self.offset + self._theta
        else:
            self.R = self.R @ exp_so3(self._theta)

    def to_canvas(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sensor pixels at times ``t_us`` (inside the current window) to float canvas coordinates."""
        m = self.margin
        s = (np.asarray(t_us, np.int64) - self._t0) / self._T
        if self.warp == "flow":
            return x - (self.offset[0] + s * self._theta[0]) + m, y - (self.offset[1] + s * self._theta[1]) + m
        bx, by = self.bearings.lookup(np.asarray(x), np.asarray(y))
        c = self.cam
        n = len(bx)
        xr, yr = np.empty(n), np.empty(n)
        th = self._theta
        rotate_points_kernel(bx, by, np.asarray(t_us, np.int64), self._t0, self._T, th[0], th[1], th[2], 25,
                             self.R, c.fx, c.fy, c.cx + m, c.cy + m, xr, yr)
        return xr, yr

    def warp_events(self, ev: np.ndarray, on_only: bool = False) -> np.ndarray:
        """The current window's events (time-sorted :data:`EVENT_DTYPE`) on the canvas grid (rounded).

        Events that leave the canvas are dropped (and OFF events with ``on_only``, which the decoder
        ignores anyway); the order is kept, so the output is time-sorted.
        """
        if len(self._out) < len(ev):
            self._out = np.empty(max(len(ev), 2 * len(self._out)), EVENT_DTYPE)
        c = self.cam
        th = np.zeros(3)
        th[: len(self._theta)] = self._theta
        rot = self.warp == "rotation"
        lut = self.bearings.table if rot else self._empty
        n = canvas_events_kernel(ev, on_only, rot, lut, c.width, self._t0, self._T, th[0], th[1], th[2],
                                 float(self.offset[0]), float(self.offset[1]), self.R, 25, c.fx, c.fy, c.cx, c.cy,
                                 self.margin, self.width, self.height, self._out)
        return self._out[:n]

    def to_sensor(self, u: np.ndarray, v: np.ndarray, t_us: int) -> tuple[np.ndarray, np.ndarray]:
        """Canvas coordinates to (distorted) sensor pixels at time ``t_us`` of the current window."""
        m = self.margin
        s = (int(t_us) - self._t0) / self._T
        u = np.asarray(u, np.float64)
        v = np.asarray(v, np.float64)
        if self.warp == "flow":
            return u - m + self.offset[0] + s * self._theta[0], v - m + self.offset[1] + s * self._theta[1]
        c = self.cam
        R = self.R @ exp_so3(s * self._theta)
        b = np.stack([(u - m - c.cx) / c.fx, (v - m - c.cy) / c.fy, np.ones(len(u))], axis=1) @ R  # R^T b
        uv = c.project(b)
        return uv[:, 0], uv[:, 1]

    def drift_px(self) -> float:
        """How far the canvas has moved from the sensor (max over the corners and centre), pixels."""
        c = self.cam
        xs = np.array([0, c.width - 1, 0, c.width - 1, c.width // 2])
        ys = np.array([0, 0, c.height - 1, c.height - 1, c.height // 2])
        u, v = self.to_canvas(xs, ys, np.full(5, self._t0))
        if self.warp == "flow":
            u0, v0 = xs.astype(np.float64), ys.astype(np.float64)
        else:  # the rotation canvas is undistorted: compare with the identity rotation
            bx, by = self.bearings.lookup(xs, ys)
            u0, v0 = c.fx * bx + c.cx, c.fy * by + c.cy
        return float(np.max(np.hypot(u - self.margin - u0, v - self.margin - v0)))

    def reanchor(self) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """Re-centre the canvas on the sensor at the start of the current window.

        Returns:
            A function mapping old float canvas coordinates ``(u, v)`` to new ones, for the decoder's
            live pixels (:meth:`TimeMapDecoder.move_pixels`) and stored decodes. Flow re-anchors by an
            integer shift (exact on the pixel grid); rotation by the accumulated rotation.
        """
        m = self.margin
        c = self.cam
        if self.warp == "flow":
            s = np.round(self.offset)
            self.offset = self.offset - s

            def move(u, v):
                return np.asarray(u) + s[0], np.asarray(v) + s[1]
        else:
            R_old = self.R.copy()
            self.R = np.eye(3)

            def move(u, v):
                u = np.asarray(u, np.float64)
                v = np.asarray(v, np.float64)
                q = np.stack([(u - m - c.cx) / c.fx, (v - m - c.cy) / c.fy, np.ones(len(u))], axis=1) @ R_old
                zq = np.maximum(q[:, 2], 1e-6)
                return c.fx * q[:, 0] / zq + c.cx + m, c.fy * q[:, 1] / zq + c.cy + m
        return move

    def reanchor_decoder(self, dec, t_now_us: int) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """:meth:`reanchor` and move the decoder's live pixels with the canvas; returns the point map."""
        move = self.reanchor()
        src = dec.active_pixels(t_now_us)
        if len(src):
            u, v = move((src % self.width).astype(np.float64), (src // self.width).astype(np.float64))
            ui = np.floor(u + 0.5).astype(np.int64)
            vi = np.floor(v + 0.5).astype(np.int64)
            inside = (ui >= 0) & (ui < self.width) & (vi >= 0) & (vi < self.height)
            dst = np.where(inside, vi * self.width + ui, -1)
        else:
            dst = src
        dec.move_pixels(src, dst, t_now_us)
        return move
