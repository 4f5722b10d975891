"""Rule bases written as readable tables, checked when built.

A rule base maps one label per input to one output label.  Three checks (each can be relaxed):

- complete: every combination of input labels has a rule;
- consistent: no combination has two different consequents (a grid cannot, a list can);
- continuous: rules whose antecedents are neighbours (one input one label apart) have
  consequents at most one label apart (labels are ordered, e.g. NB < NM < ... < PB).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from fapf_core.errors import ConfigError, did_you_mean

Array = np.ndarray
SOURCE = "fuzzy rule base"


def _index(label: str, labels: Sequence[str], where: str) -> int:
    if label not in labels:
        raise ConfigError(
            SOURCE,
            where,
            f"unknown label {label!r}{did_you_mean(label, labels)}; labels: {' '.join(labels)}",
        )
    return list(labels).index(label)


@dataclass(frozen=True)
class RuleBase:
    """Rules as integer arrays: antecedents (R, n_inputs) and consequents (R,) label indices."""

    inputs: tuple[tuple[str, ...], ...]
    output: tuple[str, ...]
    antecedents: Array
    consequents: Array

    @classmethod
    def from_rules(
        cls,
        rules: Iterable[tuple[Sequence[str], str]],
        inputs: Sequence[Sequence[str]],
        output: Sequence[str],
        *,
        complete: bool = True,
        continuous: bool = True,
    ) -> RuleBase:
        """Build from (input labels, output label) pairs; refuse unknown labels and conflicts."""
        ins = tuple(tuple(labels) for labels in inputs)
        seen: dict[tuple[int, ...], int] = {}
        for n, (ante, cons) in enumerate(rules):
            if len(ante) != len(ins):
                raise ConfigError(SOURCE, f"rule {n}", f"needs {len(ins)} input labels: {ante}")
            key = tuple(_index(a, lab, f"rule {n}") for a, lab in zip(ante, ins, strict=True))
            value = _index(cons, output, f"rule {n}")
            if key in seen and seen[key] != value:
                raise ConfigError(
                    SOURCE,
                    f"rule {n}",
                    f"inconsistent: IF {' AND '.join(ante)} THEN {cons}, but an earlier rule "
                    f"says THEN {output[seen[key]]}",
                )
            seen[key] = value
        base = cls(
            ins,
            tuple(output),
            np.array(list(seen), dtype=int).reshape(-1, len(ins)),
            np.array(list(seen.values()), dtype=int),
        )
        if complete:
            base.check_complete()
        if continuous:
            base.check_continuous()
        return base

    @classmethod
    def from_grid(
        cls,
        table: str,
        *,
        rows: Sequence[str],
        cols: Sequence[str],
        output: Sequence[str],
        continuous: bool = True,
    ) -> RuleBase:
        """Build a two-input base from text: a header of column labels, then one line per row.

        Each line is the row label followed by one output label per column; a cell of ``-``
        means "no rule" and is refused as incomplete.
        """
        lines = [line.split() for line in table.strip().splitlines() if line.strip()]
        if not lines or lines[0] != list(cols):
            got = " ".join(lines[0]) if lines else "(empty)"
            raise ConfigError(SOURCE, "header", f"expected columns {' '.join(cols)}, got {got}")
        if [line[0] for line in lines[1:]] != list(rows):
            got = " ".join(line[0] for line in lines[1:])
            raise ConfigError(SOURCE, "rows", f"expected rows {' '.join(rows)}, got {got}")
        rules = []
        for line in lines[1:]:
            if len(line) != len(cols) + 1:
                raise ConfigError(
                    SOURCE, f"row {line[0]}", f"has {len(line) - 1} cells, expected {len(cols)}"
                )
            for col, cell in zip(cols, line[1:], strict=True):
                if cell == "-":
                    raise ConfigError(SOURCE, f"row {line[0]}, column {col}", "incomplete: no rule")
                _index(cell, output, f"row {line[0]}, column {col}")
                rules.append(((line[0], col), cell))
        return cls.from_rules(rules, (rows, cols), output, continuous=continuous)

    def _describe(self, ante: Sequence[int]) -> str:
        return " AND ".join(self.inputs[j][i] for j, i in enumerate(ante))

    def check_complete(self) -> None:
        """Refuse a base that leaves some input combination without a rule."""
        have = {tuple(a) for a in self.antecedents.tolist()}
        every = itertools.product(*(range(len(labels)) for labels in self.inputs))
        missing = [combo for combo in every if combo not in have]
        if missing:
            shown = "; ".join(self._describe(m) for m in missing[:5])
            more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
            raise ConfigError(SOURCE, "completeness", f"no rule for {shown}{more}")

    def check_continuous(self) -> None:
        """Refuse neighbouring antecedents whose consequents jump by more than one label."""
        lookup = {
            tuple(a): c for a, c in zip(self.antecedents.tolist(), self.consequents, strict=True)
        }
        for ante, cons in lookup.items():
            for j in range(len(ante)):
                nb = (*ante[:j], ante[j] + 1, *ante[j + 1 :])
                if nb in lookup and abs(int(lookup[nb]) - int(cons)) > 1:
                    raise ConfigError(
                        SOURCE,
                        "continuity",
                        f"IF {self._describe(ante)} THEN {self.output[cons]} is next to "
                        f"IF {self._describe(nb)} THEN {self.output[lookup[nb]]}: neighbouring "
                        "rules may differ by at most one label",
                    )

    def __len__(self) -> int:
        return len(self.consequents)

    def grid(self) -> list[list[str]]:
        """Two-input bases as a table of output labels (rows: first input), '-' for no rule."""
        out = [["-"] * len(self.inputs[1]) for _ in self.inputs[0]]
        for (i, j), c in zip(self.antecedents.tolist(), self.consequents, strict=True):
            out[i][j] = self.output[c]
        return out
