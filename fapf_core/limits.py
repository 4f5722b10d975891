"""The sizes fapf refuses, so that a typo (dt = 1e-9, a 60^6 sweep) fails at once with a message
instead of hanging or exhausting memory.  The README's "Limits" lists them."""

MAX_STEPS = 2_000_000  # control periods per episode (time_limit / dt)
MAX_BATCH = 4096  # episodes stepped together in one rollout
MAX_TRIALS = 100_000  # trials of one study: schemes x sweep combinations x scenarios x seeds
MAX_WORKERS = 256  # processes of a pool executor
MAX_SEED = 2**63 - 1  # seeds are int64
MIN_DT = 1e-4  # s, the shortest control period
MAX_GRID_CELLS = 512 * 512  # cells of a scenario's occupancy grid


def check_steps(time_limit: float, dt: float) -> str:
    """Why an episode of `time_limit` s at period `dt` is refused, or ''."""
    steps = time_limit / dt
    if steps > MAX_STEPS:
        return f"{time_limit:g} s at dt = {dt:g} s is {steps:.3g} periods; at most {MAX_STEPS:,}"
    return ""
