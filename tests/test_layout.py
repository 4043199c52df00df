"""The package's layers: each imports only from itself and the layers below it, and
only the command line sees argparse (README, "Architecture")."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "bundling_pde"
BELOW = {
    "numerics": set(),
    "model": {"numerics"},
    "analysis": {"numerics", "model"},
    "io": {"numerics", "model", "analysis"},
    "solve": {"numerics", "model", "analysis", "io"},
    "study": {"numerics", "model", "analysis", "io", "solve"},
}


def imports(path: Path) -> list[tuple[int, str]]:
    """(level, module) of every ``from ... import`` and ``import`` in a file."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            found.append((node.level, node.module or ""))
        elif isinstance(node, ast.Import):
            found += [(0, alias.name) for alias in node.names]
    return found


@pytest.mark.parametrize("layer", sorted(BELOW))
def test_layer_imports_only_layers_below(layer):
    for path in sorted((PACKAGE / layer).glob("*.py")):
        for level, module in imports(path):
            if level == 2:  # from ..other_layer.module import ...
                other = module.split(".")[0]
                assert other in BELOW[layer], f"{path.name} imports {module}"
            elif level == 0 and module.startswith("bundling_pde."):
                other = module.split(".")[1]
                assert other == layer or other in BELOW[layer], f"{path.name}: {module}"


def test_only_the_command_line_sees_argparse():
    users = {
        path.relative_to(PACKAGE).as_posix()
        for path in PACKAGE.rglob("*.py")
        if any(module == "argparse" for _, module in imports(path))
    }
    assert users == {"cli.py"}
