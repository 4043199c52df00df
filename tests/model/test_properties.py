"""Property-based tests of scene construction and scene files (hypothesis).

Every invalid input must give a ValueError naming the parameter; no valid input may
crash; through the command line the same cases print one line and exit non-zero.
"""

from __future__ import annotations

import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bundling_pde.cli import main
from bundling_pde.model.scene import Scene

SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
finite = st.floats(-1e3, 1e3, allow_nan=False)
eps_h = st.floats(1e-3, 0.999)


@st.composite
def valid_scenes(draw):
    """Scenes with 1-5 filaments whose bases are at least 2.5 radii apart."""
    e_h = draw(eps_h)
    e_a = e_h * draw(st.floats(1e-6, 0.999))
    radius = e_a / e_h
    num = draw(st.integers(1, 5))
    bases: list[list[float]] = []
    for _ in range(num):
        x, y = draw(finite), draw(finite)
        if all(math.hypot(x - a, y - b) > 2.5 * radius for a, b in bases):
            bases.append([x, y])
    bu = draw(st.lists(finite, min_size=len(bases), max_size=len(bases)))
    return dict(bases=bases, bundling_number=bu, eps_a=e_a, eps_h=e_h)


@SETTINGS
@given(valid_scenes())
def test_valid_scenes_build_and_round_trip(kwargs):
    scene = Scene(
        kwargs["bases"],
        kwargs["bundling_number"],
        eps_a=kwargs["eps_a"],
        eps_h=kwargs["eps_h"],
    )
    again = Scene.from_dict(scene.to_dict())
    np.testing.assert_array_equal(again.bases, scene.bases)
    np.testing.assert_array_equal(again.bundling_number, scene.bundling_number)
    assert (again.eps_a, again.eps_h) == (scene.eps_a, scene.eps_h)


@SETTINGS
@given(eps_h, st.floats(1.0, 1e3))
def test_eps_a_not_below_eps_h_names_eps_a(e_h, factor):
    with pytest.raises(ValueError, match="eps_a"):
        Scene.two_filaments(1.0, eps_a=e_h * factor, eps_h=e_h)


@SETTINGS
@given(st.one_of(st.floats(-1e3, 0.0), st.floats(1.0, 1e3), st.just(math.nan)))
def test_eps_h_outside_unit_interval_names_eps_h(e_h):
    with pytest.raises(ValueError, match="eps_h"):
        Scene.two_filaments(1.0, eps_a=1e-4, eps_h=e_h)


@SETTINGS
@given(finite, finite)
def test_coincident_bases_named(x, y):
    with pytest.raises(ValueError, match="bases of filaments 1 and 2 coincide"):
        Scene([[x, y], [x, y]], 1.0)


@SETTINGS
@given(st.floats(0.0, 1.0), st.floats(0.0, 2 * math.pi))
def test_bases_within_one_radius_named(frac, angle):
    radius = 1e-3 / 0.1
    dist = frac * radius
    with pytest.raises(ValueError, match="bases of filaments 1 and 2"):
        Scene([[0.0, 0.0], [dist * math.cos(angle), dist * math.sin(angle)]], 1.0)


@SETTINGS
@given(
    st.lists(
        st.one_of(finite, st.sampled_from([math.nan, math.inf, -math.inf])),
        min_size=2,
        max_size=2,
    ).filter(lambda v: not np.all(np.isfinite(v)))
)
def test_non_finite_bundling_number_named(bu):
    with pytest.raises(ValueError, match="bundling_number"):
        Scene.two_filaments(bu)


toml_values = st.recursive(
    st.one_of(
        st.booleans(),
        st.integers(-(10**6), 10**6),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=5),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.dictionaries(
            st.sampled_from(["base", "bu", "q", "strength", "x"]), inner, max_size=3
        ),
    ),
    max_leaves=8,
)
keys = st.sampled_from(
    ["eps_a", "eps_h", "filament", "repulsion", "hydrodynamics", "other"]
)


@SETTINGS
@given(st.dictionaries(keys, toml_values, max_size=4))
def test_arbitrary_scene_tables_give_value_error_or_scene(data):
    """Scene files of any shape: a Scene or a ValueError, never another exception."""
    try:
        scene = Scene.from_dict(data)
    except ValueError as err:
        assert str(err)
    else:
        assert scene.num_filaments >= 1


@st.composite
def filament_tables(draw):
    fil = {}
    if draw(st.booleans()):
        fil["base"] = draw(
            st.one_of(st.lists(finite, min_size=2, max_size=2), toml_values)
        )
    if draw(st.booleans()):
        fil["bu"] = draw(st.one_of(finite, toml_values))
    return fil


@SETTINGS
@given(st.lists(filament_tables(), min_size=1, max_size=3))
def test_filament_tables_name_their_key(filaments):
    """A [[filament]] without `bu` or `base`, or with bad values, names the key."""
    try:
        Scene.from_dict({"filament": filaments})
    except ValueError as err:
        msg = str(err)
        assert msg.startswith("filament ") or "bases" in msg, msg
    else:
        assert all("bu" in f and "base" in f for f in filaments)


SCENE_TEXT = (ROOT / "scenes" / "two_filaments.toml").read_text()
TOKENS = [
    "nan", "inf", "-inf", "-1", "0", "1e400", "1e-300", "'x'", '"30"', "[1]",
    "[0, 0]", "[0.0, 0.5, 1.0]", "true", "{}", "{ q = 4 }", "[[1, 2]]", "2024-01-01",
]  # fmt: skip
"""values a mutation may put after an `=`"""
LINES = [
    "[[filament]]", "[repulsion]", "[hydrodynamics]", "[ring]", "bu = 5",
    "base = [0.3, 0.1]", "strength = 0", "q = 0.5", "num_filaments = 4",
    "bending_coupling = false", "colour = 'red'", "[[filament]", "= 1", "\\xff",
]  # fmt: skip
"""lines a mutation may insert"""


@st.composite
def mutated_scene_files(draw) -> str:
    """The default scene file with 1-3 random line edits (valid TOML or not)."""
    lines = SCENE_TEXT.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["value", "delete", "insert", "duplicate"]))
        if kind == "value" and "=" in lines[k]:
            key = lines[k].split("=")[0]
            lines[k] = f"{key}= {draw(st.sampled_from(TOKENS))}"
        elif kind == "delete":
            del lines[k]
        elif kind == "insert":
            lines.insert(k, draw(st.sampled_from(LINES)))
        else:
            lines.insert(k, lines[k])
        if not lines:
            lines = [""]
    return "\n".join(lines) + "\n"


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated_scene_files(), st.sampled_from(["steady", "run", "continue"]))
def test_cli_on_mutated_scene_files_never_tracebacks(tmp_path_factory, text, command):
    """Random edits of a valid scene file: a JSON result, or one line and exit 2."""
    path = tmp_path_factory.mktemp("mut") / "scene.toml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    extra = {
        "steady": ["--t-max", "0.01", "--max-wall", "2"],
        "run": ["--t-end", "0.01", "--max-wall", "2"],
        "continue": ["--to", "0.2"],
    }[command]
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main([command, str(path), "--grid-points", "8", *extra])
    assert "Traceback" not in err.getvalue()
    assert code in (0, 1, 2, 3, 4), (code, err.getvalue())
    if code in (1, 2):
        assert out.getvalue() == ""
    if code != 0:
        assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
    if code in (0, 3):
        json.loads(out.getvalue(), parse_constant=_not_strict)  # strict JSON


def _not_strict(name):
    raise AssertionError(f"not strict JSON: {name}")
