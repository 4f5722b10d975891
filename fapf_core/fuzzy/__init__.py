"""Fuzzy inference toolkit shared by planners and controllers (batch first).

MF (membership.py), Variable (variables.py), RuleBase (rules.py), Mamdani (inference.py),
defuzzifiers (defuzz.py), the exact fast centroid (fast.py), the paper's fuzzy PD controller
(pd.py) and figures (plots.py, imported on demand: it loads matplotlib).
"""

from .inference import Mamdani
from .membership import MF
from .rules import RuleBase
from .variables import Variable

__all__ = ["MF", "Mamdani", "RuleBase", "Variable"]
