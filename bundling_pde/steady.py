r"""Steady states by Newton's method on the PDE's sparse Jacobian.

A steady state solves :math:`f(\mathbf{r}) = 0` for the right-hand side :math:`f` of
the PDE. Newton's method,

.. math::
    J(\mathbf{r}_k)\, \delta = -f(\mathbf{r}_k), \qquad
    \mathbf{r}_{k+1} = \mathbf{r}_k + \lambda_k \delta,

uses the analytic sparse Jacobian; the step length :math:`\lambda_k` is halved until
the residual decreases (a simple backtracking line search).

.. autosummary::
   :nosignatures:

   newton_steady_state
   SteadyStateNotFound
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import spsolve


class SteadyStateNotFound(RuntimeError):
    """Newton's method did not converge."""


def newton_steady_state(
    eq,
    state,
    *,
    tol: float = 1e-8,
    xtol: float = 1e-11,
    max_iter: int = 50,
    max_halvings: int = 30,
):
    r"""Solve ``eq``'s steady equation starting from `state` (not modified).

    Args:
        eq: a PDE with ``evolution_rate`` and ``jacobian`` (BundlingPDE, RingPDE)
        state: the starting state
        tol (float): largest residual max |f| accepted; raised to four times the
            round-off floor :math:`16\epsilon_{\rm mach} n^4 |r|` of the grid
        xtol (float): converged once the Newton update is below `xtol` times the
            size of the state
        max_iter (int): Newton iterations before giving up
        max_halvings (int): backtracking halvings per iteration

    Returns:
        (state, info): the steady state and a dict with ``iterations``, ``residual``

    Raises:
        SteadyStateNotFound: if it does not converge; the message says how far it got
    """
    shape = state.data.shape
    y = np.array(state.data, dtype=float).reshape(-1)
    n = shape[-1]
    floor = 16 * np.finfo(float).eps * n**4 * max(1.0, np.abs(y).max())
    target = max(tol, 4 * floor)

    def residual(v):
        return eq.rate_array(v.reshape(shape), 0.0).reshape(-1)

    f = residual(y)
    res = float(np.abs(f).max())
    for it in range(1, max_iter + 1):
        delta = spsolve(eq.jacobian(y.reshape(shape)).tocsc(), -f)
        if not np.all(np.isfinite(delta)):
            raise SteadyStateNotFound(f"singular Jacobian at iteration {it}")
        if np.abs(delta).max() < xtol * max(1.0, np.abs(y).max()):
            break  # converged: the Newton update is at round-off
        lam = 1.0
        for _ in range(max_halvings):
            y_try = y + lam * delta
            f_try = residual(y_try)
            res_try = float(np.abs(f_try).max())
            if np.isfinite(res_try) and res_try < res:
                break
            lam /= 2
        else:
            if res < target:
                break  # at the round-off floor of the residual
            raise SteadyStateNotFound(
                f"no decrease of the residual ({res:.3g}) at iteration {it}"
            )
        y, f, res = y_try, f_try, res_try
    else:
        raise SteadyStateNotFound(
            f"residual {res:.3g} after {max_iter} iterations (target {target:.3g})"
        )
    if res > target:
        raise SteadyStateNotFound(
            f"converged to a residual {res:.3g} above {target:.3g}"
        )
    out = state.copy()
    out.data[:] = y.reshape(shape)
    return out, {"iterations": it, "residual": res}
