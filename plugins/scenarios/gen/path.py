"""A guaranteed path through an occupancy grid, for the clutter family: cells that keep the
robot's footprint from every filled square, joined start to goal, carved open where they are not.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


@cache
def disk(radius: float) -> np.ndarray:
    """Cell offsets whose square comes within `radius` (cells) of a cell's centre."""
    n = int(np.ceil(radius + 0.5))
    d = np.abs(np.arange(-n, n + 1)) - 0.5
    gap = np.maximum(d, 0)
    return np.hypot(gap[:, None], gap[None, :]) < radius


@cache
def _lattice(h: int, w: int, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 4-connected graph (CSR indices, indptr) of an h x w grid's cells that keep `radius`
    (cells) from its frame, and the cell index array."""
    frame = np.ones((h, w), bool)
    frame[1:-1, 1:-1] = False
    allowed = ~ndimage.binary_dilation(frame, disk(radius)).ravel()
    index = np.arange(h * w).reshape(h, w)
    pairs = [(index[:, :-1].ravel(), index[:, 1:].ravel()), (index[:-1].ravel(), index[1:].ravel())]
    src = np.concatenate([x[allowed[x] & allowed[y]] for x, y in pairs])
    dst = np.concatenate([y[allowed[x] & allowed[y]] for x, y in pairs])
    graph = csr_matrix((np.ones(2 * len(src)), (np.r_[src, dst], np.r_[dst, src])), (h * w,) * 2)
    return graph.indices, graph.indptr, index


def _cheapest(blocked: np.ndarray, radius: float, start: tuple, goal: tuple) -> list:
    """The 4-connected cells from start to goal, `radius` clear of the frame, that enter the
    fewest `blocked` cells (Dijkstra; a free step costs a thousandth of a blocked one)."""
    h, w = blocked.shape
    indices, indptr, index = _lattice(h, w, radius)
    cost = 1.0 + 1000.0 * blocked.ravel()
    graph = csr_matrix((cost[indices], indices, indptr), (h * w,) * 2)  # cost of entering
    first, last = int(index[start]), int(index[goal])
    parent = dijkstra(graph, indices=first, return_predecessors=True)[1].tolist()
    path = [last]
    while path[-1] != first:
        path.append(parent[path[-1]])
    return [divmod(cell, w) for cell in path]


def connected(free: np.ndarray, start: tuple, goal: tuple) -> bool:
    """Whether start and goal lie in one 4-connected region of `free` cells."""
    labels, _ = ndimage.label(free)
    return bool(labels[start]) and labels[start] == labels[goal]


def guarantee(grid: np.ndarray, field: np.ndarray, radius: float, start: tuple, goal: tuple) -> int:
    """Carve `grid` (inside the `field` mask) until its cells `radius` (cells) clear of every
    filled square join start and goal; the number of cells cleared."""
    reach = disk(radius)
    blocked = ndimage.binary_dilation(grid, reach)
    if connected(~blocked, start, goal):
        return 0
    path = np.zeros_like(grid)
    for cell in _cheapest(blocked, radius, start, goal):
        path[cell] = True
    clear = ndimage.binary_dilation(path, reach) & field & grid
    grid[clear] = False
    return int(clear.sum())
