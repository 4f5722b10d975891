"""Two fuzzy PD motion controllers (velocity, azimuth), mixed into saturated wheel torques.

Each FLC (fapf_core.fuzzy.pd): E = sat(K_e e), DE = sat(K_de de/dt) on [-1, 1], u = K_u FLC(E, DE),
with e = v_ref - v for the velocity FLC and e = wrap(theta_ref - theta) for the azimuth FLC
(de/dt by backward difference, 0 on the first step; as in the PID sibling).  u_r = u_v + u_theta,
u_l = u_v - u_theta, saturated at the robot's tau_max with the forward (braking) part first.

Batch invariance: both FLCs use the toolkit's partition path (fapf_core.fuzzy.partition), with
tables per distinct parameter set, so an episode's commands are bit-identical whatever else is
in its batch (a PSO swarm evaluates its particles in one batch).  The two FLCs are evaluated as
one of 2B items (same rule table, per-item MFs), built at the first reset and kept, with its
tables (with many parameter sets, each when first needed): a few numpy calls per step.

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
from fapf_core.fuzzy.pd import centres_from_ratios, pd_flc
from fapf_core.fuzzy.plots import plot_activations
from fapf_core.interfaces import Command, Context, Controller, Observation, Reference
from fapf_core.mathutil import mix_saturated, wrap
from fapf_core.params import Params, param

Array = np.ndarray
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

    def _gains(self, k: str) -> np.ndarray:
        return np.concatenate([getattr(self.p, f"{role}_k_{k}") for role in FLCS])  # (2B,)

    def reset(self, ctx: Context) -> None:
        self.flc.fast_path  # noqa: B018 (build it and its tables now, not in the first step)
        self.k_e, self.k_u = self._gains("e"), self._gains("u")
        self.k_de_per_dt = self._gains("de") / ctx.dt
        self.limit = ctx.spec.tau_max
        self.previous: np.ndarray | None = None

    def control(self, ref: Reference, obs: Observation) -> Command:
        error = self._error(ref.v, obs.velocity[:, 0], ref.theta, obs.pose[:, 2])
        e, de = self._scaled(error, self.previous)
        self.previous = error
        u = self.k_u * self.flc(e, de)  # the FLC saturates E and DE to its universe [-1, 1]
        return Command(mix_saturated(u[: self.batch], u[self.batch :], self.limit), "torque")

    def _error(self, v_ref: Array, v: Array, theta_ref: Array, theta: Array) -> Array:
        """(2B,): velocity errors, then heading errors."""
        return np.concatenate((v_ref - v, wrap(theta_ref - theta)))

    def _scaled(self, error: Array, previous: Array | None) -> tuple[Array, Array]:
        """k_e e and k_de de/dt, each (2B,), before saturation."""
        if previous is None:
            return self.k_e * error, np.zeros_like(error)
        change = error - previous
        change[self.batch :] = wrap(change[self.batch :])
        return self.k_e * error, self.k_de_per_dt * change

    def _normalised(self, error: Array, previous: Array | None) -> tuple[Array, Array]:
        """The FLC inputs E = sat(k_e e), DE = sat(k_de de/dt), each (2B,)."""
        e, de = self._scaled(error, previous)
        return np.clip(e, -1.0, 1.0), np.clip(de, -1.0, 1.0)

    def inputs_at(self, trajectory: dict[str, Array], step: int) -> dict[str, tuple[Array, Array]]:
        """The (E, DE) each FLC saw at `step` of a recorded episode run with this controller."""

        def error(k: int) -> Array:
            return self._error(
                trajectory["v_ref"][k],
                trajectory["velocity"][k, :, 0],
                trajectory["theta_ref"][k],
                trajectory["odom"][k, :, 2],
            )

        e, de = self._normalised(error(step), error(step - 1) if step > 0 else None)
        return {
            role: (
                e[i * self.batch : (i + 1) * self.batch],
                de[i * self.batch : (i + 1) * self.batch],
            )
            for i, role in enumerate(FLCS)
        }

    def plot_activations_at(
        self, trajectory: dict[str, Array], step: int, folder: str | Path, episode: int = 0
    ) -> list[Path]:
        """Rule-activation heatmaps of both FLCs at one step of a recorded episode."""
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
