"""The configuration: vocabularies, schema and validation at the boundary.

Everything the rest of symdesign knows about its input comes through here:
:mod:`~symdesign.config.vocabulary` spells every word a key may take,
:mod:`~symdesign.config.schema` holds the frozen dataclasses, and
:mod:`~symdesign.config.load` reads TOML, applies ``--set`` overrides and validates
every value once.  This package imports nothing of symdesign but its errors.

The vocabularies are plain tuples and load with the package; the schema and the loader
(dataclasses, TOML) load on first use of one of their names (PEP 562), so that
``symdesign --help`` can read the vocabularies without them.

Examples
--------
>>> from symdesign import config
>>> config.LOOPS, config.load_config("examples/velocity_settling.toml").design.loop
(('velocity', 'position'), 'velocity')
"""

from symdesign.config.vocabulary import *  # noqa: F403
from symdesign.config.vocabulary import __all__ as _vocabulary

#: The names of the schema and the loader, and the module each is defined in.
_LAZY = {
    **{name: "symdesign.config.load" for name in ("load_config", "config_from_dict", "apply_override")},
    **{name: "symdesign.config.schema" for name in ("Config", "Plant", "DesignOptions", "Limits",
                                                     "Reference", "Structure", "Compensation", "Codegen",
                                                     "TABLES", "VALID_KEYS")},
}

__all__ = [*_LAZY, *_vocabulary]  # noqa: PLE0604  (names resolved by __getattr__)


def __getattr__(name: str):
    if name in _LAZY:
        import importlib
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'symdesign.config' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
