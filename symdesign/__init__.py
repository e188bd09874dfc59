"""symdesign: symbolic-first design of friction-compensating motion controllers.

The pipeline: a :class:`~symdesign.config.Config` (plant, specs, structural
choices) -> :func:`~symdesign.symbolic.derivation.derive` (SymPy closed forms, cached by
structure) -> :func:`~symdesign.designs.evaluate.design` (numbers, from the closed forms) ->
python-control objects, JSON, generated code.  :func:`~symdesign.twin.design.numeric_design`
is the independent numeric design the closed forms are checked against.

Examples
--------
>>> import symdesign
>>> cfg = symdesign.config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                                   "design": {"loop": "velocity", "Pv": 50.975}})
>>> round(symdesign.design(cfg).N1[0], 6)
2.136004
"""

from symdesign.config import Config, Structure, config_from_dict, load_config
from symdesign.designs.evaluate import Design, design
from symdesign.errors import ConfigError, DegreeError, NotCoprimeError, ParameterError, SymdesignError
from symdesign.symbolic.derivation import Derivation, derive

__version__ = "0.1.0"

__all__ = [
    "Config", "Structure", "config_from_dict", "load_config",
    "Derivation", "derive", "Design", "design",
    "SymdesignError", "ConfigError", "ParameterError", "NotCoprimeError", "DegreeError",
    "__version__",
]
