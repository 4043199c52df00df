"""Shared fixtures: small scenes and a log-log slope helper."""

from __future__ import annotations

import numpy as np
import pytest


def slope(x, y) -> float:
    """Least-squares slope of log(y) against log(x)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


@pytest.fixture
def rng():
    return np.random.default_rng(1)
