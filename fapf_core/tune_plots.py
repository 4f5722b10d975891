"""Figures of a tuning run (PNG, matplotlib Agg): convergence, and fuzzy MFs before and after.

- `plot_convergence`: best-so-far and batch-mean fitness per iteration (log scale);
- `plot_membership_change`: the velocity and azimuth FLCs' membership functions at the base
  parameters and at the tuned ones, one row each (`fapf_core.fuzzy.plots.plot_memberships`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from .fuzzy.inference import Mamdani  # noqa: E402
from .fuzzy.pd import centres_from_ratios, pd_flc  # noqa: E402
from .fuzzy.plots import plot_memberships  # noqa: E402
from .params import build_params  # noqa: E402
from .registry import get_registry  # noqa: E402

FLCS = ("velocity", "azimuth")


def plot_convergence(
    history: Sequence[tuple[float, float]], path: str | Path, *, title: str = ""
) -> Path:
    """Best and mean fitness per iteration; `history` is OptimizeResult.history."""
    best, mean = (np.asarray(col, dtype=float) for col in zip(*history, strict=True))
    it = np.arange(1, len(best) + 1)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(it, best, lw=2, label="best so far")
    ax.plot(it, mean, lw=1, alpha=0.7, label="batch mean")
    positive = np.concatenate([best, mean]) > 0
    if positive.all():
        ax.set_yscale("log")
    ax.set(xlabel="iteration", ylabel="fitness (lower is better)", title=title or "convergence")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fuzzy_systems(values: Mapping[str, Any]) -> dict[str, Mamdani]:
    """The two FLCs (velocity, azimuth) of the `fuzzy` controller at parameters `values`."""
    model = get_registry().get("controller", "fuzzy").Params
    p: Any = build_params(model, values, source="fuzzy")
    systems = {}
    for flc in FLCS:
        centres = [
            centres_from_ratios(*(getattr(p, f"{flc}_{var}_{k}") for k in ("c3", "r2", "r1")))
            for var in ("e", "de", "u")
        ]
        systems[flc] = pd_flc(*centres, steepness=p.steepness, resolution=p.resolution)
    return systems


def plot_membership_change(
    before: Mapping[str, Any], after: Mapping[str, Any], path: str | Path
) -> Path:
    """Rows: velocity FLC before, after; azimuth FLC before, after (the fuzzy controller)."""
    old, new = fuzzy_systems(before), fuzzy_systems(after)
    rows = {f"{flc} {when}": s[flc] for flc in FLCS for when, s in (("base", old), ("tuned", new))}
    return plot_memberships(rows, path)
