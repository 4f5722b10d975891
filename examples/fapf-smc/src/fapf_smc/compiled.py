"""The sliding-mode controller compiled: the same law as one numba kernel over the batch.

What a plugin author does to run as fast as fapf's built-ins: the per-episode parameters packed
into one (B, P) array at reset, the period as a kernel (`fapf_core.jit.kernel`: numba, cached on
disk) that loops over the episodes, `control` calling it, and `compiled` handing the same
kernel, in the loop's calling convention, to fapf's compiled loop, which then runs every period
without returning to Python.
"""

from __future__ import annotations

import numpy as np

from fapf_core import Command, Compiled, Context, Observation, Reference
from fapf_core.jit import kernel, wrap

from . import SlidingMode

Array = np.ndarray


class CompiledSlidingMode(SlidingMode):
    """SlidingMode, each period one compiled call (and none in fapf's compiled loop)."""

    name = "smc_jit"
    summary = "Sliding-mode speed and heading control, compiled with numba (an author's example)"

    def reset(self, ctx: Context) -> None:
        super().reset(ctx)
        p = self.p
        self.gains = np.column_stack((p.lam, p.phi_v, p.phi_theta, self.tau))  # (B, 4)

    def control(self, ref: Reference, obs: Observation) -> Command:
        out = np.empty((self.batch, 2))
        _sliding_mode(self.gains, ref.v, ref.theta, obs.pose, obs.velocity, out)
        return Command(out, "torque")

    def compiled(self, obs: Observation) -> Compiled:
        return Compiled((_control_step,), (self.gains,))


@kernel
def _sliding_mode(
    gains: Array, v_ref: Array, theta_ref: Array, pose: Array, velocity: Array, out: Array
) -> None:
    """Wheel torques (B, 2) of every episode: one at a time, so batch-independent."""
    for b in range(len(out)):
        lam, phi_v, phi_theta, tau = gains[b]
        s_v = v_ref[b] - velocity[b, 0]
        s_theta = lam * wrap(theta_ref[b] - pose[b, 2]) - velocity[b, 1]
        turn = tau * min(max(s_theta / phi_theta, -1.0), 1.0)
        room = tau - abs(turn)
        forward = min(max(tau * s_v / phi_v, -room), room)
        out[b, 0], out[b, 1] = forward + turn, forward - turn


@kernel
def _control_step(
    arrays: tuple[Array],
    v_ref: Array,
    theta_ref: Array,
    t: Array,
    pose: Array,
    velocity: Array,
    ir: Array,
    goal: Array,
    command: Array,
) -> None:
    """`_sliding_mode` in the calling convention of fapf's compiled loop (Controller.compiled)."""
    _sliding_mode(arrays[0], v_ref, theta_ref, pose, velocity, command)
