"""The package's layers: each imports only from itself and the layers below it, only the
command line sees argparse, every name is imported from the module that defines it, and
no modules import each other in a circle (docs/architecture.md)."""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest
from conftest import ROOT

PACKAGE = ROOT / "bundling_pde"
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
    for node in ast.walk(parsed(path)):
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


def module_name(path: Path) -> str:
    """Dotted name of a file under ROOT (``bundling_pde/io/run.py`` -> ``bundling_pde.io.run``)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_file(name: str) -> Path | None:
    """The file of a dotted module name of the package, or None."""
    base = ROOT.joinpath(*name.split("."))
    for candidate in (base / "__init__.py", base.with_suffix(".py")):
        if candidate.exists():
            return candidate
    return None


@functools.cache
def parsed(path: Path) -> ast.Module:
    """The syntax tree of a file (parsed once per session)."""
    return ast.parse(path.read_text())


@functools.cache
def defined_names(path: Path) -> set[str]:
    """Names a module binds itself at its top level (def, class, assignment), not by import."""
    names: set[str] = set()

    def visit(body):
        for node in body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                names.add(node.name)
            elif isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
                targets = (
                    node.targets if isinstance(node, ast.Assign) else [node.target]
                )
                names.update(
                    n.id
                    for t in targets
                    for n in ast.walk(t)
                    if isinstance(n, ast.Name)
                )
            elif isinstance(node, ast.If | ast.Try | ast.With):
                visit(node.body)
                visit(getattr(node, "orelse", []))
                visit(getattr(node, "finalbody", []))
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)

    visit(parsed(path).body)
    return names


def imported_from(path: Path, node: ast.ImportFrom) -> str:
    """Absolute dotted name of the module a ``from ... import`` in `path` reads."""
    if node.level == 0:
        return node.module or ""
    package = module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    package = package[: len(package) - node.level + 1]
    return ".".join(package + ([node.module] if node.module else []))


def package_imports(path: Path) -> list[tuple[int, str, str]]:
    """(line, module, name) of every name `path` imports from a package module.

    ``import bundling_pde.x`` gives name ``""``; names imported inside functions count.
    """
    found = []
    for node in ast.walk(parsed(path)):
        if isinstance(node, ast.ImportFrom):
            module = imported_from(path, node)
            if module.split(".")[0] == "bundling_pde":
                found += [(node.lineno, module, alias.name) for alias in node.names]
        elif isinstance(node, ast.Import):
            found += [
                (node.lineno, alias.name, "")
                for alias in node.names
                if alias.name.split(".")[0] == "bundling_pde"
            ]
    return found


SOURCES = sorted(
    path
    for folder in ("bundling_pde", "tests", "scripts", "benchmarks")
    for path in (ROOT / folder).rglob("*.py")
)


def test_every_name_is_imported_from_the_module_that_defines_it():
    """No re-exports: ``from m import x`` needs ``x`` defined in ``m`` (or a submodule ``m.x``)."""
    wrong = []
    for path in SOURCES:
        for line, module, name in package_imports(path):
            where = f"{path.relative_to(ROOT)}:{line}"
            file = module_file(module)
            if file is None:
                wrong.append(f"{where}: no module {module}")
            elif name == "*":
                wrong.append(f"{where}: star import from {module}")
            elif name and name not in defined_names(file):
                if module_file(f"{module}.{name}") is None:
                    wrong.append(f"{where}: {module} does not define {name}")
    assert wrong == []


def test_no_module_lists_names_it_does_not_define():
    """An ``__all__`` below the package's own lists only the module's own names."""
    wrong = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == PACKAGE / "__init__.py":
            continue
        for node in parsed(path).body:
            targets = node.targets if isinstance(node, ast.Assign) else []
            if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets):
                listed = {elt.value for elt in node.value.elts}
                foreign = listed - defined_names(path)
                if foreign:
                    wrong.append(f"{path.relative_to(ROOT)}: {sorted(foreign)}")
    assert wrong == []


def test_the_public_api_is_listed_once():
    """``bundling_pde.__all__`` names each imported public name, and each resolves."""
    import bundling_pde

    tree = ast.parse((PACKAGE / "__init__.py").read_text())
    public = {
        alias.asname or alias.name
        for node in tree.body
        if isinstance(node, ast.ImportFrom) and node.module != "__future__"
        for alias in node.names
        if not (alias.asname or alias.name).startswith("_")
    }
    assert sorted(bundling_pde.__all__) == sorted(public)
    assert len(set(bundling_pde.__all__)) == len(bundling_pde.__all__)
    for name in bundling_pde.__all__:
        assert getattr(bundling_pde, name).__module__.startswith("bundling_pde.")


def import_graph(*, inside_functions: bool) -> dict[str, set[str]]:
    """Module -> package modules it imports (at its top level, or anywhere)."""
    graph: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = parsed(path)
        nodes = ast.walk(tree) if inside_functions else iter(tree.body)
        targets = set()
        for node in nodes:
            if isinstance(node, ast.ImportFrom):
                module = imported_from(path, node)
                for alias in node.names:
                    sub = f"{module}.{alias.name}"
                    targets.add(sub if module_file(sub) else module)
            elif isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
        this = module_name(path)
        graph[this] = {t for t in targets if t.startswith("bundling_pde") and t != this}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_circle_finder_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [
        ["a", "b", "c"]
    ]
    assert circles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize(
    "inside_functions", [False, True], ids=["top-level", "inside-functions"]
)
def test_no_import_circle(inside_functions):
    """Within the package, no modules import each other in a circle, and (packages aside)
    a package's ``__init__`` is not needed by its own modules."""
    graph = import_graph(inside_functions=inside_functions)
    # the public API imports everything; nothing inside the package imports it
    graph.pop("bundling_pde")
    assert not any("bundling_pde" in targets for targets in graph.values())
    assert circles(graph) == []


def docstring_nodes(tree: ast.Module) -> set[int]:
    """ids of the string constants that are docstrings (module, class, function)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr):
                out.add(id(body[0].value))
    return out


def test_no_module_below_the_command_line_names_a_flag():
    """Messages of the library speak of parameters (``overwrite=True``), never of
    command-line flags (``--force``): only ``cli.py`` translates."""
    flag = re.compile(r"(?<![\w-])--[a-z][a-z-]+")
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "cli.py":
            continue
        tree = parsed(path)
        docs = docstring_nodes(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                if id(node) not in docs and flag.search(node.value):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert found == []


MAX_FUNCTION_LINES = 80


def long_functions(tree: ast.Module) -> list[tuple[str, int, int]]:
    """(name, line, length) of every function longer than :data:`MAX_FUNCTION_LINES`
    from its ``def`` to its last line: methods, decorated and nested functions
    included (a nested function's lines also count in the one around it)."""
    return [
        (node.name, node.lineno, node.end_lineno - node.lineno + 1)
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]


def test_function_length_check_sees_nested_and_decorated_functions():
    body = "        x = 1\n" * MAX_FUNCTION_LINES
    source = f"@cache\ndef outer():\n    @njit\n    def inner():\n{body}    return 1\n"
    assert [name for name, *_ in long_functions(ast.parse(source))] == [
        "outer",
        "inner",
    ]
    limit = "    def method(self):\n" + "        x = 1\n" * (MAX_FUNCTION_LINES - 1)
    assert long_functions(ast.parse(f"class A:\n{limit}")) == []  # at the limit
    longer = f"class A:\n{limit}        y = 2\n"
    assert long_functions(ast.parse(longer)) == [("method", 2, MAX_FUNCTION_LINES + 1)]


def test_no_function_is_longer_than_80_lines():
    found = [
        f"{path.relative_to(ROOT)}:{line} {name} ({length} lines)"
        for path in sorted(PACKAGE.rglob("*.py"))
        for name, line, length in long_functions(parsed(path))
    ]
    assert found == []
