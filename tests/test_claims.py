"""The report's verdict on the payload claim, on hand-made study tables: compared scenario by
scenario, so that one scenario's route change does not stand for the payload's effect."""

import pandas as pd
import pytest

from fapf_core.study.claims import payload_insignificant


def table(times: dict[str, tuple[float, float]], arrived: bool = True) -> pd.DataFrame:
    """Two runs per (scheme, scenario, payload); times maps scenario -> (0 kg, 50 kg) time, and
    the distance is the time / 2 (so both change alike)."""
    rows = []
    for scheme in ("FAPF-PID", "FAPF-FC"):
        for scenario, pair in times.items():
            for mass, t in zip((0.0, 50.0), pair, strict=True):
                for seed in range(2):
                    ok = arrived or mass == 0.0 or seed == 0
                    row = {"scheme": scheme, "scenario": scenario, "robot.payload_mass": mass}
                    row |= {"status": "ok", "success": ok, "time": t, "distance": t / 2}
                    rows.append(row | {"seed": seed})
    return pd.DataFrame(rows)


def test_small_changes_in_every_scenario_are_insignificant():
    v = payload_insignificant(table({"gnron": (30.0, 31.5), "ushape": (100.0, 104.0)}))
    assert v.verdict == "reproduced"
    assert "time +4% (ushape) to +5% (gnron)" in v.evidence


@pytest.mark.parametrize(
    ("times", "named"),
    [
        ({"gnron": (30.0, 31.0), "maze": (100.0, 55.0)}, "time -45% (maze)"),
        ({"gnron": (30.0, 34.0), "maze": (100.0, 101.0)}, "to +13% (gnron)"),
    ],
)
def test_one_scenario_changing_by_10_percent_or_more_is_named(times, named):
    v = payload_insignificant(table(times))
    assert v.verdict == "not reproduced"
    assert named in v.evidence


def test_a_lower_success_rate_with_the_load_is_significant():
    v = payload_insignificant(table({"gnron": (30.0, 30.0)}, arrived=False))
    assert v.verdict == "not reproduced"
    assert "success 100% vs 50%" in v.evidence
