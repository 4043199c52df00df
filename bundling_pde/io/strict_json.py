"""JSON data that strict parsers accept: what the CLI prints and the study records.

.. autosummary::
   :nosignatures:

   strict_json
"""

from __future__ import annotations

import math


def strict_json(value):
    """`value` as strict JSON data: non-finite floats become `None`, numpy scalars
    Python numbers (booleans stay booleans), tuples lists, keys strings."""
    if isinstance(value, dict):
        return {str(k): strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    try:  # numpy scalars and the like
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if getattr(getattr(value, "dtype", None), "kind", None) == "b":
        return bool(value)
    return number if math.isfinite(number) else None
