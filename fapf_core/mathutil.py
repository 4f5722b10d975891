"""Small numeric helpers shared by every plugin: angle wrapping and differential-drive mixing
(the scalar `clip` and `saturate_forward_first` are kernels, for the controllers' kernels)."""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel

Array = np.ndarray


def wrap(angle: Array | float) -> Array:
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def unit(angle: Array) -> Array:
    """Unit vectors (..., 2) at angles (...)."""
    out = np.empty((*np.shape(angle), 2))
    np.cos(angle, out=out[..., 0])
    np.sin(angle, out=out[..., 1])
    return out


def rotate(x: Array, y: Array, angle: Array) -> tuple[Array, Array]:
    """Vectors (x, y), each (B, K), turned counter-clockwise by angle (B,).

    With fixed vectors (sensor directions relative to the heading) this is the cheap way to
    their world directions: two trigonometric calls on (B,) instead of two on (B, K).
    """
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    return c * x - s * y, s * x + c * y


def mix(u_forward: Array, u_turn: Array) -> Array:
    """Right/left wheel commands (B, 2) from a forward and a CCW turning component."""
    out = np.empty((len(u_forward), 2))
    np.add(u_forward, u_turn, out=out[:, 0])
    np.subtract(u_forward, u_turn, out=out[:, 1])
    return out


@kernel
def clip(x: float, lo: float, hi: float) -> float:
    """x within [lo, hi] as np.minimum(np.maximum(x, lo), hi) gives it (a NaN stays NaN)."""
    low = x if x >= lo or math.isnan(x) else lo
    return low if low <= hi or math.isnan(low) else hi


@kernel
def saturate_forward_first(u_forward: float, u_turn: float, limit: float) -> tuple[float, float]:
    """Forward and turning parts whose mix stays within +-limit, the forward part first.

    Plain clipping of u_forward +- u_turn can cancel braking when turning saturates both
    wheels; here the turning part only gets the torque the forward part leaves free.
    """
    forward = clip(u_forward, -limit, limit)
    spare = limit - abs(forward)
    return forward, clip(u_turn, -spare, spare)
