"""Defuzzifiers on a discrete output universe, batch first: agg (B, N) on a grid (N,) -> (B,).

The aggregated set is read as the piecewise-linear curve through its grid values (as
scikit-fuzzy does), so areas and moments are trapezoid-rule integrals.  Where the set is empty
(no rule fired) every defuzzifier returns `default` instead of NaN.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray
EMPTY = 1e-12  # an aggregated area at or below this (times the universe width) counts as empty


def trapezoid_weights(grid: Array) -> tuple[Array, Array]:
    """Weights w_a, w_m with area = agg @ w_a and first moment = agg @ w_m, exactly."""
    h = np.diff(grid)
    area = np.zeros_like(grid)
    area[:-1] += h / 2
    area[1:] += h / 2
    moment = np.zeros_like(grid)
    moment[:-1] += h * (2 * grid[:-1] + grid[1:]) / 6
    moment[1:] += h * (grid[:-1] + 2 * grid[1:]) / 6
    return area, moment


def from_moments(area: Array, moment: Array, width: float, default: float) -> Array:
    """Centroid moment / area, with `default` where the area is empty."""
    out = np.full(np.shape(area), float(default))
    return np.divide(moment, area, out=out, where=area > EMPTY * width)


def centroid(grid: Array, agg: Array, default: float) -> Array:
    """Centre of gravity of the aggregated set."""
    w_a, w_m = trapezoid_weights(grid)
    return from_moments(agg @ w_a, agg @ w_m, float(grid[-1] - grid[0]), default)


def bisector(grid: Array, agg: Array, default: float) -> Array:
    """The point that splits the area in two halves (linear within the grid cell)."""
    seg = np.diff(grid) * (agg[:, :-1] + agg[:, 1:]) / 2
    cum = np.concatenate((np.zeros((agg.shape[0], 1)), np.cumsum(seg, axis=1)), axis=1)
    half = cum[:, -1:] / 2
    i = np.clip(np.argmax(cum >= half, axis=1), 1, len(grid) - 1)
    lo = np.take_along_axis(cum, (i - 1)[:, None], axis=1)[:, 0]
    hi = np.take_along_axis(cum, i[:, None], axis=1)[:, 0]
    frac = (half[:, 0] - lo) / np.where(hi > lo, hi - lo, 1.0)
    x = grid[i - 1] + frac * (grid[i] - grid[i - 1])
    return np.where(cum[:, -1] > EMPTY * float(grid[-1] - grid[0]), x, default)


def mean_of_maximum(grid: Array, agg: Array, default: float) -> Array:
    """Mean of the grid points where the aggregated set is highest."""
    top = agg.max(axis=1, keepdims=True)
    at_max = (agg >= top - 1e-12).astype(float)
    x = (at_max @ grid) / at_max.sum(axis=1)
    return np.where(top[:, 0] > EMPTY, x, default)


def weighted_average(strengths: Array, centres: Array, default: float) -> Array:
    """Sum of output-label centres weighted by their firing strengths (B, K); centres (P, K)."""
    total = strengths.sum(axis=1)
    fired = total > EMPTY
    return np.where(fired, (strengths * centres).sum(axis=1) / np.where(fired, total, 1.0), default)


GRID_METHODS = {"centroid": centroid, "bisector": bisector, "mom": mean_of_maximum}
METHODS = (*GRID_METHODS, "weighted_average")
