r"""The step loops of the compiled engine, compiled before the first run.

The default solve of a local scene on the numpy backend runs the whole step loop in
numba (:mod:`~bundling_pde.numerics.compiled_rosenbrock`, ``engine="auto"`` of
:class:`~bundling_pde.numerics.rosenbrock.RosenbrockSolver`). The loop is compiled
once per combination of the model's kernels (ring or pair, and the pair terms that
are on) and then loaded from the disk cache
(:mod:`~bundling_pde.numerics.jit_cache`); the first run of a combination pays the
compilation, tens of seconds of CPU. :func:`warm_up` takes a few steps of each scene
of :data:`WARM_SCENES`, so that their loops (and the rate and Jacobian kernels they
call) are in the cache before the first run that matters: ``python -m
bundling_pde.solve.warmup`` is the Makefile's kernel step, before ``make test`` and
``make demo``.

.. autosummary::
   :nosignatures:

   WARM_SCENES
   warm_up
"""

from __future__ import annotations

import time

from ..model.scene import Scene
from ..numerics.jit_cache import compile_count
from ..numerics.validate import integer
from .scene import solve_scene


def _warm_scenes() -> dict[str, Scene]:
    """Every combination of kernels of the local model, by name."""
    scenes = {}
    for form, bu in (("reduced pair", 30.0), ("full pair", [30.0, 20.0])):
        for repulsion in (True, False):
            for coupling in (True, False):
                name = form + ("" if repulsion else ", no repulsion")
                name += "" if coupling else ", no stokeslet coupling"
                scenes[name] = Scene.two_filaments(
                    bu,
                    **({} if repulsion else {"repulsion": None}),
                    bending_coupling=coupling,
                )
    return scenes


WARM_SCENES = _warm_scenes()
"""dict: the scenes whose compiled loops :func:`warm_up` compiles: the ring kernel
(a symmetric pair or ring, reduced to one filament) and the pair kernel (the full
form of any other scene), each with and without the repulsion and the stokeslet
coupling: every combination of pair terms of the local model (the twist-bend term
and the number of filaments change the kernels' arguments, not their code)"""


def warm_up(*, grid_points: int = 16, steps: int = 3) -> dict[str, dict]:
    """Solve `steps` step attempts of each scene of :data:`WARM_SCENES` with the
    default solve, compiling what the disk cache does not hold yet.

    Args:
        grid_points (int): points along the arclength (the compiled code does not
            depend on it)
        steps (int): step attempts of each scene (at least 1)

    Returns:
        dict: per scene, the engine that ran (``"compiled"``), the kernels compiled
        (0: all were in the cache) and the wall-clock seconds
    """
    steps = integer("steps", steps, minimum=1)
    done = {}
    for name, scene in WARM_SCENES.items():
        start, compiled = time.perf_counter(), compile_count()
        run = solve_scene(scene, 1.0, grid_points=grid_points, max_steps=steps)
        done[name] = {
            "engine": run.info["solver"]["engine"],
            "compiled": compile_count() - compiled,
            "seconds": time.perf_counter() - start,
        }
    return done


if __name__ == "__main__":  # pragma: no cover - the Makefile's kernel step
    for scene_name, report in warm_up().items():
        print(
            f"{scene_name}: engine {report['engine']}, {report['compiled']} kernels "
            f"compiled, {report['seconds']:.1f} s"
        )
