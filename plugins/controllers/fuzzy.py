"""Two fuzzy PD motion controllers (velocity, azimuth), mixed into saturated wheel torques.

Each FLC (fapf_core.fuzzy.pd): E = sat(K_e e), DE = sat(K_de de/dt) on [-1, 1], u = K_u FLC(E, DE),
with e = v_ref - v for the velocity FLC and e = wrap(theta_ref - theta) for the azimuth FLC
(de/dt by backward difference, 0 on the first step; as in the PID sibling).  u_r = u_v + u_theta,
u_l = u_v - u_theta, saturated at the robot's tau_max with the forward (braking) part first.

Batch invariance: both FLCs use the toolkit's partition path (fapf_core.fuzzy.partition), with
tables per distinct parameter set, so an episode's commands are bit-identical whatever else is
in its batch (a PSO swarm evaluates its particles in one batch).  The two FLCs are evaluated as
one of 2B items (same rule table, per-item MFs), built at the first reset and kept, with its
tables (with many parameter sets, each when first needed).  A period of the whole batch is one
compiled call, which reads both FLCs through the partition kernel (and, where a parameter set's
tables are still missing, a second one once Python has built them).

The 24 tunable parameters (our interpretation, paper-notes §6.2): per FLC the gains k_e, k_de,
k_u and, for each of e, de, u, three numbers giving the label centres 0 < c1 < c2 < c3 <= 1:
the outer centre c3 and the ratios r2 = c2/c3, r1 = c1/c2, both in (0, 1).  An optimiser may so
sample all of them independently and every point is an ordered, valid set of MFs.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path

import numpy as np

from fapf_core.fuzzy.inference import Mamdani
from fapf_core.fuzzy.partition import MISSING, Packed, partition_value
from fapf_core.fuzzy.pd import centres_from_ratios, pd_flc
from fapf_core.interfaces import Command, Compiled, Context, Controller, Observation, Reference
from fapf_core.jit import kernel, wrap
from fapf_core.mathutil import saturate_forward_first
from fapf_core.params import Params, param

Array = np.ndarray
Tuple2 = tuple[float, float]
Tuple4 = tuple[float, float, float, float]
FLCS = ("velocity", "azimuth")
VARIABLES = ("e", "de", "u")


def _gain(default: float, lo: float, hi: float, unit: str, what: str) -> float:
    return param(default, lo=lo, hi=hi, unit=unit, tunable=True, description=what)


def _outer(role: str, var: str) -> float:
    what = f"{role} FLC, {var}: outer label centre c3 (normalised)"
    return param(1.0, lo=0.4, hi=1.0, tunable=True, description=what)


def _ratio(role: str, var: str, which: str, default: float) -> float:
    what = f"{role} FLC, {var}: centre ratio {which}"
    return param(default, lo=0.2, hi=0.9, tunable=True, description=what)


class FuzzyParams(Params):
    velocity_k_e: float = _gain(2.0, 0.01, 20.0, "s/m", "velocity FLC error gain")
    velocity_k_de: float = _gain(0.1, 0.0, 5.0, "s^2/m", "velocity FLC change-of-error gain")
    velocity_k_u: float = _gain(2.0, 0.01, 10.0, "N m", "velocity FLC output gain")
    azimuth_k_e: float = _gain(1.5, 0.01, 20.0, "1/rad", "azimuth FLC error gain")
    azimuth_k_de: float = _gain(1.0, 0.0, 5.0, "s/rad", "azimuth FLC change-of-error gain")
    azimuth_k_u: float = _gain(2.0, 0.01, 10.0, "N m", "azimuth FLC output gain")
    velocity_e_c3: float = _outer("velocity", "e")
    velocity_e_r2: float = _ratio("velocity", "e", "r2 = c2/c3", 2 / 3)
    velocity_e_r1: float = _ratio("velocity", "e", "r1 = c1/c2", 0.5)
    velocity_de_c3: float = _outer("velocity", "de")
    velocity_de_r2: float = _ratio("velocity", "de", "r2 = c2/c3", 2 / 3)
    velocity_de_r1: float = _ratio("velocity", "de", "r1 = c1/c2", 0.5)
    velocity_u_c3: float = _outer("velocity", "u")
    velocity_u_r2: float = _ratio("velocity", "u", "r2 = c2/c3", 2 / 3)
    velocity_u_r1: float = _ratio("velocity", "u", "r1 = c1/c2", 0.5)
    azimuth_e_c3: float = _outer("azimuth", "e")
    azimuth_e_r2: float = _ratio("azimuth", "e", "r2 = c2/c3", 2 / 3)
    azimuth_e_r1: float = _ratio("azimuth", "e", "r1 = c1/c2", 0.5)
    azimuth_de_c3: float = _outer("azimuth", "de")
    azimuth_de_r2: float = _ratio("azimuth", "de", "r2 = c2/c3", 2 / 3)
    azimuth_de_r1: float = _ratio("azimuth", "de", "r1 = c1/c2", 0.5)
    azimuth_u_c3: float = _outer("azimuth", "u")
    azimuth_u_r2: float = _ratio("azimuth", "u", "r2 = c2/c3", 2 / 3)
    azimuth_u_r1: float = _ratio("azimuth", "u", "r1 = c1/c2", 0.5)
    steepness: float = param(
        4.0,
        lo=1.0,
        hi=20.0,
        description="output sigmoids: slope times half the gap between centres",
    )
    resolution: int = param(
        201, lo=21, hi=4001, description="points of the output universe grid (centroid)"
    )


class FuzzyController(Controller):
    """Velocity and azimuth fuzzy PD controllers (Mamdani, 49 rules each) with saturation."""

    name = "fuzzy"
    summary = "Two fuzzy PD controllers (velocity, azimuth), 24 tunable parameters, wheel torques"
    Params = FuzzyParams
    batch_uniform = ("steepness", "resolution")  # they shape the output grid all items share

    def build(self, role: str) -> Mamdani:
        """The FLC of one role, batch B (to plot or inspect); `flc` evaluates both at once."""
        return self._build((role,))

    @cached_property
    def flc(self) -> Mamdani:
        """Both FLCs as one of batch 2B, velocity items first: one evaluation per step.

        They share the rule table and differ only in MF parameters, which the toolkit takes per
        item.  Built once: the parameters are fixed and the fast tables fill as they run.
        """
        return self._build(FLCS)

    def _build(self, roles: tuple[str, ...]) -> Mamdani:
        steep, res = set(self.p.steepness.tolist()), set(self.p.resolution.tolist())
        if len(steep) != 1 or len(res) != 1:
            raise ValueError("fuzzy: 'steepness' and 'resolution' must be equal across the batch")
        centres = [self._centres(roles, var) for var in VARIABLES]
        return pd_flc(*centres, steepness=steep.pop(), resolution=int(res.pop()))

    def _centres(self, roles: tuple[str, ...], var: str) -> np.ndarray:
        """Label centres of `var` for the items of each role in turn, (1, 3) when all agree."""
        ratios = [[getattr(self.p, f"{r}_{var}_{k}") for k in ("c3", "r2", "r1")] for r in roles]
        centres = np.concatenate([centres_from_ratios(*row) for row in ratios])
        return centres[:1] if np.all(centres == centres[0]) else centres

    def reset(self, ctx: Context) -> None:
        partition = self.flc.partition  # built now with its tables, not in the first step
        if partition is None:
            raise ValueError("fuzzy: the FLCs' labels must partition their universes")
        self._partition = partition
        columns = [getattr(self.p, f"{role}_k_{k}") for role in FLCS for k in ("e", "de", "u")]
        columns[1], columns[4] = columns[1] / ctx.dt, columns[4] / ctx.dt  # k_de / dt
        columns.append(ctx.spec.tau_max)
        self.episodes = np.stack([np.broadcast_to(c, (self.batch,)) for c in columns], axis=1)
        self.state = np.zeros((self.batch, 5))

    def control(self, ref: Reference, obs: Observation) -> Command:
        out = np.empty((self.batch, 2))
        args = (self.episodes, self.state, ref.v, ref.theta, obs.velocity, obs.pose)
        if _control(*args, self._partition.packed, out):  # some parameter sets' tables missing
            missing = self.state[:, 3:].T.ravel() == MISSING  # FLC items: velocity, azimuth
            self._partition.build(np.flatnonzero(missing))
            _control(*args, self._partition.packed, out)
        return Command(out, "torque")

    def compiled(self, obs: Observation) -> Compiled:
        self._partition.build(np.arange(2 * self.batch))  # all tables: the loop cannot stop
        return Compiled((fuzzy_step,), (self.episodes, self.state, self._partition.packed))

    def inputs_at(self, trajectory: dict[str, Array], step: int) -> dict[str, tuple[Array, Array]]:
        """The (E, DE) each FLC saw at `step` of a recorded episode run with this controller."""
        state = np.zeros((self.batch, 5))
        if step > 0:
            state[:, :2] = _errors(trajectory, step - 1, self.batch)
            state[:, 2] = 1.0
        e = _errors(trajectory, step, self.batch)
        inputs = np.array([_inputs(self.episodes[b], state[b], *e[b]) for b in range(self.batch)])
        inputs = np.clip(inputs, -1.0, 1.0)  # the FLCs saturate their inputs to [-1, 1]
        return {role: (inputs[:, 2 * i], inputs[:, 2 * i + 1]) for i, role in enumerate(FLCS)}

    def plot_activations_at(
        self, trajectory: dict[str, Array], step: int, folder: str | Path, episode: int = 0
    ) -> list[Path]:
        """Rule-activation heatmaps of both FLCs at one step of a recorded episode."""
        from fapf_core.fuzzy.plots import plot_activations  # matplotlib: only when drawing

        t = float(trajectory["t"][step, episode])
        paths = []
        for role, (e, de) in self.inputs_at(trajectory, step).items():
            path = Path(folder) / f"activations_{role}_step{step}.png"
            title = f"{role} FLC at t = {t:.2f} s: E = {e[episode]:.2f}, DE = {de[episode]:.2f}"
            paths.append(
                plot_activations(
                    self.build(role),
                    float(e[episode]),
                    float(de[episode]),
                    path,
                    title=title,
                    item=episode,
                )
            )
        return paths


def _errors(trajectory: dict[str, Array], step: int, batch: int) -> Array:
    """(B, 2): the velocity and heading errors of a recorded step."""
    v_ref, theta_ref, velocity, pose = (
        trajectory[k][step] for k in ("v_ref", "theta_ref", "velocity", "odom")
    )
    return np.array([_error(v_ref, theta_ref, velocity, pose, b) for b in range(batch)])


@kernel
def _error(v_ref: Array, theta_ref: Array, velocity: Array, pose: Array, b: int) -> Tuple2:
    """Velocity and heading errors of episode b: v_ref - v and wrap(theta_ref - theta)."""
    return v_ref[b] - velocity[b, 0], wrap(theta_ref[b] - pose[b, 2])


@kernel
def _inputs(gains: Array, state: Array, e_v: float, e_t: float) -> Tuple4:
    """k_e e and k_de de/dt of the velocity FLC, then of the azimuth FLC, before saturation;
    de/dt is 0 without a previous error (state[2] == 0)."""
    if not state[2]:
        return gains[0] * e_v, 0.0, gains[3] * e_t, 0.0
    d_v, d_t = e_v - state[0], wrap(e_t - state[1])
    return gains[0] * e_v, gains[1] * d_v, gains[3] * e_t, gains[4] * d_t


@kernel
def fuzzy_step(
    arrays: tuple[Array, Array, Packed],
    v_ref: Array,
    theta_ref: Array,
    t: Array,
    pose: Array,
    velocity: Array,
    ir: Array,
    goal: Array,
    command: Array,
) -> None:
    """_control in the calling convention of the loop's compiled path (Controller.compiled),
    with every FLC table built."""
    episodes, state, flc = arrays
    if _control(episodes, state, v_ref, theta_ref, velocity, pose, flc, command):
        raise RuntimeError("fuzzy: an FLC table is missing in the compiled loop")


@kernel
def _control(
    episodes: Array,
    state: Array,
    v_ref: Array,
    theta_ref: Array,
    velocity: Array,
    pose: Array,
    flc: Packed,
    out: Array,
) -> int:
    """One period of every episode: torques into out (B, 2); how many episodes miss FLC tables
    (their previous errors are then kept, to call again once the tables are built).

    episodes (B, 7): k_e, k_de / dt, k_u of the velocity FLC, of the azimuth FLC, tau_max;
    state (B, 5): previous errors (velocity, azimuth), 1 once there are some, and this period's
    FLC outputs (MISSING where tables are missing); `flc` packs both FLCs, items b and B + b.
    """
    batch, missing = len(out), 0
    for b in range(batch):
        gains, now = episodes[b], state[b]
        x_v, dx_v, x_t, dx_t = _inputs(gains, now, *_error(v_ref, theta_ref, velocity, pose, b))
        now[3] = partition_value(flc, x_v, dx_v, b)  # the FLC saturates its inputs to [-1, 1]
        now[4] = partition_value(flc, x_t, dx_t, batch + b)
        if now[3] == MISSING or now[4] == MISSING:
            missing += 1
            continue
        forward, turn = saturate_forward_first(gains[2] * now[3], gains[5] * now[4], gains[6])
        out[b, 0], out[b, 1] = forward + turn, forward - turn
    if missing == 0:
        for b in range(batch):
            state[b, 0], state[b, 1] = _error(v_ref, theta_ref, velocity, pose, b)
            state[b, 2] = 1.0
    return missing
