"""The physical terms of model/terms.py: Jacobians against finite differences, the
compiled and numpy paths against each other, and the composition from a scene."""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np
import pytest

from bundling_pde.model import terms as tm
from bundling_pde.model.full import BundlingPDE, pair_rate_kernel, scene_pair_terms
from bundling_pde.model.operators import clamped_free_operators
from bundling_pde.model.ring import RingPDE, ring_pair_terms
from bundling_pde.model.scene import Scene

LN_A, LN_H = math.log(1e-3), math.log(0.1)
PARAMETERS = {
    "rotlet": (),
    "stokeslet": (LN_A, LN_H),
    "repulsion": (7.5e-3, 4.0),
    "ring stokeslet": (LN_A, LN_H, -math.log(2) / LN_A),
}
TERMS = (tm.ROTLET, tm.STOKESLET, tm.REPULSION, tm.RING_STOKESLET)


def _arguments(count=50, seed=0):
    """Separations at distances 0.3..2 h0, Bu, and fourth differences at random."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, count)
    dist = rng.uniform(0.3, 2.0, count)
    dx, dy = dist * np.cos(angle), dist * np.sin(angle)
    bu_a, bu_b = rng.uniform(-3, 3, (2, count))
    forces = rng.normal(size=(4, count))
    return dx, dy, bu_a, bu_b, forces


def _rate(term, dx, dy, bu_a, bu_b, forces):
    p = PARAMETERS[term.name]
    return np.array(term.rate(dx, dy, dx * dx + dy * dy, bu_a, bu_b, *forces, p))


@pytest.mark.parametrize("term", TERMS, ids=lambda t: t.name)
def test_term_jacobian_matches_finite_differences(term):
    """d(rate on a, rate on b)/d(delta) of each term against central differences."""
    dx, dy, bu_a, bu_b, forces = _arguments()
    p = PARAMETERS[term.name]
    jac = np.array(term.jacobian(dx, dy, dx * dx + dy * dy, bu_a, bu_b, *forces, p))
    jac = np.broadcast_to(jac, (8, dx.size))
    h = 1e-6
    ddx = (_rate(term, dx + h, dy, bu_a, bu_b, forces) - _rate(term, dx - h, dy, bu_a, bu_b, forces)) / (2 * h)  # fmt: skip
    ddy = (_rate(term, dx, dy + h, bu_a, bu_b, forces) - _rate(term, dx, dy - h, bu_a, bu_b, forces)) / (2 * h)  # fmt: skip
    # rows: (a, x), (a, y), (b, x), (b, y); columns of the 2 x 2 blocks: d/dx, d/dy
    fd = np.stack([ddx, ddy], axis=1).reshape(8, -1)
    scale = np.abs(fd).max()
    assert scale > 0
    np.testing.assert_allclose(jac, fd, atol=1e-7 * scale)


@pytest.mark.parametrize(
    "term", (tm.STOKESLET, tm.RING_STOKESLET), ids=lambda t: t.name
)
def test_bending_weight_is_the_derivative_in_the_fourth_difference(term):
    """The weight the Jacobian gives the bending blocks is d(rate on a)/d(d4 r)."""
    dx, dy, bu_a, bu_b, forces = _arguments(seed=1)
    p = PARAMETERS[term.name]
    weight = term.bending_weight(dx * dx + dy * dy, p)
    # the stokeslet couples to the partner's (b's) fourth difference, the ring
    # stokeslet to the filament's own (a's)
    column = 2 if term is tm.STOKESLET else 0
    bumped = forces.copy()
    bumped[column] += 1.0
    slope = _rate(term, dx, dy, bu_a, bu_b, bumped) - _rate(term, dx, dy, bu_a, bu_b, forces)  # fmt: skip
    np.testing.assert_allclose(slope[0], weight, rtol=1e-12, atol=1e-14)


def _compiled(function, width):
    @nb.njit
    def run(dx, dy, bu_a, bu_b, forces, p):  # pragma: no cover - compiled
        out = np.empty((width, dx.size))
        for i in range(dx.size):
            r = function(
                dx[i], dy[i], dx[i] * dx[i] + dy[i] * dy[i], bu_a[i], bu_b[i],
                forces[0, i], forces[1, i], forces[2, i], forces[3, i], p,
            )  # fmt: skip
            for c in range(width):
                out[c, i] = r[c]
        return out

    return run


@pytest.mark.parametrize("term", TERMS, ids=lambda t: t.name)
def test_compiled_and_numpy_paths_agree(term):
    """The same term function, compiled point by point and run on numpy arrays."""
    dx, dy, bu_a, bu_b, forces = _arguments(seed=2)
    p = PARAMETERS[term.name]
    for function, width in ((term.rate, 4), (term.jacobian, 8)):
        numpy = function(dx, dy, dx * dx + dy * dy, bu_a, bu_b, *forces, p)
        compiled = _compiled(function, width)(dx, dy, bu_a, bu_b, forces, p)
        np.testing.assert_allclose(
            compiled, np.broadcast_to(np.array(numpy), compiled.shape), rtol=1e-14
        )


def test_bending_term_is_the_operator_and_linear():
    """The compiled fourth difference equals the sparse operator on the displacement,
    and its finite-difference Jacobian is that operator."""
    n = 32
    op = clamped_free_operators(n)
    rng = np.random.default_rng(3)
    data = rng.normal(size=(4, n))
    bases = np.array([[0.0, 0.5], [0.0, -0.5]])
    out = np.empty_like(data)
    tm.fourth_difference(op.d4_bands, data, bases, out)
    expected = op.fourth_derivative(data.reshape(2, 2, n), bases).reshape(4, n)
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-9 * np.abs(expected).max())  # fmt: skip
    bumped = data.copy()
    bumped[1, 5] += 1.0
    tm.fourth_difference(op.d4_bands, bumped, bases, expected)
    np.testing.assert_allclose(
        expected[1] - out[1],
        op.d4.toarray()[:, 5],
        atol=1e-9 * np.abs(op.d4.data).max(),
    )


def test_chain_is_the_sum_of_its_terms():
    dx, dy, bu_a, bu_b, forces = _arguments(seed=4)
    chosen = (tm.ROTLET, tm.STOKESLET, tm.REPULSION)
    params = tuple(PARAMETERS[t.name] for t in chosen)
    total = tm.chain(tuple(t.rate for t in chosen))(dx, dy, dx * dx + dy * dy, bu_a, bu_b, *forces, params)  # fmt: skip
    parts = sum(_rate(t, dx, dy, bu_a, bu_b, forces) for t in chosen)
    np.testing.assert_allclose(np.array(total), parts, rtol=1e-13, atol=1e-15)
    empty = tm.chain(())(dx, dy, dx * dx, bu_a, bu_b, *forces, ())
    assert np.all(np.array(empty) == 0)


@pytest.mark.parametrize(
    ("changes", "names"),
    [
        ({}, ["rotlet", "stokeslet", "repulsion"]),
        ({"bending_coupling": False}, ["rotlet", "repulsion"]),
        ({"repulsion": None}, ["rotlet", "stokeslet"]),
        ({"repulsion": None, "bending_coupling": False}, ["rotlet"]),
    ],
)
def test_scene_decides_the_terms_once(changes, names):
    """Only the terms a scene needs are composed, in the full and the ring model, and
    the compiled kernel is built once per combination."""
    scene = dataclasses.replace(Scene.two_filaments(3.0), **changes)
    assert [t.name for t in scene_pair_terms(scene)] == names
    ring = [t.name for t in ring_pair_terms(scene)]
    assert ring == [name.replace("stokeslet", "ring stokeslet") for name in names]
    full = BundlingPDE(scene)
    assert pair_rate_kernel(full.terms) is pair_rate_kernel(scene_pair_terms(scene))
    assert [t.name for t in RingPDE(scene).terms] == ring
