"""Scenes and scene files: validation with errors naming the parameter."""

from __future__ import annotations

import numpy as np
import pytest

from bundling_pde.model.scene import Repulsion, Scene


def test_ring_and_bundling_number_conversion():
    """Bu_N = (N - 1) Bu_j (Eq. eq:finalN): ring_number=True converts."""
    scene = Scene.ring(6, 40.0, ring_number=True)
    np.testing.assert_allclose(scene.bundling_number, 8.0)
    assert Scene.ring(6, 8.0).ring_symmetry() == 6
    np.testing.assert_allclose(np.hypot(*scene.bases.T), 0.5)
    np.testing.assert_allclose(
        Scene.ring(2, 1.0).bases, [[0, -0.5], [0, 0.5]], atol=1e-15
    )


def test_labels_and_copy():
    scene = Scene.two_filaments(3.0)
    assert scene.labels == ["x1", "y1", "x2", "y2"]
    assert scene.with_bundling_number([1, 2]).bundling_number.tolist() == [1, 2]
    assert scene.ring_symmetry() == 2
    assert scene.with_bundling_number([1, 2]).ring_symmetry() == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"eps_a": 0.2}, "eps_a"),
        ({"eps_a": -1e-3}, "eps_a"),
        ({"eps_h": 1.5}, "eps_h"),
        ({"eps_a": float("nan")}, "eps_a"),
        ({"bundling_number": [1, 2, 3]}, "bundling_number"),
        ({"bundling_number": float("inf")}, "bundling_number"),
        ({"bases": [[0, 0], [0, 0]]}, "coincide"),
        ({"bases": [[0, 0], [0, 0.015]]}, "radii"),
        ({"bases": np.zeros((0, 2)), "bundling_number": []}, "bases"),
        ({"repulsion": Repulsion(4, 1)} | {"bases": [[0, 0], [np.nan, 1]]}, "bases"),
    ],
)
def test_invalid_scenes(kwargs, match):
    args = {"bases": [[0, -0.5], [0, 0.5]], "bundling_number": 1.0} | kwargs
    with pytest.raises(ValueError, match=match):
        Scene(**args)


@pytest.mark.parametrize(
    ("q", "strength", "match"), [(0.5, 1, "q"), (4, -1, "strength")]
)
def test_invalid_repulsion(q, strength, match):
    with pytest.raises(ValueError, match=match):
        Repulsion(q, strength)


def test_scene_file_round_trip(tmp_path):
    scene = Scene(
        [[0, -0.5], [0.1, 0.5], [0.6, 0.1]],
        [30, 20, -10],
        eps_h=0.2,
        repulsion=Repulsion(6, 10),
        bending_coupling=False,
    )
    path = tmp_path / "scene.toml"
    path.write_text(scene.to_toml())
    back = Scene.from_file(path)
    np.testing.assert_array_equal(back.bases, scene.bases)
    np.testing.assert_array_equal(back.bundling_number, scene.bundling_number)
    assert (back.eps_a, back.eps_h, back.repulsion, back.bending_coupling) == (
        scene.eps_a,
        scene.eps_h,
        scene.repulsion,
        scene.bending_coupling,
    )


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("eps_a = 1e-3\n", "filament"),
        ("[[filament]]\nbase = [0, 0]\n", "bu"),
        ("[[filament]]\nbu = 1\n", "base"),
        ("[[filament]]\nbase = [0]\nbu = 1\n", "base"),
        ("[[filament]]\nbase = [0, 0]\nbu = 'fast'\n", "bu"),
        ("eps_a = 0.5\n[[filament]]\nbase = [0, 0]\nbu = 1\n", "eps_a"),
        ("eps_h = 'x'\n[[filament]]\nbase = [0, 0]\nbu = 1\n", "eps_h"),
        ("colour = 1\n[[filament]]\nbase = [0, 0]\nbu = 1\n", "colour"),
        ("[[filament]]\nbase = [0, 0]\nbu = 1\n[repulsion]\nq = 'a'\n", "repulsion.q"),
        ("[[filament]\n", "TOML"),
    ],
)
def test_invalid_scene_files(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        Scene.from_file(path)


def test_missing_scene_file(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        Scene.from_file(tmp_path / "nope.toml")


def test_ring_scene_file_says_which_bundling_number(tmp_path):
    """bu_n is the paper's N-filament Bu_N = (N - 1) Bu_j; bu is per filament."""
    path = tmp_path / "ring.toml"
    path.write_text("[ring]\nnum_filaments = 6\nbu_n = 40\n")
    scene = Scene.from_file(path)
    assert scene.ring_symmetry() == 6
    np.testing.assert_allclose(scene.bundling_number, 8.0)
    path.write_text("[ring]\nnum_filaments = 6\nbu = 40\n")
    np.testing.assert_allclose(Scene.from_file(path).bundling_number, 40.0)
    for text, word in [
        ("[ring]\nnum_filaments = 6\nbu = 4\nbu_n = 4\n", "exactly one"),
        ("[ring]\nnum_filaments = 1\nbu = 4\n", "num_filaments"),
        (
            "[ring]\nnum_filaments = 3\nbu = 4\n[[filament]]\nbase = [0, 0]\nbu = 1\n",
            "either",
        ),
    ]:
        path.write_text(text)
        with pytest.raises(ValueError, match=word):
            Scene.from_file(path)
