"""The configuration: vocabularies, schema and validation at the boundary.

Everything the rest of symdesign knows about its input comes through here:
:mod:`~symdesign.config.vocabulary` spells every word a key may take,
:mod:`~symdesign.config.schema` holds the frozen dataclasses, and
:mod:`~symdesign.config.load` reads TOML, applies ``--set`` overrides and validates
every value once.  This package imports nothing of symdesign but its errors.
"""

from symdesign.config.load import apply_override, config_from_dict, load_config
from symdesign.config.schema import (
    TABLES,
    VALID_KEYS,
    Compensation,
    Config,
    DesignOptions,
    Limits,
    Plant,
    Reference,
    Structure,
)
from symdesign.config.vocabulary import *  # noqa: F403
from symdesign.config.vocabulary import __all__ as _vocabulary

__all__ = ["load_config", "config_from_dict", "apply_override", "Config", "Plant", "DesignOptions",
           "Limits", "Reference", "Structure", "Compensation", "TABLES", "VALID_KEYS", *_vocabulary]
