r"""Time-dependent rotation: each filament's Bundling number as a function of time.

Bacteria tumble by reversing one or more motors for a short time and then return to
the run. With :class:`RotationProtocol` every filament's :math:`\mathrm{Bu}_j(t)` is
a piecewise-constant function of time; ``BundlingPDE(scene, protocol=protocol)``
solves the full equation of :mod:`bundling_pde.model.full` with those values (the
numpy rate, the Jacobian and the compiled rate all evaluate the protocol at time t),
so repeated bundling and unbundling cycles run in one py-pde solve.

Example (two filaments, one reverses for 0.2 of every 1.5 time units)::

    protocol = RotationProtocol.run_and_tumble(
        [50, 50], reversed_filaments=[0], run_time=1.3, tumble_time=0.2, cycles=3
    )
    eq = BundlingPDE(Scene.two_filaments(50), protocol=protocol)

.. autosummary::
   :nosignatures:

   RotationProtocol
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..numerics.validate import positive


class RotationProtocol:
    r"""Piecewise-constant Bundling numbers: value ``values[k]`` from ``times[k]`` on.

    Args:
        times (sequence of float): increasing switching times, the first one 0
        values (array of shape (len(times), N)): Bu of every filament on each piece
    """

    def __init__(self, times: Sequence[float], values):
        times = np.asarray(times, dtype=float)
        values = np.atleast_2d(np.asarray(values, dtype=float))
        if times.ndim != 1 or len(times) < 1 or times[0] != 0:
            raise ValueError(
                "times must be a sequence of switching times starting at 0"
            )
        if np.any(np.diff(times) <= 0):
            raise ValueError("times must increase strictly")
        if values.shape[0] != len(times):
            raise ValueError(
                f"values must have one row per switching time ({len(times)}), got "
                f"{values.shape[0]}"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError("values (Bundling numbers) must be finite")
        self.times = times
        self.values = values

    @property
    def num_filaments(self) -> int:
        """int: number of filaments the protocol drives"""
        return self.values.shape[1]

    def __call__(self, t: float) -> np.ndarray:
        """Bundling numbers of all filaments at time `t`."""
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        return self.values[max(k, 0)]

    @classmethod
    def run_and_tumble(
        cls,
        bundling_number: Sequence[float],
        *,
        reversed_filaments: Sequence[int],
        run_time: float,
        tumble_time: float,
        cycles: int,
    ) -> RotationProtocol:
        """Runs of `run_time` separated by tumbles of `tumble_time`.

        During a tumble the filaments listed in `reversed_filaments` (0-based) turn
        the other way (their Bu changes sign); the run follows again.

        Args:
            bundling_number: Bu of every filament during a run
            reversed_filaments: filaments whose motor reverses in a tumble
            run_time (float): duration of each run
            tumble_time (float): duration of each tumble
            cycles (int): number of run + tumble cycles (a final run follows)
        """
        run = np.asarray(bundling_number, dtype=float)
        run_time = positive("run_time", run_time)
        tumble_time = positive("tumble_time", tumble_time)
        if int(cycles) != cycles or cycles < 1:
            raise ValueError(f"cycles must be a positive integer, got {cycles}")
        tumble = run.copy()
        for k in reversed_filaments:
            if not 0 <= k < len(run):
                raise ValueError(f"reversed_filaments: no filament {k} (0-based)")
            tumble[k] = -run[k]
        times, values = [0.0], [run]
        for c in range(int(cycles)):
            start = c * (run_time + tumble_time) + run_time
            times += [start, start + tumble_time]
            values += [tumble, run]
        return cls(times, np.array(values))
