"""studies/paper_tuned.toml is the paper study with each scheme tuned by a stage that repeats the
`fapf tune` run of its shipped file; a stage tunes with the objective weights it is given."""

import tomllib

import pytest
from fapf_testing import ROOT

from fapf_core.errors import ConfigError
from fapf_core.study.expand import load_study

STUDIES = ROOT / "studies"
SHIPPED = {"APF-PID": "apf.toml", "FAPF-PID": "fapf_pid.toml", "FAPF-FC": "fapf_fc.toml"}


def test_each_stage_repeats_the_tune_run_that_made_the_shipped_file():
    study = load_study(STUDIES / "paper_tuned.toml", tuning="skip")
    paper = load_study(STUDIES / "paper.toml")
    configs = [
        {(t.scheme, t.scenario_label, t.seed, t.params["robot"]["payload_mass"]) for t in s.trials}
        for s in (study, paper)
    ]
    assert len(study.trials) == 360 and configs[0] == configs[1]
    for label, name in SHIPPED.items():
        scheme, stage = study.spec.schemes[label], study.spec.schemes[label].tune
        shipped = tomllib.loads((STUDIES / "tuned" / name).read_text())
        made = shipped["provenance"]
        settings = made["optimizer"]["settings"]
        assert (scheme.planner, scheme.controller) == (
            shipped["planner"]["name"],
            shipped["controller"]["name"],
        )
        assert stage.scenarios == made["scenarios"] and stage.seeds == made["seeds"]
        assert stage.vary == made.get("vary", {})
        assert stage.weights == made["objective"]["weights"]
        assert stage.cap == made["objective"].get("cap")
        assert (stage.optimizer, stage.seed) == (
            made["optimizer"]["name"],
            made["optimizer"]["seed"],
        )
        assert stage.settings == {"swarm_size": settings["swarm_size"]}
        assert stage.budget // settings["swarm_size"] == settings["iterations"]
        (role,) = stage.params
        assert {tuned.partition(".")[0] for tuned in made["tuned"]} == {role}


STAGE = """\
[study]
name = "weights"
scenarios = ["moving_target"]
seeds = [0]

[schemes.APF-PID]
planner = "apf"
controller = "pid"

[schemes.APF-PID.tune]
params = ["planner.zeta"]
budget = 2
settings = {{ swarm_size = 2 }}
weights = {weights}
"""


def test_a_stage_tunes_with_its_weights_and_refuses_an_unknown_term(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(STAGE.format(weights="{ mse = 1.0, time = 0.5, failure = 7.0 }"))
    load_study(path, tuning="run")
    made = tomllib.loads((tmp_path / "results" / "weights" / "tuned" / "APF-PID.toml").read_text())
    weights = made["provenance"]["objective"]["weights"]
    assert weights == {"mse": 1.0, "time": 0.5, "distance": 0.0, "collision": 1.0, "failure": 7.0}
    path.write_text(STAGE.format(weights="{ tme = 0.5 }"))
    with pytest.raises(ConfigError, match="did you mean 'time'") as err:
        load_study(path, out=tmp_path / "other", tuning="run")
    assert err.value.field == "schemes.APF-PID.tune.weights"
