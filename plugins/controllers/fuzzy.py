"""Two fuzzy PD motion controllers (velocity, azimuth), mixed into saturated wheel torques.

Each FLC (fapf_core.fuzzy.pd): E = sat(K_e e), DE = sat(K_de de/dt) on [-1, 1], u = K_u FLC(E, DE),
with e = v_ref - v for the velocity FLC and e = wrap(theta_ref - theta) for the azimuth FLC
(de/dt by backward difference, 0 on the first step; as in the PID sibling).  u_r = u_v + u_theta,
u_l = u_v - u_theta, each clipped to the robot's tau_max.

The 24 tunable parameters (our interpretation, paper-notes §6.2): per FLC the gains k_e, k_de,
k_u and, for each of e, de, u, three numbers giving the label centres 0 < c1 < c2 < c3 <= 1:
the outer centre c3 and the ratios r2 = c2/c3, r1 = c1/c2, both in (0, 1).  An optimiser may so
sample all of them independently and every point is an ordered, valid set of MFs.
"""

from __future__ import annotations

import numpy as np

from fapf_core.fuzzy.inference import Mamdani
from fapf_core.fuzzy.pd import centres_from_ratios, pd_flc
from fapf_core.interfaces import Command, Context, Controller, Observation, Reference
from fapf_core.mathutil import mix, wrap
from fapf_core.params import Params, param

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

    def build(self, role: str) -> Mamdani:
        """The FLC of one role; MFs are shared when the batch's MF parameters are all equal."""
        centres = [self._centres(role, var) for var in VARIABLES]
        steep, res = set(self.p.steepness.tolist()), set(self.p.resolution.tolist())
        if len(steep) != 1 or len(res) != 1:
            raise ValueError("fuzzy: 'steepness' and 'resolution' must be equal across the batch")
        return pd_flc(*centres, steepness=steep.pop(), resolution=int(res.pop()))

    def _centres(self, role: str, var: str) -> np.ndarray:
        c3, r2, r1 = (getattr(self.p, f"{role}_{var}_{k}") for k in ("c3", "r2", "r1"))
        centres = centres_from_ratios(c3, r2, r1)
        return centres[:1] if np.all(centres == centres[0]) else centres

    def reset(self, ctx: Context) -> None:
        self.dt = ctx.dt
        self.limit = ctx.spec.tau_max
        self.flcs = {role: self.build(role) for role in FLCS}
        p = self.p
        self.gains = {
            role: [getattr(p, f"{role}_k_{k}") for k in ("e", "de", "u")] for role in FLCS
        }
        self.previous: np.ndarray | None = None

    def control(self, ref: Reference, obs: Observation) -> Command:
        error = np.stack((ref.v - obs.velocity[:, 0], wrap(ref.theta - obs.pose[:, 2])))
        if self.previous is None:
            rate = np.zeros_like(error)
        else:
            rate = (error - self.previous) / self.dt
            rate[1] = wrap(error[1] - self.previous[1]) / self.dt
        self.previous = error
        u = [self._flc(role, error[i], rate[i]) for i, role in enumerate(FLCS)]
        limit = self.limit[:, None]
        return Command(np.clip(mix(u[0], u[1]), -limit, limit), "torque")

    def _flc(self, role: str, e: np.ndarray, rate: np.ndarray) -> np.ndarray:
        k_e, k_de, k_u = self.gains[role]
        out = self.flcs[role](np.clip(k_e * e, -1, 1), np.clip(k_de * rate, -1, 1))
        return np.asarray(k_u * out)
