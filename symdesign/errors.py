"""Typed errors of symdesign.

Every error raised on bad input derives from :class:`SymdesignError` and carries a
message that names the offending value and says what would be valid, so that the
command line can print it as one line and exit with status 2.
"""

from __future__ import annotations

__all__ = [
    "SymdesignError",
    "ConfigError",
    "ParameterError",
    "NotCoprimeError",
    "DegreeError",
    "EffortLimitError",
    "UnplaceableLoopError",
    "UnknownQuantityError",
    "QuantizationError",
    "ToolError",
]


class SymdesignError(Exception):
    """Base class of every error symdesign raises on bad input."""


class ConfigError(SymdesignError, ValueError):
    """The configuration file or an override is malformed (unknown key, bad type, missing file)."""


class ParameterError(ConfigError):
    """A parameter value is outside its physical or mathematical range."""


class NotCoprimeError(SymdesignError, ArithmeticError):
    """Two polynomials of a Diophantine equation share a root, so no solution exists."""


class DegreeError(SymdesignError, ArithmeticError):
    """The requested degrees of a Diophantine solution admit no solution."""


class EffortLimitError(ParameterError):
    """No Diophantine degree (up to ``max_extra_degree``) meets a peak-command or peak-force limit."""


class UnplaceableLoopError(ConfigError):
    """The chosen loop structure cannot place the poles of the chosen design model for any
    gain (the LuGre velocity loop keeps a closed-loop pole at ``s = 0``)."""


class UnknownQuantityError(SymdesignError, KeyError):
    """A name asked for is not one of the design quantities (``Derivation.quantity``)."""

    def __str__(self) -> str:          # the message, not KeyError's quoted repr of it
        return str(self.args[0]) if self.args else ""


class QuantizationError(ParameterError):
    """The controller as stored (``[codegen]`` precision and realization) would make the closed
    loop unstable, though the design is stable (:mod:`symdesign.codegen.quantization`)."""


class ToolError(SymdesignError, RuntimeError):
    """A program symdesign runs is missing or failed (the C compiler that builds an FMU's
    binary, ``generate --lang fmu``)."""
