"""The public conformance check: every registered plugin passes it, and plugins that break a
promise are refused with a message naming the method, the output, the episode and its values."""

from pathlib import Path

import broken_plugins as bp
import pytest

from fapf_core.conformance import ConformanceError, check_plugin
from fapf_core.registry import get_registry

DATA = Path(__file__).parent / "data"
#: references the test copies of the datasets resolve
SPECS = {"barn": "0-1", "movingai": "maze-128-128-1:2"}
PLUGINS = [(i.kind, i.name, i.cls) for i in get_registry().all()]


@pytest.mark.parametrize(("kind", "name", "cls"), PLUGINS, ids=[f"{k}:{n}" for k, n, _ in PLUGINS])
def test_registered_plugin_conforms(kind, name, cls, monkeypatch):
    monkeypatch.setenv("FAPF_DATA", str(DATA))
    check_plugin(kind, cls, spec=SPECS.get(name) if kind == "scenario_source" else None)


@pytest.mark.parametrize(
    ("kind", "cls", "spec"),
    [
        ("planner", bp.GoToGoal, None),
        ("optimizer", bp.RandomSearch, None),
        ("scenario_source", bp.OneRoom, "3"),
    ],
)
def test_the_correct_examples_the_broken_ones_derive_from_conform(kind, cls, spec):
    check_plugin(kind, cls, spec=spec)


def refusal(kind, cls, spec=None) -> str:
    with pytest.raises(ConformanceError) as caught:
        check_plugin(kind, cls, spec=spec)
    message = str(caught.value)
    assert message.startswith(f"{kind} {cls.name!r}: ")
    return message


def test_a_speed_above_v_max_is_refused_naming_call_output_limit_and_episode():
    with pytest.raises(ConformanceError) as caught:
        check_plugin("planner", bp.TooFast)
    assert caught.value.problems == [
        "plan() Reference.v = 50 exceeds ctx.spec.v_max = 0.5 "
        "(step 0, episode 0 of 3: seed 11, default parameters)",
        "with knowledge='map': plan() Reference.v = 50 exceeds ctx.spec.v_max = 0.5 "
        "(step 0, episode 0 of 3: seed 11, knowledge='map')",
    ]
    assert str(caught.value).startswith("planner 'too_fast': plan() Reference.v = 50 exceeds")


@pytest.mark.parametrize(
    "cls", [bp.BatchMean, bp.FirstGain, bp.FirstLead], ids=["batch mean", "p.x[0]", "int p.x[0]"]
)
def test_an_episode_that_depends_on_the_others_is_refused(cls):
    message = refusal("planner", cls)
    assert "batch-dependent: episode 1 (seed 12; gain=" in message
    assert "in a batch of 3 differing episodes than alone, first at step 0" in message
    assert "plan() Reference." in message  # the first output that differs


def test_a_kernel_for_the_compiled_loop_that_is_not_the_method_is_refused():
    message = refusal("planner", bp.CompiledDisagrees)
    assert "compiled() disagrees with the methods: metric " in message
    assert "in the compiled loop; the kernels compiled() returns must compute what" in message


def test_an_unwrapped_heading_is_refused():
    message = refusal("planner", bp.Unwrapped)
    assert "plan() Reference.theta = 6.3" in message
    assert "is not wrapped to (-pi, pi]" in message and "episode 0 of 3" in message


def test_extras_of_the_wrong_shape_or_in_some_steps_only_are_refused():
    message = refusal("planner", bp.WrongExtras)
    assert "plan() Reference.extras['distance'] has shape (3, 1), expected (3,) (B = 3)" in message
    message = refusal("planner", bp.SometimesExtras)
    assert "plan() Reference.extras['distance'] appear in some steps only" in message


def test_each_text_choice_runs_and_a_failing_one_is_named():
    message = refusal("planner", bp.MapRaises)
    assert message.startswith("planner 'map_raises': with knowledge='map': plan() raised ")
    assert "AttributeError" in message and "distance_to_nearest_wall" in message
    assert message.count("with knowledge=") == 1  # the default choice passes


def test_unseeded_randomness_is_refused():
    message = refusal("planner", bp.Jittery)
    assert "not deterministic: episode 1 (seed 12" in message and "run twice" in message


def test_a_plugin_that_writes_to_its_observation_is_refused():
    message = refusal("planner", bp.WritesInput)
    assert "plan() Observation.ir was modified: plugins must not write to their inputs" in message


@pytest.mark.parametrize(
    ("cls", "expected"),
    [
        (
            bp.Overdriven,
            "control() Command.values = [3.74, 3.74] exceeds the robot's limit "
            "ctx.spec.tau_max = 1.87 N m (step 0, episode 0 of 3",
        ),
        (bp.DividesBySpeed, "control() Command.values = [inf, inf] is not finite (step 0"),
        (bp.Transposed, "control() Command.values has shape (2, 3), expected (3, 2) (B = 3)"),
        (bp.SharedTorque, "batch-dependent: episode 1 (seed 12; kp_velocity="),
        (bp.ClampsTheReference, "control() Reference.v was modified: plugins must not write"),
    ],
    ids=["over the limit", "not finite", "transposed", "batch-dependent", "writes its input"],
)
def test_broken_controllers_are_refused(cls, expected):
    assert expected in refusal("controller", cls)


@pytest.mark.parametrize(
    ("cls", "expected"),
    [
        (bp.SharedNoise, "batch-dependent: episode 1 (seed 12; "),
        (bp.UnwrappedOdometry, "sense() Observation.pose heading = 6.28319 is not wrapped"),
        (
            bp.FarSight,
            "sense() Observation.ir = [2.73542, 2.8, 2.8, 2.8, 2.8] must lie in [0, ir_max]",
        ),
    ],
    ids=["shared generator", "unwrapped odometry", "ranges past ir_max"],
)
def test_broken_robots_are_refused(cls, expected):
    assert expected in refusal("robot", cls)


@pytest.mark.parametrize(
    ("cls", "expected"),
    [
        (bp.LeavesTheBox, "ask() returned point 0 = "),
        (bp.ForgetsTheBest, "result().fun = "),
        (bp.Unseeded, "not deterministic: the same seed asks for different points"),
    ],
)
def test_broken_optimizers_are_refused(cls, expected):
    assert expected in refusal("optimizer", cls)


@pytest.mark.parametrize(
    ("cls", "expected"),
    [
        (bp.DropsTheLast, "run(fn, [0, 1, 2, 3, 4, 5]) gave [0, 1, 4, 9, 16]: expected"),
        (bp.SwallowsErrors, "run() swallowed the exception of a failing task"),
    ],
)
def test_broken_executors_are_refused(cls, expected):
    assert expected in refusal("executor", cls)


def test_broken_scenario_sources_are_refused():
    message = refusal("scenario_source", bp.KeyErrorRoom)
    assert "scenarios('conformance-check-no-such-reference') raised KeyError" in message
    assert "must raise fapf_core.ConfigError" in message
    message = refusal("scenario_source", bp.StartsInTheObstacle, spec="2")
    assert "scenarios('2'): room:0 starts inside an obstacle at [3, 3]" in message


def test_a_class_of_the_wrong_kind_is_refused_on_its_declaration():
    assert refusal("controller", bp.GoToGoal).endswith("not a subclass of fapf_core Controller")
