"""Rigid transforms and rotations (4x4 homogeneous matrices, metres, radians).

Conventions: ``T_a_b`` maps points in frame b to frame a (``p_a = T_a_b @ p_b``). Cameras use the OpenCV
frame (x right, y down, z forward). The world frame is MuJoCo's: z up.
"""

from __future__ import annotations

import numpy as np


def make_transform(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """4x4 transform from a (3, 3) rotation and a (3,) translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform (..., 4, 4)."""
    R = T[..., :3, :3]
    t = T[..., :3, 3]
    out = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, t)
    out[..., 3, 3] = 1.0
    return out


def transform_points(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) transform to (N, 3) points."""
    return p @ T[:3, :3].T + T[:3, 3]


def skew(w: np.ndarray) -> np.ndarray:
    """(3, 3) cross-product matrix of a (3,) vector."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_so3(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix exp(phi^) of a (3,) rotation vector (Rodrigues)."""
    theta = float(np.linalg.norm(phi))
    K = skew(phi)
    if theta < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(theta) / theta * K + (1 - np.cos(theta)) / theta**2 * (K @ K)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """World-from-camera transform of an OpenCV camera at ``eye`` looking at ``target``.

    Args:
        eye: (3,) camera centre in world metres.
        target: (3,) point on the optic axis.
        up: (3,) world direction that appears up in the image (image y points away from it).

    Returns:
        (4, 4) ``T_world_cam``.
    """
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, np.array([1.0, 0.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return make_transform(np.stack([x, y, z], axis=1), np.asarray(eye, float))


def _so3_coefficients(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``sin(t)/t``, ``(1-cos t)/t^2``, ``(t - sin t)/t^3`` and ``t^2`` for (N,) angles, series near 0."""
    t2 = theta * theta
    small = theta < 1e-4
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - t2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    c = np.where(small, 1.0 / 6.0 - t2 / 120.0, (safe - np.sin(safe)) / safe**3)
    return a, b, c, t2


def _skew_many(phi: np.ndarray) -> np.ndarray:
    K = np.zeros((len(phi), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -phi[:, 2], phi[:, 1], -phi[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = phi[:, 2], -phi[:, 1], phi[:, 0]
    return K


def exp_so3_many(phi: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices exp(phi^) of (N, 3) rotation vectors (Rodrigues, vectorised)."""
    phi = np.asarray(phi, np.float64).reshape(-1, 3)
    if len(phi) == 1:  # (a live trajectory asks for one pose at a time: fewer NumPy calls)
        return exp_so3(phi[0])[None]
    a, b, _, _ = _so3_coefficients(np.linalg.norm(phi, axis=1))
    K = _skew_many(phi)
    return np.eye(3) + a[:, None, None] * K + b[:, None, None] * (K @ K)


def so3_right_jacobian(phi: np.ndarray) -> np.ndarray:
    """(N, 3, 3) right Jacobians of SO(3) at (N, 3) rotation vectors.

    The body-frame angular velocity of ``exp(phi(t)^)`` is ``J_r(phi) @ phi_dot``.
    """
    phi = np.asarray(phi, np.float64).reshape(-1, 3)
    _, b, c, _ = _so3_coefficients(np.linalg.norm(phi, axis=1))
    K = _skew_many(phi)
    return np.eye(3) - b[:, None, None] * K + c[:, None, None] * (K @ K)
