"""Old module names that moved, kept importable with a DeprecationWarning.

``import bundling_pde.model.ring`` (say) returns the module object of its new home, so
``from bundling_pde.model.ring import RingPDE`` and monkeypatching through the old name
keep working. The table :data:`MOVED` is the only list of moves.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

MOVED = {
    "bundling_pde.assembly": "bundling_pde.numerics.assembly",
    "bundling_pde.base": "bundling_pde.model.base",
    "bundling_pde.continuation": "bundling_pde.analysis.continuation",
    "bundling_pde.diagnostics": "bundling_pde.analysis.diagnostics",
    "bundling_pde.dimensional": "bundling_pde.analysis.dimensional",
    "bundling_pde.factory": "bundling_pde.model.factory",
    "bundling_pde.guards": "bundling_pde.model.guards",
    "bundling_pde.interactions": "bundling_pde.model.interactions",
    "bundling_pde.linsolve": "bundling_pde.numerics.linsolve",
    "bundling_pde.operators": "bundling_pde.model.operators",
    "bundling_pde.playback": "bundling_pde.io.playback",
    "bundling_pde.plotting": "bundling_pde.io.plotting",
    "bundling_pde.protocols": "bundling_pde.model.protocols",
    "bundling_pde.ring": "bundling_pde.model.ring",
    "bundling_pde.run": "bundling_pde.solve.scene",
    "bundling_pde.scene": "bundling_pde.model.scene",
    "bundling_pde.solver": "bundling_pde.numerics.rosenbrock",
    "bundling_pde.stability": "bundling_pde.analysis.stability",
    "bundling_pde.steady": "bundling_pde.numerics.newton",
    "bundling_pde.storage": "bundling_pde.io.storage",
    "bundling_pde.sweeps": "bundling_pde.study.sweeps",
    "bundling_pde.trackers": "bundling_pde.io.trackers",
    "bundling_pde.reduced": "bundling_pde.model.ring",
}
"""dict: old module name -> new module name"""


class _MovedModuleLoader(importlib.abc.Loader):
    def __init__(self, new_name: str):
        self.new_name = new_name

    def create_module(self, spec):
        warnings.warn(
            f"{spec.name} moved to {self.new_name}; import it from there",
            DeprecationWarning,
            stacklevel=3,
        )
        module = importlib.import_module(self.new_name)
        sys.modules[spec.name] = module
        return module

    def exec_module(self, module):
        pass  # the new module is already executed


class _MovedModuleFinder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        new_name = MOVED.get(fullname)
        if new_name is None:
            return None
        return importlib.util.spec_from_loader(fullname, _MovedModuleLoader(new_name))


def install() -> None:
    """Put the finder of moved modules on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedModuleFinder())
