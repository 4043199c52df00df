"""Argument checks shared by every layer: one rule for "a positive finite number".

Each check names the parameter and the allowed range, raises :class:`TypeError` for a
value of the wrong kind (a string, a bool, None where a number is needed) and
:class:`ValueError` for a number out of range, and returns the value as a plain Python
number, so that numpy scalars (``float32``, ``int64``) become ``float`` / ``int`` and
can be written to JSON.

.. autosummary::
   :nosignatures:

   is_real
   real
   positive
   nonnegative
   integer
   flag
"""

from __future__ import annotations

import math

import numpy as np


def is_real(value) -> bool:
    """Whether `value` is a real number of Python or numpy (not a bool or string)."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def real(name: str, value, *, allow_none: bool = False) -> float | None:
    """`value` as a finite float; TypeError / ValueError naming `name`.

    Args:
        name (str): the parameter's name, for the message
        value: the value to check
        allow_none (bool): accept (and return) `None`
    """
    if value is None and allow_none:
        return None
    if not is_real(value):
        raise TypeError(f"{name} must be a finite number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def positive(name: str, value, *, allow_none: bool = False) -> float | None:
    """`value` as a float in (0, inf); TypeError / ValueError naming `name`."""
    if value is None and allow_none:
        return None
    if not is_real(value):
        raise TypeError(f"{name} must be a positive finite number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def nonnegative(name: str, value) -> float:
    """`value` as a float in [0, inf); TypeError / ValueError naming `name`."""
    if not is_real(value):
        raise TypeError(f"{name} must be a finite number >= 0, got {value!r}")
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def integer(name: str, value, *, minimum: int | None = None) -> int:
    """`value` as an int (>= `minimum`); a float or bool is a TypeError."""
    if not (isinstance(value, int | np.integer) and not isinstance(value, bool)):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    return int(value)


def flag(name: str, value) -> bool:
    """`value` as a bool; anything but True / False (e.g. ``"no"``) is a TypeError."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)
