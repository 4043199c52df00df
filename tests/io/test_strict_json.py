"""strict_json: what the CLI prints and the study records parse in strict readers."""

from __future__ import annotations

import json
import math

import numpy as np

from bundling_pde.io.strict_json import strict_json


def test_non_finite_numbers_become_null_and_numpy_scalars_python_numbers():
    data = {
        "nan": math.nan,
        "inf": np.float32(np.inf),
        "f32": np.float32(1.5),
        "flag": np.bool_(True),
        1: (np.float64(-np.inf), [2, None, "x"]),
    }
    out = strict_json(data)
    assert out == {
        "nan": None,
        "inf": None,
        "f32": 1.5,
        "flag": True,
        "1": [None, [2, None, "x"]],
    }
    assert type(out["f32"]) is float and type(out["flag"]) is bool
    json.dumps(out, allow_nan=False)  # strict JSON
