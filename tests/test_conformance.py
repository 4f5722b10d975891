"""Every registered plugin passes the public conformance check."""

import pytest
from fapf_plugins.planners.apf import ModifiedAPF

from fapf_core.conformance import ConformanceError, check_plugin
from fapf_core.registry import get_registry

PLUGINS = [
    (i.kind, i.name, i.cls)
    for i in get_registry().all()
    if i.kind in ("planner", "controller", "robot", "optimizer")
]


@pytest.mark.parametrize(("kind", "name", "cls"), PLUGINS, ids=[f"{k}:{n}" for k, n, _ in PLUGINS])
def test_registered_plugin_conforms(kind, name, cls):
    check_plugin(kind, cls)


def test_the_checker_catches_a_nondeterministic_planner():
    class Jittery(ModifiedAPF):
        name = "jittery"
        summary = "adds unseeded noise"

        def plan(self, obs):
            ref = super().plan(obs)
            ref.theta = ref.theta + __import__("numpy").random.normal(0, 0.1, ref.theta.shape)
            return ref

    with pytest.raises(ConformanceError, match="same seed did not give an identical episode"):
        check_plugin("planner", Jittery)
