import pytest

from fapf_core.errors import ConfigError
from fapf_core.params import build_params, describe, tunable_specs
from fapf_core.registry import get_plugin


def test_out_of_range_value_names_plugin_field_and_range():
    cls = get_plugin("planner", "mapf")
    with pytest.raises(ConfigError) as err:
        cls([{"zeta": 99.0}])
    text = str(err.value)
    assert "mapf" in text and "zeta" in text and "[0.05, 10.0]" in text


def test_unknown_parameter_suggests_the_close_name():
    cls = get_plugin("controller", "pid")
    with pytest.raises(ConfigError, match=r"kp_velocty.*did you mean 'kp_velocity'"):
        build_params(cls.Params, {"kp_velocty": 1.0}, source="pid")


def test_every_parameter_declares_description_and_tunables_have_bounds():
    for kind, name in [
        ("planner", "apf"),
        ("planner", "mapf"),
        ("controller", "pid"),
        ("robot", "sim"),
    ]:
        for spec in describe(get_plugin(kind, name).Params):
            assert spec.description, (name, spec.name)
            if spec.tunable:
                assert spec.lo < spec.hi


def test_the_declared_tunables_are_the_default_and_any_bounded_number_may_be_named():
    model = get_plugin("controller", "pid").Params
    assert [s.name for s in tunable_specs(model, ["kp_velocity"])] == ["kp_velocity"]
    assert len(tunable_specs(model)) == 6
    named = tunable_specs(model, ["integral_limit"])  # not declared tunable, but bounded
    assert [(s.name, s.tunable) for s in named] == [("integral_limit", False)]
    with pytest.raises(ConfigError, match="output: 'output' is not a number with both bounds"):
        tunable_specs(model, ["output"])
    with pytest.raises(ConfigError, match="unknown parameter.*did you mean 'kp_velocity'"):
        tunable_specs(model, ["kp_velcity"])


def test_robot_preset_fills_unset_fields_and_explicit_values_win():
    sim = get_plugin("robot", "sim")
    robot = sim([{"preset": "rover5"}, {"preset": "rover5", "mass": 3.0}, {}])
    assert list(robot.p.mass) == [1.8, 3.0, 10.0]
    assert list(robot.p.wheel_radius) == [0.03, 0.03, 0.3]
