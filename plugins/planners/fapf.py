"""FAPF: the modified APF plus the fuzzy obstacle-avoidance layer on the front/left/right sensors.

Modes per episode:

- **APF**: the modified APF's heading and speed, unchanged, while no obstacle is critical.
- **Avoid**: entered when the fuzzy collision risk is high, or when the APF is stuck near a
  sensed obstacle (its force mostly cancelled, or pointing away from the goal).  The robot
  turns away from the obstacle towards the more open side and keeps it on the other side: the
  fuzzy turn is a yaw
  rate that moves a held reference heading, at the fuzzy speed (the paper's "the APF path is
  ignored; turn right: more speed on the left wheel").  A rate, not an offset from the current
  heading: an offset that moves with the heading would never let the azimuth loop damp the spin.
- **Axis correction**: avoidance ends once the risk is low, the robot is `leave_margin` closer
  to the goal than where it began, and no obstacle is sensed in the APF direction; the motion
  controllers then bring heading and speed back to the APF's.  This progress condition is OUR
  addition [RECON]: without a memory of where avoidance began, a reactive layer cannot leave a
  U-shaped trap.
"""

from __future__ import annotations

import numpy as np

from fapf_core.interfaces import Context, Observation, Reference
from fapf_core.mathutil import wrap
from fapf_core.params import param

from .apf import ModifiedAPF, ModifiedAPFParams
from .avoidance import Avoidance

TIE = 0.05  # m or rad: readings closer than this count as equal when choosing a side


class FAPFParams(ModifiedAPFParams):
    avoid_range: float = param(
        1.5,
        lo=0.2,
        hi=5.0,
        unit="m",
        tunable=True,
        description="distance normalising the avoidance inputs",
    )
    trigger_risk: float = param(
        0.5, lo=0.0, hi=1.0, description="fuzzy risk at which avoidance starts"
    )
    stuck_ratio: float = param(
        0.25,
        lo=0.0,
        hi=1.0,
        description="avoidance starts when |F| < this x |F_att| near an obstacle",
    )
    release_risk: float = param(
        0.2, lo=0.0, hi=1.0, description="avoidance may end only with the risk below this"
    )
    turn_rate: float = param(
        1.0,
        lo=0.1,
        hi=5.0,
        unit="1/s",
        description="yaw rate per radian of fuzzy turn while avoiding",
    )
    leave_margin: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="m",
        description="goal-distance gain over the start of avoidance needed to leave it",
    )


class FAPF(ModifiedAPF):
    """Modified APF with the fuzzy avoidance layer and axis correction."""

    name = "fapf"
    summary = (
        "FAPF: modified APF plus fuzzy obstacle avoidance and axis correction (the paper's planner)"
    )
    Params = FAPFParams

    def reset(self, ctx: Context) -> None:
        super().reset(ctx)
        self.avoid = Avoidance()
        self.side = np.zeros(self.batch)  # +1 turns left (obstacle kept on the right), -1 right
        self.start_distance = np.full(self.batch, np.inf)
        self.hold = np.zeros(self.batch)  # reference heading while avoiding

    def plan(self, obs: Observation) -> Reference:
        apf, brake = self.apf_reference(obs)
        p = self.p
        left, right, heading = obs.left, obs.right, obs.pose[:, 2]
        d_goal = np.hypot(*(obs.goal - obs.pose[:, :2]).T)
        front = self._normalised(obs.front, obs)
        risk = self.avoid.risk(front, self._normalised(np.minimum(left, right), obs))
        pull = self.attraction(d_goal)
        to_goal = np.arctan2(obs.goal[:, 1] - obs.pose[:, 1], obs.goal[:, 0] - obs.pose[:, 0])
        pushed_back = np.cos(apf.theta - to_goal) < 0  # repulsion outweighs the attraction
        weak = apf.extras["force"] < p.stuck_ratio * pull
        stuck = (weak | pushed_back) & (apf.extras["obstacles"] > 0)
        begin = (self.side == 0) & ((risk >= p.trigger_risk) | stuck)
        self.side = np.where(begin, self._open_side(left, right, apf.theta - heading), self.side)
        self.start_distance = np.where(begin, d_goal, self.start_distance)
        self.hold = np.where(begin, heading, self.hold)
        leave = (self.side != 0) & (d_goal < self.start_distance - p.leave_margin)
        leave &= risk < p.release_risk
        leave &= self._clear(obs, apf.theta)
        self.side = np.where(leave, 0.0, self.side)
        followed = np.where(self.side > 0, right, left)
        turn, speed = self.avoid.follow(front, self._normalised(followed, obs))
        avoiding = self.side != 0
        step = self.side * turn * p.turn_rate * self.ctx.dt
        lead = np.clip(wrap(self.hold + step - heading), -np.pi / 2, np.pi / 2)
        self.hold = wrap(heading + lead)
        theta = np.where(avoiding, self.hold, apf.theta)
        v_avoid = speed * self.ctx.spec.v_max * np.maximum(np.cos(lead), 0.0)
        v = np.where(avoiding, np.minimum(v_avoid, brake), apf.v)
        return Reference(v, theta, {**apf.extras, "risk": risk, "side": self.side.copy()})

    def _normalised(self, distance: np.ndarray, obs: Observation) -> np.ndarray:
        """Distance over avoid_range, at most 1; a reading at the sensor's range (nothing seen)
        is 1 too, even when the sensor reaches less far than avoid_range."""
        scaled = np.minimum(distance / self.p.avoid_range, 1.0)
        return np.where(distance >= obs.ir_max, 1.0, scaled)

    @staticmethod
    def _open_side(left: np.ndarray, right: np.ndarray, towards_apf: np.ndarray) -> np.ndarray:
        """The more open side; on a tie the side the APF points to; on a tie again, left."""
        towards_apf = wrap(towards_apf)
        side = np.where(np.abs(towards_apf) > TIE, np.sign(towards_apf), 1.0)
        return np.where(np.abs(left - right) > TIE, np.sign(left - right), side)

    def _clear(self, obs: Observation, apf_theta: np.ndarray) -> np.ndarray:
        """No obstacle within avoid_range on the rays within 45 degrees of the APF heading."""
        relative = np.abs(wrap(obs.pose[:, 2:3] + obs.ir_angles - apf_theta[:, None]))
        near = (obs.ir < self.p.avoid_range[:, None]) & (relative <= np.pi / 4 + 1e-9)
        facing = np.abs(wrap(apf_theta - obs.pose[:, 2])) <= np.pi / 2
        return facing & ~near.any(axis=1)
