"""The four plugin interfaces and the arrays that flow between them (batch axis first, SI units).

One control period of an episode is::

    obs = robot.sense(); ref = planner.plan(obs)
    cmd = controller.control(ref, obs); robot.act(cmd)

Every array has a leading batch axis B: B episodes of one scenario, with B parameter sets, step
together.  Angles are radians, counter-clockwise from +x, wrapped to (-pi, pi].
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from .params import Params, coerce_params, stack

Array = np.ndarray
CommandKind = Literal["torque", "wheel_speed"]
# Ray groups: the limits sit between the angles layouts use (0, 22.5, 30, 45, 60, 67.5, 90 deg;
# 135 and 180 deg look back), so that angles given to a few decimals group the same.
FRONT = np.radians(15)  # rays this close to the heading look ahead
SIDE = np.radians(100)  # rays up to this far from it (and not ahead) look sideways
FORWARD = np.radians(50)  # rays this close to the heading see what the robot drives into


@dataclass
class Observation:
    """What a robot tells planner and controller: odometry, not the true pose."""

    t: Array  # (B,) s
    pose: Array  # (B, 3) odometry estimate x, y, theta
    velocity: Array  # (B, 2) measured v (m/s), omega (rad/s) from the encoders
    ir: Array  # (B, K) IR ranges, m; ir_max where nothing is seen
    ir_angles: Array  # (B, K) sensor directions relative to the heading, rad
    ir_max: Array  # (B,) sensor range, m
    goal: Array  # (B, 2) goal position, m
    # (4, B, K) which rays look front, right, left, forward: ray_groups(ir_angles), which a robot
    # with a fixed layout may hand over once computed; else computed at the first use
    ir_groups: Array | None = None

    # The paper's groups (S1 front; S2, S3 right; S4, S5 left) by direction, not by position,
    # so that any layout and order works: front within FRONT of the heading, a side out to SIDE
    # (rays further back are left out); inf where a group has no ray.

    @property
    def front(self) -> Array:
        """Front distance (B,): the nearest reading within FRONT of the heading (S1)."""
        return self._nearest(0)

    @property
    def right(self) -> Array:
        """Right distance (B,): the nearest reading right of the front, out to SIDE (S2, S3)."""
        return self._nearest(1)

    @property
    def left(self) -> Array:
        """Left distance (B,): the nearest reading left of the front, out to SIDE (S4, S5)."""
        return self._nearest(2)

    @property
    def forward(self) -> Array:
        """Forward distance (B,): the nearest reading within FORWARD of the heading (S1, S2,
        S4), what a braking robot must stop short of."""
        return self._nearest(3)

    def _nearest(self, group: int) -> Array:
        if self.ir_groups is None:
            self.ir_groups = ray_groups(self.ir_angles)
        return self.ir.min(axis=1, where=self.ir_groups[group], initial=np.inf)


def ray_groups(angles: Array) -> Array:
    """Which rays (B, K) look front, right, left and forward: (4, B, K) bool (see Observation)."""
    ahead = np.abs(angles) <= FRONT
    side = ~ahead & (np.abs(angles) <= SIDE)
    return np.stack((ahead, side & (angles < 0), side & (angles > 0), np.abs(angles) <= FORWARD))


@dataclass
class Reference:
    """A planner's output: the speed and heading the motion controllers should track."""

    v: Array  # (B,) m/s
    theta: Array  # (B,) rad
    extras: dict[str, Array] = field(default_factory=dict)  # (B,) diagnostics, recorded


@dataclass
class Command:
    """A controller's output, right wheel first: torques (N m) or wheel speeds (rad/s)."""

    values: Array  # (B, 2) [right, left]
    kind: CommandKind = "torque"


@dataclass(frozen=True)
class Compiled:
    """A plugin's control period as compiled kernels (numba) over its own arrays, which the
    loop's compiled path (fapf_core.fused) calls without returning to Python: `kernels` in the
    calling convention of the plugin's role, each taking `arrays` first.  Optional: a plugin
    without one runs in the Python loop, as fast as its own methods."""

    kernels: tuple[Callable[..., Any], ...]
    arrays: tuple[Any, ...]


@dataclass(frozen=True)
class RobotSpec:
    """The limits a controller and planner need to know, per episode (B,)."""

    tau_max: Array  # N m per wheel
    v_max: Array  # m/s
    wheel_radius: Array  # m
    half_track: Array  # m
    radius: Array  # m, footprint
    accepts: CommandKind
    accel_max: Array | None = None  # m/s^2, full-torque acceleration (braking); None: unknown


@dataclass(frozen=True)
class Context:
    """What every plugin receives at reset: the world it runs in, its limits and the period."""

    world: Any  # fapf_core.world.World
    spec: RobotSpec
    dt: float
    batch: int


class Plugin(ABC):
    """Common shape of every plugin: a unique name, a one-line summary, one parameter model."""

    kind: ClassVar[str]
    name: ClassVar[str]
    summary: ClassVar[str]
    Params: ClassVar[type[Params]]


class BatchPlugin(Plugin):
    """A plugin built with B parameter sets; `self.p` holds them stacked as (B,) arrays."""

    #: numeric parameters every episode of one batch must share (like every text parameter):
    #: a study batches only trials equal in these, and the conformance check keeps them equal
    batch_uniform: ClassVar[tuple[str, ...]] = ()

    def __init__(self, params: Any = None, *, seed: int | Sequence[int] = 0) -> None:
        self.params: list[Params] = coerce_params(type(self).Params, params, source=self.name)
        self.p = stack(self.params)
        self.batch = len(self.params)
        seeds = np.broadcast_to(np.asarray(seed, dtype=np.int64), (self.batch,))
        if np.any(seeds < 0):
            raise ValueError(f"{self.name}: seeds must be non-negative integers")
        self.seeds = seeds.astype(np.uint64)  # one per episode: same seed, same episode
        self.rng = np.random.default_rng([int(s) for s in seeds])


class Planner(BatchPlugin):
    """Turns an observation into a speed and heading reference."""

    kind: ClassVar[str] = "planner"

    @abstractmethod
    def reset(self, ctx: Context) -> None:
        """Start B new episodes in `ctx.world`."""

    @abstractmethod
    def plan(self, obs: Observation) -> Reference:
        """One planning step."""

    def compiled(self, obs: Observation) -> Compiled | None:
        """This planner's period as a kernel `plan(arrays, t, pose, velocity, ir, goal, v,
        theta)` that writes the reference into v and theta (B,), for a robot whose sensor
        layout, range and groups stay those of `obs`; None (the default): plan() is called."""
        return None


class Controller(BatchPlugin):
    """Turns a reference and an observation into wheel commands."""

    kind: ClassVar[str] = "controller"

    @abstractmethod
    def reset(self, ctx: Context) -> None:
        """Clear internal state (integrators, previous errors) for B new episodes."""

    @abstractmethod
    def control(self, ref: Reference, obs: Observation) -> Command:
        """One control step."""

    def compiled(self, obs: Observation) -> Compiled | None:
        """This controller's period as a kernel `control(arrays, v, theta, t, pose, velocity,
        ir, goal, command)` that writes the command (B, 2), of the kind control() returns, into
        `command`; None (the default): control() is called."""
        return None


@dataclass
class Truth:
    """What only the simulator (or an external tracker) knows: recorded, never seen by plugins."""

    pose: Array  # (B, 3)
    collided: Array  # (B,) bool, footprint overlaps an obstacle
    clearance: Array  # (B,) m, footprint to the nearest obstacle (negative when overlapping)


class Robot(BatchPlugin):
    """A simulated or physical robot stepping B episodes of one scenario."""

    kind: ClassVar[str] = "robot"
    #: True for a robot that needs a board or a port: the conformance check then tests only its
    #: declaration (its behaviour is tested through the emulated board, tests/firmware)
    requires_hardware: ClassVar[bool] = False

    @abstractmethod
    def reset(self, scenario: Any, dt: float) -> Context:
        """Place the robots at the scenario's start and return the context for the others."""

    @abstractmethod
    def sense(self) -> Observation:
        """Read sensors and odometry at the current time."""

    @abstractmethod
    def act(self, command: Command) -> None:
        """Apply a command for one control period and advance time."""

    @abstractmethod
    def truth(self) -> Truth:
        """Ground truth for metrics."""

    def compiled(self) -> Compiled | None:
        """This robot's period as three kernels: `sense(arrays, t, pose, velocity, ir, goal)`
        fills the observation's arrays as sense() does (its layout, range and groups fixed for
        the episode), `act(arrays, command)` applies a (B, 2) command of the kind the robot
        accepts and `truth(arrays, pose, collided, clearance)` fills the truth; None (the
        default): the methods are called."""
        return None

    def close(self) -> None:  # noqa: B027 - optional hook, most robots hold no resources
        """Release hardware or processes; the default holds none."""

    def episode_log(self) -> Any:
        """Extra per-episode records (a DataFrame keyed by episode and step, such as the serial
        frames of a physical trial), or None; kept on the EpisodeResult as `robot_log`."""
        return None


@dataclass
class OptimizeResult:
    """What an optimiser found and why it stopped."""

    x: Array  # (D,) best point
    fun: float  # best fitness
    evaluations: int
    iterations: int
    reason: str
    history: list[tuple[float, float]] = field(default_factory=list)  # (best, mean) per iteration

    def to_record(self) -> dict[str, Any]:
        """A flat dict for a table row."""
        return {
            "fun": self.fun,
            "evaluations": self.evaluations,
            "iterations": self.iterations,
            "reason": self.reason,
            **{f"x{i}": float(v) for i, v in enumerate(self.x)},
        }


class Optimizer(Plugin):
    """Ask/tell minimiser over a box: the caller evaluates each batch of points however it likes."""

    kind: ClassVar[str] = "optimizer"

    def __init__(
        self,
        lower: Sequence[float],
        upper: Sequence[float],
        params: Any = None,
        *,
        seed: int | None = None,
    ) -> None:
        (self.params,) = coerce_params(type(self).Params, params, source=self.name)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != self.upper.shape or np.any(self.lower >= self.upper):
            raise ValueError(f"{self.name}: need lower < upper elementwise")
        self.rng = np.random.default_rng(seed)

    @abstractmethod
    def ask(self) -> Array:
        """Points to evaluate next, shape (N, D)."""

    @abstractmethod
    def tell(self, x: Array, fitness: Array) -> None:
        """Report the fitness (N,) of the points from the last ask (lower is better)."""

    @property
    @abstractmethod
    def stop_reason(self) -> str | None:
        """Why the budget is spent, or None while it runs."""

    @abstractmethod
    def result(self) -> OptimizeResult:
        """The best point so far (valid at any time after the first tell)."""
