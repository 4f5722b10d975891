"""The counter-based noise: pinned values (goldens and firmware tests rely on them), and the
properties the robot relies on (seeded, uniform, standard normal)."""

import numpy as np

from fapf_core import noise

#: gaussian numbers of step 12, three channels, for seeds 0, 7 and 2**40 (recorded from the
#: first, numpy implementation)
PINNED = [
    [0.7672913714913248, 0.11816760615687895, 0.07782196549249396],
    [-0.1282296816127749, -1.3576264806486058, -0.210051867728373],
    [-0.21749380078601696, -0.25832773776246554, -1.3580446079085042],
]


def draws(seed, step, channels):
    key = np.uint64(noise.key(np.uint64(seed), step))  # numba hands back a Python int
    return [noise.gaussian(key, j, channels) for j in range(channels)]


def test_numbers_are_pinned_to_the_recorded_ones():
    assert [draws(seed, 12, 3) for seed in (0, 7, 2**40)] == PINNED
    key = np.uint64(noise.key(np.uint64(7), 0))
    assert [noise.uniform(key, 1), noise.uniform(key, 2)] == [
        0.4162915950290364,
        0.44992607557464265,
    ]


def test_noise_depends_on_seed_and_step_and_looks_standard_normal():
    assert draws(3, 5, 4) == draws(3, 5, 4)
    assert draws(3, 5, 4) != draws(3, 6, 4) and draws(3, 5, 4) != draws(4, 5, 4)
    sample = np.array([draws(seed, step, 8) for seed in range(40) for step in range(50)]).ravel()
    assert abs(sample.mean()) < 0.05 and abs(sample.std() - 1) < 0.05
