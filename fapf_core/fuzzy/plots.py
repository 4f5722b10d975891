"""Figures of a fuzzy system, written as PNG (matplotlib, Agg backend).

- `plot_memberships`: every variable's labels over its universe (like the paper's Fig. 8);
- `plot_surface`: the control surface u(x1, x2) of a two-input system;
- `plot_activations`: the rule activations of a two-input base at one input, as a heatmap.

Systems with per-item MF parameters are drawn for item `item` (default 0).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .inference import Mamdani  # noqa: E402
from .variables import Variable  # noqa: E402


def _row(values: np.ndarray, item: int) -> np.ndarray:
    return values[min(item, values.shape[0] - 1)]


def _draw_variable(ax: plt.Axes, var: Variable, item: int) -> None:
    grid = var.grid(401)
    for label, curve in zip(var.labels, _row(var.on_grid(grid), item), strict=True):
        (line,) = ax.plot(grid, curve, lw=1.5)
        peak = grid[int(np.argmax(curve))]
        ax.text(peak, 1.04, label, ha="center", fontsize=8, color=line.get_color())
    ax.set(xlim=(var.lo, var.hi), ylim=(0, 1.15), xlabel=var.name, ylabel="membership")
    ax.grid(alpha=0.3)


def plot_memberships(systems: Mapping[str, Mamdani], path: str | Path, *, item: int = 0) -> Path:
    """One row per system (e.g. velocity, azimuth FLC), one panel per variable."""
    rows = len(systems)
    cols = max(len(s.inputs) + 1 for s in systems.values())
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for r, (name, system) in enumerate(systems.items()):
        for c, var in enumerate((*system.inputs, system.output)):
            _draw_variable(axes[r, c], var, item)
            axes[r, c].set_title(f"{name}: {var.name}")
    return _save(fig, path)


def plot_surface(
    system: Mamdani, path: str | Path, *, title: str = "", n: int = 61, item: int = 0
) -> Path:
    """u over the two inputs' universes, as a 3-D surface."""
    a, b = system.inputs
    x1, x2 = np.meshgrid(a.grid(n), b.grid(n))
    fig = plt.figure(figsize=(6, 4.8))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(x1, x2, _surface(system, x1, x2, item), cmap="viridis", lw=0)
    ax.set(xlabel=a.name, ylabel=b.name, zlabel=system.output.name, title=title)
    return _save(fig, path)


def _batch(system: Mamdani) -> int:
    return max(system.out_mf.shape[0], *(var.batch for var in system.inputs))


def _surface(system: Mamdani, x1: np.ndarray, x2: np.ndarray, item: int) -> np.ndarray:
    """Shared MFs: one batched call; per-item MFs: one call per point, keeping item `item`."""
    size = _batch(system)
    if size == 1:
        return system(x1.ravel(), x2.ravel()).reshape(x1.shape)
    points = zip(x1.ravel(), x2.ravel(), strict=True)
    values = [system(np.full(size, p), np.full(size, q))[item] for p, q in points]
    return np.array(values).reshape(x1.shape)


def plot_activations(
    system: Mamdani, x1: float, x2: float, path: str | Path, *, title: str = "", item: int = 0
) -> Path:
    """Heatmap of the rule activations at (x1, x2): rows are the first input's labels."""
    rows, cols = system.rules.inputs
    size = _batch(system)
    alpha = _row(system.activations(np.full(size, x1), np.full(size, x2)), item)
    grid = np.zeros((len(rows), len(cols)))
    for (i, j), a in zip(system.rules.antecedents.tolist(), alpha, strict=True):
        grid[i, j] = a
    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    image = ax.imshow(grid, cmap="Oranges", vmin=0, vmax=1)
    labels = system.rules.grid()
    for i in range(len(rows)):
        for j in range(len(cols)):
            ax.text(j, i, f"{labels[i][j]}\n{grid[i, j]:.2f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(cols)), cols)
    ax.set_yticks(range(len(rows)), rows)
    a, b = system.inputs
    ax.set(
        xlabel=b.name,
        ylabel=a.name,
        title=title or f"rule activations at {a.name}={x1:.3g}, {b.name}={x2:.3g}",
    )
    fig.colorbar(image, ax=ax, label="firing strength")
    return _save(fig, path)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
