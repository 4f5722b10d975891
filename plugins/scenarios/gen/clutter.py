"""BARN-style clutter: an occupancy grid grown by the cellular automaton of Perille et al.
(SSRR 2020, "Benchmarking Metric Ground Navigation"), with a guaranteed path.

A `width` x `length` field of `cell` squares is filled at random (probability `fill`), then
smoothed: a cell with more than 4 of its 8 neighbours filled fills, one with fewer than 2
empties (beyond the field's sides counts as filled, as in their generator).  The field lies
between an empty start zone and an empty goal zone (`approach` long), all inside a frame of
filled cells.  The path is guaranteed on the grid dilated by the footprint: cells whose centre
keeps footprint + half a cell from every filled square, 4-connected, join the start to the
goal.  Where they do not, the path that crosses the fewest blocked cells is carved open
(their generator carves too).
"""

from __future__ import annotations

import numpy as np

from fapf_core.errors import ConfigError
from fapf_core.params import param

from .common import FamilyParams, IntSpan, Layout, Span, integer, span, uniform


class Params(FamilyParams):
    """gen:clutter:N: BARN-style cellular-automaton clutter (a grid) with a guaranteed path."""

    fill: Span = span((0.10, 0.35), lo=0, hi=0.9, description="random fill before smoothing")
    smoothing: IntSpan = span((2, 4), lo=0, hi=20, description="cellular-automaton iterations")
    cell: float = param(0.15, lo=0.01, hi=2, unit="m", description="side of one grid cell")
    width: int = param(30, lo=3, hi=1000, description="field cells across")
    length: int = param(30, lo=1, hi=1000, description="field cells along the way")
    approach: float = param(1.5, lo=0.1, hi=50, unit="m", description="empty zone each end")


def smooth(field: np.ndarray) -> np.ndarray:
    """One cellular-automaton step: fill above 4 filled neighbours, empty below 2."""
    h, w = field.shape
    padded = np.zeros((h + 2, w + 2), np.int8)
    padded[[0, -1]] = 1  # beyond the sides counts as filled, beyond the ends as empty
    padded[1:-1, 1:-1] = field
    count = sum(
        padded[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
        if dy or dx
    )
    return np.where(count > 4, True, np.where(count < 2, False, field))


def layout(rng: np.random.Generator, p: Params, footprint: float, margin: float) -> Layout:
    zone = int(np.ceil(p.approach / p.cell))
    if p.width * p.cell < 2 * (footprint + p.cell):
        raise ConfigError("sources.gen.clutter", "width", "the field is narrower than the robot")
    if zone * p.cell < 2 * (footprint + margin) + p.cell:
        raise ConfigError("sources.gen.clutter", "approach", "no room for the robot at the ends")
    fill, steps = uniform(rng, p.fill), integer(rng, p.smoothing)
    field = rng.random((p.width, p.length)) < fill
    for _ in range(steps):
        field = smooth(field)
    grid = np.ones((p.width + 2, p.length + 2 * zone + 2), bool)  # [row y, column x]
    inner = np.zeros_like(grid)
    inner[1:-1, 1 + zone : 1 + zone + p.length] = True
    grid[1:-1, 1:-1] = False
    grid[1:-1, 1 + zone : 1 + zone + p.length] = field
    row = p.width // 2 + 1
    start, goal = (row, zone // 2 + 1), (row, grid.shape[1] - 2 - zone // 2)
    from .path import guarantee  # scipy, imported when a clutter world is made: a faster start

    carved = guarantee(grid, inner, footprint / p.cell + 0.5, start, goal)
    point = lambda rc: np.array([(rc[1] + 0.5) * p.cell, (rc[0] + 0.5) * p.cell])  # noqa: E731
    rows = [row.tobytes().decode() for row in np.where(grid[::-1], b"#", b".")]
    out = Layout(point(start), point(goal), 0.0, float(p.cell * (goal[1] - start[1])))
    out.grid = {"origin": [0.0, 0.0], "resolution": p.cell, "rows": rows}
    out.note = (
        f"cellular-automaton clutter, fill {fill:.2f}, {steps} smoothing steps, "
        f"{grid[inner].mean():.2f} of the field filled, {carved} cells carved for the path"
    )
    return out
