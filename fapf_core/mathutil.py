"""Small numeric helpers shared by every plugin: angle wrapping and differential-drive mixing."""

from __future__ import annotations

import numpy as np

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


def saturate_forward_first(u_forward: Array, u_turn: Array, limit: Array) -> tuple[Array, Array]:
    """Forward and turning parts (B,) whose mix stays within +-limit, the forward part first.

    Plain clipping of u_forward +- u_turn can cancel braking when turning saturates both
    wheels; here the turning part only gets the torque the forward part leaves free.
    """
    forward = np.minimum(np.maximum(u_forward, -limit), limit)
    spare = limit - np.abs(forward)
    return forward, np.minimum(np.maximum(u_turn, -spare), spare)


def mix_saturated(u_forward: Array, u_turn: Array, limit: Array) -> Array:
    """Wheel torques (B, 2) within +-limit that keep the forward (braking) part first."""
    return mix(*saturate_forward_first(u_forward, u_turn, limit))


def body_to_wheels(v: Array, omega: Array, wheel_radius: Array, half_track: Array) -> Array:
    """Wheel speeds (B, 2) [right, left] in rad/s that give body speed v and yaw rate omega."""
    return mix(v, half_track * omega) / wheel_radius[:, None]
