"""Extension point: a scheme's ``[schemes.<label>.tune]`` stage, run before its trials.

The intended flow: tune `tune.params` of the scheme with `tune.optimizer` on `tune.scenarios`
(ask/tell, evaluations batched like trials), write the best point as a parameter file
(the `fapf tune` format) into the study's output folder, and use it as the scheme's
`params_file`, so the tuned values feed every later trial and appear in the table.
Until the tuner (`fapf tune`) lands, a study asking for a tuning stage is refused up front.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import ConfigError

if TYPE_CHECKING:
    from .expand import Study
    from .model import Scheme


def tuned_params(study: Study, label: str, scheme: Scheme) -> dict[str, dict[str, Any]]:
    """The tuned parameters of a scheme (role -> values); not available yet."""
    raise ConfigError(
        str(study.path),
        f"schemes.{label}.tune",
        "tuning stages are not supported yet; run `fapf tune` and point the scheme's "
        "params_file at the parameter file it writes",
    )
