"""The paper's claims, checked against a study table (reference/paper-notes.md, section 11).

Each check returns a verdict ("reproduced", "not reproduced", "not testable") and the
evidence in one sentence.  The paper gives no numbers, so only orderings and outcomes are
compared; "insignificant" payload effect is read as: the success rate is unchanged and mean
time and distance of successful runs change by less than `PAYLOAD_TOLERANCE`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import pandas as pd

PAYLOAD_TOLERANCE = (
    0.10  # relative change counted as "insignificant" (our reading; not the paper's)
)
PAYLOAD = "robot.payload_mass"
#: the built-in scenarios of the paper's figures; other scenarios (benchmarks) are not judged
PAPER_SCENARIOS = ("fig13a", "gnron", "ushape", "static_moving", "moving_target", "maze")


@dataclass(frozen=True)
class Verdict:
    claim: str
    verdict: str
    evidence: str


def _rate(frame: pd.DataFrame, column: str) -> float:
    return float(frame[column].astype(float).mean()) if len(frame) else float("nan")


def _ok(table: pd.DataFrame) -> pd.DataFrame:
    return table[table["status"] == "ok"]


def apf_fails(table: pd.DataFrame) -> Verdict:
    claim = "Classical APF-PID fails on Fig 13a (obstacle on the line), GNRON and the U-shape"
    rows = _ok(table)
    rows = rows[
        (rows["scheme"] == "APF-PID") & rows["scenario"].isin(["fig13a", "gnron", "ushape"])
    ]
    if rows.empty:
        return Verdict(claim, "not testable", "no APF-PID runs on fig13a, gnron, ushape")
    rates = rows.groupby("scenario")["success"].mean().astype(float)
    text = ", ".join(f"{k} {v:.0%}" for k, v in rates.items())
    verdict = "reproduced" if (rates == 0).all() else "not reproduced"
    return Verdict(claim, verdict, f"APF-PID success rate: {text}")


def fapf_reaches_goal(table: pd.DataFrame) -> Verdict:
    claim = "FAPF-PID and FAPF-FC reach the goal without collision in every scenario"
    rows = _ok(table)
    rows = rows[rows["scheme"].isin(["FAPF-PID", "FAPF-FC"])]
    if rows.empty:
        return Verdict(claim, "not testable", "no FAPF-PID or FAPF-FC runs")
    bad = rows[~rows["success"].astype(bool) | (rows["collisions"] > 0)]
    if bad.empty:
        return Verdict(claim, "reproduced", f"all {len(rows)} runs reached the goal, no collision")
    worst = bad.groupby(["scheme", "scenario"]).size().sort_values(ascending=False)
    cases = "; ".join(f"{s}/{c}: {n} failed" for (s, c), n in worst.head(6).items())
    return Verdict(claim, "not reproduced", f"{len(bad)} of {len(rows)} runs failed ({cases})")


def fc_faster_on_ushape(table: pd.DataFrame) -> Verdict:
    claim = "On the U-shape, FAPF-FC takes less time and a shorter path than FAPF-PID (Tables 7, 8)"
    rows = _ok(table)
    rows = rows[(rows["scenario"] == "ushape") & rows["success"].astype(bool)]
    means = rows.groupby("scheme")[["time", "distance"]].mean()
    if not {"FAPF-FC", "FAPF-PID"} <= set(means.index):
        return Verdict(claim, "not testable", "FAPF-FC or FAPF-PID never reached the goal there")
    fc, pid = means.loc["FAPF-FC"], means.loc["FAPF-PID"]
    faster = fc["time"] < pid["time"] and fc["distance"] < pid["distance"]
    evidence = (
        f"successful runs: FAPF-FC {fc['time']:.1f} s / {fc['distance']:.2f} m, "
        f"FAPF-PID {pid['time']:.1f} s / {pid['distance']:.2f} m"
    )
    return Verdict(claim, "reproduced" if faster else "not reproduced", evidence)


def payload_insignificant(table: pd.DataFrame) -> Verdict:
    """Compared scenario by scenario: pooled means would mix a route change in one scenario
    (the maze's heavy robot may take a shorter way) with the payload's effect on the others."""
    claim = "The 50 kg payload has an insignificant effect on FAPF time and distance (Table 5)"
    rows = _ok(table)
    rows = rows[rows["scheme"].isin(["FAPF-PID", "FAPF-FC"])]
    if PAYLOAD not in rows or rows[PAYLOAD].nunique() < 2:
        return Verdict(claim, "not testable", "the payload was not varied")
    light, heavy = sorted(rows[PAYLOAD].unique())[0], sorted(rows[PAYLOAD].unique())[-1]
    parts, significant = [], False
    for scheme, group in rows.groupby("scheme"):
        a, b = group[group[PAYLOAD] == light], group[group[PAYLOAD] == heavy]
        sa, sb = _rate(a, "success"), _rate(b, "success")
        significant |= sa != sb
        changes = _changes(a[a["success"].astype(bool)], b[b["success"].astype(bool)])
        text = f"{scheme}: success {sa:.0%} vs {sb:.0%}"
        if len(changes):
            significant |= bool((changes.abs() >= PAYLOAD_TOLERANCE).any(axis=None))
            text += ", " + ", ".join(
                f"{k} {changes[k].min():+.0%} ({changes[k].idxmin()}) to "
                f"{changes[k].max():+.0%} ({changes[k].idxmax()})"
                for k in ("time", "distance")
            )
        parts.append(text)
    if rows.groupby("scheme")["success"].sum().eq(0).all():
        return Verdict(claim, "not testable", "no FAPF run reached the goal; " + "; ".join(parts))
    verdict = "not reproduced" if significant else "reproduced"
    return Verdict(
        claim, verdict, f"{light:g} kg vs {heavy:g} kg, per scenario: " + "; ".join(parts)
    )


def _changes(light: pd.DataFrame, heavy: pd.DataFrame) -> pd.DataFrame:
    """Relative change of the mean time and distance of successful runs, heavy against light,
    per scenario where both arrived (rows: scenarios)."""
    means = [runs.groupby("scenario")[["time", "distance"]].mean() for runs in (light, heavy)]
    return (means[1] / means[0] - 1).dropna()


CHECKS: list[Callable[[pd.DataFrame], Verdict]] = [
    apf_fails,
    fapf_reaches_goal,
    fc_faster_on_ushape,
    payload_insignificant,
]


def check_claims(table: pd.DataFrame) -> list[Verdict]:
    """Every claim's verdict for this table (its rows on the paper's scenarios)."""
    table = table[table["scenario"].isin(PAPER_SCENARIOS)]
    return [check(table) for check in CHECKS]
