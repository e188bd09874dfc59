"""JSON-safe values: what every ``--json`` output and the report's ``report.json`` print.

>>> json_safe({"a": float("inf"), "b": [1.5, float("nan")], "c": (2, "x")})
{'a': None, 'b': [1.5, None], 'c': [2, 'x']}
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["json_safe"]


def json_safe(obj: Any) -> Any:
    """``obj`` with non-finite floats replaced by ``None`` and tuples by lists (recursively)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj
