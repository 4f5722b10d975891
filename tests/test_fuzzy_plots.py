"""Fuzzy plots: memberships of both FLCs, control surfaces, rule activations, written as PNG."""

from __future__ import annotations

import numpy as np
import pytest
from fapf_plugins.controllers.fuzzy import FuzzyController
from PIL import Image

from fapf_core.fuzzy.plots import plot_activations, plot_memberships, plot_surface


def _is_real_png(path, min_size=(300, 300)) -> None:
    assert path.exists() and path.stat().st_size > 10_000
    image = np.asarray(Image.open(path).convert("L"), dtype=float)
    assert image.shape[1] >= min_size[0] and image.shape[0] >= min_size[1]
    assert image.std() > 10  # not a blank canvas


def test_membership_surface_and_activation_plots(tmp_path):
    ctrl = FuzzyController({"velocity_e_r2": 0.5, "azimuth_u_c3": 0.8})
    flcs = {role: ctrl.build(role) for role in ("velocity", "azimuth")}
    _is_real_png(plot_memberships(flcs, tmp_path / "mfs.png"))
    for role, flc in flcs.items():
        _is_real_png(plot_surface(flc, tmp_path / f"surface_{role}.png", title=role, n=25))
    path = plot_activations(flcs["azimuth"], 0.2, -0.45, tmp_path / "rules.png")
    _is_real_png(path)


def test_plots_of_per_item_parameters_pick_the_item(tmp_path):
    ctrl = FuzzyController([{}, {"velocity_u_r1": 0.3}])
    flc = ctrl.build("velocity")
    assert flc.out_mf.shape[0] == 2
    _is_real_png(plot_surface(flc, tmp_path / "s.png", n=9, item=1))
    _is_real_png(plot_activations(flc, 0.1, 0.1, tmp_path / "a.png", item=1))


def test_rule_activations_at_a_step_of_an_episode(tmp_path):
    """The heatmaps show the inputs the controller really saw at that step."""
    from fapf_core.build import make
    from fapf_core.episode import run_episode
    from fapf_core.scenario import load_scenario

    robot, planner = make("robot", "sim", [{}]), make("planner", "fapf", [{}])
    controller = make("controller", "fuzzy", [{}])
    result = run_episode(load_scenario("gnron"), robot, planner, controller)
    step = 100
    inputs = controller.inputs_at(result.trajectory, step)
    e_v, de_v = inputs["velocity"]
    # at steady cruise the velocity error is small; the inputs are normalised to [-1, 1]
    assert abs(e_v[0]) < 0.5 and -1 <= de_v[0] <= 1
    k_e = controller.params[0].azimuth_k_e
    tr = result.trajectory
    heading_error = tr["theta_ref"][step, 0] - tr["odom"][step, 0, 2]
    assert inputs["azimuth"][0][0] == pytest.approx(np.clip(k_e * heading_error, -1, 1))
    paths = controller.plot_activations_at(result.trajectory, step, tmp_path)
    assert [p.name for p in paths] == [
        "activations_velocity_step100.png",
        "activations_azimuth_step100.png",
    ]
    assert all(p.stat().st_size > 20_000 for p in paths)
