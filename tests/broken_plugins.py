"""Small plugins for the conformance tests: a correct one of each kind, and broken variants that
each break one promise (as plugin authors have, issue #15)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from fapf_plugins.controllers.pid import PIDController
from fapf_plugins.executors.inprocess import InProcessExecutor
from fapf_plugins.robots.sim import SimRobot

from fapf_core import (
    Command,
    Compiled,
    Context,
    Observation,
    Optimizer,
    OptimizeResult,
    Params,
    Planner,
    Reference,
    param,
)
from fapf_core.errors import ConfigError
from fapf_core.jit import kernel
from fapf_core.mathutil import wrap
from fapf_core.scenario import parse_scenario
from fapf_core.study.sources import ScenarioSource


class GoalParams(Params):
    gain: float = param(0.05, lo=0.01, hi=0.08, unit="1/s", description="speed per metre to go")
    lead: int = param(0, lo=0, hi=20, description="steps the heading turns in advance")
    knowledge: Literal["sensors", "map"] = param("sensors", description="where obstacles come from")


class GoToGoal(Planner):
    """Heads for the goal at a speed proportional to the distance left: a correct planner."""

    name = "go_to_goal"
    summary = "Heads straight for the goal"
    Params = GoalParams

    def reset(self, ctx: Context) -> None:
        self.ctx = ctx

    def plan(self, obs: Observation) -> Reference:
        to_goal = obs.goal - obs.pose[:, :2]
        distance = np.hypot(to_goal[:, 0], to_goal[:, 1])
        speed = np.minimum(self.speed(distance), self.ctx.spec.v_max)
        theta = np.arctan2(to_goal[:, 1], to_goal[:, 0]) + 0.01 * self.lead()
        return Reference(speed, wrap(theta), {"distance": distance})

    def speed(self, distance: np.ndarray) -> np.ndarray:
        return self.p.gain * distance

    def lead(self) -> np.ndarray:
        return self.p.lead


@kernel
def _half_speed(arrays, t, pose, velocity, ir, goal, v, theta):
    """A compiled period that drives at half the speed plan() gives."""
    gain, v_max = arrays
    for b in range(len(v)):
        dx, dy = goal[b, 0] - pose[b, 0], goal[b, 1] - pose[b, 1]
        v[b] = 0.5 * min(gain[b] * np.hypot(dx, dy), v_max[b])
        theta[b] = np.arctan2(dy, dx)


class CompiledDisagrees(GoToGoal):
    """Its kernel for the compiled loop is not its plan(): half the speed."""

    name = "compiled_disagrees"

    def compiled(self, obs: Observation) -> Compiled:
        return Compiled((_half_speed,), (self.p.gain, self.ctx.spec.v_max))


class BatchMean(GoToGoal):
    name = "batch_mean"

    def plan(self, obs: Observation) -> Reference:
        ref = super().plan(obs)
        return Reference(np.full_like(ref.v, ref.v.mean()), ref.theta, ref.extras)


class FirstGain(GoToGoal):
    name = "first_gain"

    def speed(self, distance: np.ndarray) -> np.ndarray:
        return self.p.gain[0] * distance


class FirstLead(GoToGoal):
    """Episode 0's integer parameter for all: only a check that varies integers sees it."""

    name = "first_lead"

    def lead(self) -> np.ndarray:
        return np.full(self.batch, self.p.lead[0])


class Unwrapped(GoToGoal):
    name = "unwrapped"

    def plan(self, obs: Observation) -> Reference:
        ref = super().plan(obs)
        return Reference(ref.v, ref.theta + 2 * np.pi, ref.extras)


class TooFast(GoToGoal):
    name = "too_fast"

    def plan(self, obs: Observation) -> Reference:
        ref = super().plan(obs)
        return Reference(np.full_like(ref.v, 50.0), ref.theta, ref.extras)


class WrongExtras(GoToGoal):
    name = "wrong_extras"

    def plan(self, obs: Observation) -> Reference:
        ref = super().plan(obs)
        return Reference(ref.v, ref.theta, {"distance": ref.extras["distance"][:, None]})


class SometimesExtras(GoToGoal):
    name = "sometimes_extras"

    def plan(self, obs: Observation) -> Reference:
        ref = super().plan(obs)
        return Reference(ref.v, ref.theta, {} if obs.t[0] > 1.0 else ref.extras)


class MapRaises(GoToGoal):
    name = "map_raises"

    def plan(self, obs: Observation) -> Reference:
        if self.p.knowledge[0] == "map":
            self.ctx.world.distance_to_nearest_wall(obs.pose)  # no such method
        return super().plan(obs)


class Jittery(GoToGoal):
    name = "jittery"

    def plan(self, obs: Observation) -> Reference:
        ref = super().plan(obs)
        return Reference(ref.v, wrap(ref.theta + np.random.normal(0, 0.1, ref.theta.shape)))


class WritesInput(GoToGoal):
    name = "writes_input"

    def plan(self, obs: Observation) -> Reference:
        obs.pose[:, 2] = wrap(obs.pose[:, 2])  # harmless-looking, but the controller reads it
        obs.ir[:] = np.minimum(obs.ir, 1.0)
        return super().plan(obs)


class Overdriven(PIDController):
    """Twice the robot's torque limit on both wheels."""

    name = "overdriven"

    def reset(self, ctx: Context) -> None:
        super().reset(ctx)
        self.limit = ctx.spec.tau_max

    def control(self, ref: Reference, obs: Observation) -> Command:
        return Command(np.tile(2 * self.limit[:, None], 2), "torque")


class ClampsTheReference(PIDController):
    name = "clamps_the_reference"

    def control(self, ref: Reference, obs: Observation) -> Command:
        np.minimum(ref.v, 0.3, out=ref.v)  # the recorded reference is no longer the planner's
        return super().control(ref, obs)


class SharedTorque(PIDController):
    name = "shared_torque"

    def control(self, ref: Reference, obs: Observation) -> Command:
        cmd = super().control(ref, obs)
        return Command(np.broadcast_to(cmd.values.min(axis=0), cmd.values.shape).copy())


class DividesBySpeed(PIDController):
    name = "divides_by_speed"

    def control(self, ref: Reference, obs: Observation) -> Command:
        cmd = super().control(ref, obs)
        with np.errstate(divide="ignore", invalid="ignore"):
            return Command(cmd.values / obs.velocity[:, :1], cmd.kind)  # 0 at the start


class Transposed(PIDController):
    name = "transposed"

    def control(self, ref: Reference, obs: Observation) -> Command:
        cmd = super().control(ref, obs)
        return Command(cmd.values.T.copy(), cmd.kind)


class SharedNoise(SimRobot):
    """IR noise from self.rng, one generator for the whole batch (seeded by all its seeds)."""

    name = "shared_noise"

    def sense(self) -> Observation:
        obs = super().sense()
        noisy = obs.ir + 0.01 * self.rng.standard_normal(obs.ir.shape)
        obs.ir = np.clip(noisy, 0, obs.ir_max[:, None])
        return obs


class UnwrappedOdometry(SimRobot):
    name = "unwrapped_odometry"

    def sense(self) -> Observation:
        obs = super().sense()
        obs.pose[:, 2] += 2 * np.pi
        return obs


class FarSight(SimRobot):
    """Ranges measured from the centre, not the body's edge, and past ir_max."""

    name = "far_sight"

    def sense(self) -> Observation:
        obs = super().sense()
        obs.ir = obs.ir + self.p.footprint_radius[:, None] + 0.5
        return obs


class RandomSearch(Optimizer):
    """Uniform random points, the best kept: a correct optimiser."""

    name = "random_search"
    summary = "Uniform random search"

    class Params(Params):
        points: int = param(8, lo=1, hi=1000, description="points per round")
        rounds: int = param(10, lo=1, hi=1000, description="budget in rounds")

    def __init__(self, lower, upper, params=None, *, seed=None) -> None:
        super().__init__(lower, upper, params, seed=seed)
        self.best_x, self.best_f, self.told, self.rounds = None, np.inf, 0, 0

    def ask(self) -> np.ndarray:
        return self.rng.uniform(self.lower, self.upper, (self.params.points, len(self.lower)))

    def tell(self, x: np.ndarray, fitness: np.ndarray) -> None:
        i = int(np.argmin(fitness))
        if fitness[i] < self.best_f:
            self.best_x, self.best_f = x[i].copy(), float(fitness[i])
        self.told, self.rounds = self.told + len(x), self.rounds + 1

    @property
    def stop_reason(self) -> str | None:
        return "budget" if self.rounds >= self.params.rounds else None

    def result(self) -> OptimizeResult:
        return OptimizeResult(self.best_x, self.best_f, self.told, self.rounds, "budget")


class LeavesTheBox(RandomSearch):
    name = "leaves_the_box"

    def ask(self) -> np.ndarray:
        return super().ask() * 2.0


class ForgetsTheBest(RandomSearch):
    """Reports the last round's best as the best so far."""

    name = "forgets_the_best"

    def tell(self, x: np.ndarray, fitness: np.ndarray) -> None:
        self.best_f = np.inf
        super().tell(x, fitness)


class Unseeded(RandomSearch):
    name = "unseeded"

    def ask(self) -> np.ndarray:
        return np.random.uniform(self.lower, self.upper, (self.params.points, len(self.lower)))


class DropsTheLast(InProcessExecutor):
    name = "drops_the_last"

    def run(self, fn, tasks):
        return super().run(fn, list(tasks)[:-1])


class SwallowsErrors(InProcessExecutor):
    name = "swallows_errors"

    def run(self, fn, tasks):
        for task in tasks:
            try:
                yield fn(task)
            except Exception:
                continue


class OneRoom(ScenarioSource):
    """`room:N`: N copies of one room; a correct source."""

    name = "room"
    summary = "One room, N times"

    class Params(Params):
        size: float = param(6.0, lo=2.0, hi=50.0, unit="m", description="side of the room")

    def scenarios(self, spec: str) -> list[tuple[str, object]]:
        if not spec.isdigit():
            raise ConfigError("room", spec, "expected room:N, N the number of copies")
        return [(f"room:{i}", self.room(i)) for i in range(int(spec))]

    def room(self, i: int, start: tuple[float, float] = (1.0, 1.0)):
        side = self.params.size
        data = {
            "name": f"room_{i}",
            "bounds": [0.0, 0.0, side, side],
            "time_limit": 30.0,
            "start": {"pose": [*start, 0.0]},
            "goal": {"position": [side - 1.0, side - 1.0]},
            "circles": [{"center": [side / 2, side / 2], "radius": 0.5}],
        }
        return parse_scenario(data, f"room:{i}")


class KeyErrorRoom(OneRoom):
    name = "key_error_room"

    def scenarios(self, spec: str) -> list[tuple[str, object]]:
        return [("room:0", {"small": self.room(0)}[spec])]


class StartsInTheObstacle(OneRoom):
    name = "starts_in_the_obstacle"

    def room(self, i: int, start: tuple[float, float] = (1.0, 1.0)):
        side = self.params.size
        return super().room(i, (side / 2, side / 2))
