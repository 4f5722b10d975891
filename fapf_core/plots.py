"""Figures of an episode like the paper's Figs 13-21: the map with paths, and the time series."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from PIL import Image  # noqa: E402

from .episode import EpisodeResult  # noqa: E402
from .world import World  # noqa: E402


def draw_world(ax: Axes, world: World, t: float = 0.0) -> None:
    """Obstacles (grey), moving obstacles at time t (orange) and their paths (dotted)."""
    for x, y, r in world.circles:
        ax.add_patch(plt.Circle((x, y), r, color="0.45"))
    for poly in world.polygons:
        ax.add_patch(plt.Polygon(poly, closed=True, color="0.45"))
    for group in world.segment_groups:
        if (group >= 0).sum() == 1:  # a zero-thickness wall
            seg = world.segments[group[0]]
            ax.plot(seg[[0, 2]], seg[[1, 3]], color="0.45", lw=2)
    for radius, path in world.movers:
        ax.plot(path.points[:, 0], path.points[:, 1], ":", color="tab:orange", lw=0.8)
        ax.add_patch(plt.Circle(tuple(path.position(t)), radius, color="tab:orange", alpha=0.7))
    x0, y0, x1, y1 = world.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_episode(
    result: EpisodeResult, path: str | Path, episode: int = 0, title: str = ""
) -> None:
    """Write a PNG: map with true and odometry paths, velocity, azimuth and X/Y error series."""
    tr = result.trajectory
    end = int(result.end_step[episode])
    world = World.from_scenario(result.scenario)
    t = tr["t"][:end, episode]
    pose, odom, goal = (
        tr["pose"][:end, episode],
        tr["odom"][:end, episode],
        tr["goal"][:end, episode],
    )
    fig = plt.figure(figsize=(13, 7), constrained_layout=True)
    grid = fig.add_gridspec(4, 2, width_ratios=(1.25, 1))
    ax = fig.add_subplot(grid[:, 0])
    draw_world(ax, world, float(t[-1]) if len(t) else 0.0)
    ax.plot(pose[:, 0], pose[:, 1], "-", color="tab:blue", label="true path")
    ax.plot(odom[:, 0], odom[:, 1], "--", color="tab:green", label="odometry")
    ax.plot(goal[:, 0], goal[:, 1], ":", color="tab:red", lw=1)
    start = result.scenario.start.pose
    ax.plot(start[0], start[1], "o", color="k", label="start")
    ax.plot(goal[-1, 0], goal[-1, 1], "*", color="tab:red", ms=14, label="goal")
    reason = result.metrics["reason"][episode]
    elapsed = result.metrics["time"][episode]
    ax.set_title(title or f"{result.scenario.name}: {reason} after {elapsed:.1f} s")
    ax.legend(loc="best", fontsize=8)
    series = (
        ("velocity (m/s)", tr["v_ref"][:end, episode], tr["velocity"][:end, episode, 0]),
        ("azimuth (rad)", tr["theta_ref"][:end, episode], odom[:, 2]),
        ("X error (m)", None, goal[:, 0] - pose[:, 0]),
        ("Y error (m)", None, goal[:, 1] - pose[:, 1]),
    )
    for row, (label, reference, actual) in enumerate(series):
        axis = fig.add_subplot(grid[row, 1])
        if reference is not None:
            axis.plot(t, reference, color="tab:red", lw=1, label="reference")
        axis.plot(
            t, actual, color="tab:blue", lw=1, label="measured" if reference is not None else None
        )
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
        if reference is not None:
            axis.legend(fontsize=7, loc="upper right")
    axis.set_xlabel("time (s)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def animate_episode(
    result: EpisodeResult, path: str | Path, episode: int = 0, frames: int = 80
) -> None:
    """Write a GIF of the robot moving through the world (moving obstacles move too).

    The static picture is rendered once; each frame restores it and draws only what moves.
    """
    tr = result.trajectory
    end = int(result.end_step[episode])
    world = World.from_scenario(result.scenario)
    pose, t, goal = tr["pose"][:end, episode], tr["t"][:end, episode], tr["goal"][:end, episode]
    fig, ax = plt.subplots(figsize=(6, 6))
    draw_world(ax, world.static_only(), 0.0)
    ax.set_title(" ")
    movers = [Circle((0, 0), r, color="tab:orange", alpha=0.7) for r, _ in world.movers]
    for patch in movers:
        ax.add_patch(patch)
    (trail,) = ax.plot([], [], color="tab:blue")
    body = Circle((0, 0), float(result.robot_radius[episode]), fill=False, color="tab:blue")
    ax.add_patch(body)
    (target,) = ax.plot([], [], "*", color="tab:red", ms=12)
    moving = [*movers, trail, body, target, ax.title]
    for artist in moving:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]
    images = []
    for k in np.unique(np.linspace(0, end - 1, min(frames, end)).astype(int)):
        for patch, (_, motion) in zip(movers, world.movers, strict=True):
            patch.set_center(tuple(motion.position(float(t[k]))))
        trail.set_data(pose[: k + 1, 0], pose[: k + 1, 1])
        body.set_center(tuple(pose[k, :2]))
        target.set_data([goal[k, 0]], [goal[k, 1]])
        ax.set_title(f"{result.scenario.name}  t = {t[k]:.1f} s")
        canvas.restore_region(background)  # type: ignore[attr-defined]
        for artist in moving:
            ax.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
        images.append(Image.fromarray(rgba[..., :3].copy()).quantize(colors=64))
    plt.close(fig)
    images[0].save(path, save_all=True, append_images=images[1:], duration=80, loop=0)
