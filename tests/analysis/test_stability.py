"""The ansatz of Eq. guess and its linear stability (Eq. eq:linear)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from bundling_pde.analysis.asymptotics import small_bu_shape
from bundling_pde.analysis.continuation import BundlingFamily, leading_eigenvalues
from bundling_pde.analysis.stability import (
    ansatz_base_state,
    ansatz_leading_eigenvalues,
    critical_point_track,
    fourth_order_d4,
    linear_operator,
    reference_critical_point,
    zero_crossing,
)
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene


def test_fourth_order_d4_order_and_beam_eigenvalue():
    from numpy.polynomial import Polynomial

    from bundling_pde.analysis.asymptotics import _solve_clamped_free

    u = _solve_clamped_free(Polynomial([1, 2, 0, 0, 0, 3]))  # degree 9, meets BCs
    errs = []
    for n in (16, 32):
        s, d4 = fourth_order_d4(n)
        errs.append(np.abs(d4 @ u(s) - u.deriv(4)(s)).max())
    assert np.log2(errs[0] / errs[1]) > 3.5  # fourth order
    vals = np.linalg.eigvals(-fourth_order_d4(48)[1])
    assert np.max(vals.real) == pytest.approx(-(1.8751040687**4), rel=1e-6)


def test_ansatz_at_reference_is_small_bu_solution():
    s = np.linspace(0, 1, 11)
    crit = reference_critical_point()
    x_b, y_b, _, _ = ansatz_base_state(1.0, s, crit)
    x_o, y_o = small_bu_shape(1.0, s)
    assert np.allclose(x_b, x_o) and np.allclose(y_b, y_o)


@pytest.fixture(scope="module")
def track():
    return critical_point_track(np.linspace(0.1, 2.2, 43), grid_points=64)


def test_operator_matches_ringpde_jacobian(track):
    # at the ansatz state, Eq. eq:linear is the RingPDE Jacobian (without the tiny
    # repulsion): same leading eigenvalue on two different discretisations
    bu = 2.0
    crit = track.at(bu)
    fam = BundlingFamily(Scene.two_filaments(1.0, repulsion=None), grid_points=128)
    sc = cell_centres(128)
    x, y, _, _ = ansatz_base_state(bu, sc, crit)
    sig_ring = leading_eigenvalues(fam.jacobian(np.r_[x, y], bu), 1)[0].real
    s, d4 = fourth_order_d4(128)
    mat = linear_operator(bu, *ansatz_base_state(bu, s, crit), d4)
    sig = leading_eigenvalues(sparse.csc_matrix(mat), 1)[0].real
    assert sig < -1
    # the rescaled ansatz does not meet the free-end conditions exactly, so the
    # discrete fourth derivative of the sampled state differs near the tip from the
    # analytic one Eq. eq:linear uses: a few per cent
    assert sig == pytest.approx(sig_ring, rel=0.06)


def test_ansatz_eigenvalue_rises_towards_instability(track):
    # fold of the numerical branch: the tracked eigenvalue approaches zero
    assert track.bu[-1] < 2.12 and -1.0 < track.eigenvalue[-1] < 0
    bu = np.array([1.0, 1.5, 2.0, 2.3, 2.5])
    sig = ansatz_leading_eigenvalues(bu, track, intervals=64)
    assert np.all(np.diff(sig.real) > 0)
    assert sig.real[0] < -5  # close to the numerical steady state at Bu = 1
    assert zero_crossing(np.array([0.0, 1.0]), np.array([-1.0, 1.0])) == 0.5
