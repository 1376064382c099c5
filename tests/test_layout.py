"""The package's layout: the data flows one way, modules keep their privates, and stay short.

The import graph is read from the sources with ``ast``, imports inside functions
included. It must have no cycle, and no module may use another module's private
name (``_name``): neither import it nor read it as an attribute of an imported
module or of an object built elsewhere (``other._name``). Attributes a class
defines in its own module may be read by that module only.

A module holds one idea: at most ``MODULE_LINES`` lines. A function does one
thing: at most ``FUNCTION_LINES`` lines of code, its docstring left out (nested
functions count in their enclosing function, and on their own).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "parallel_adaptive"

#: The layers in the order the data flows; a module may import only from its own
#: layer or the layers before it.
LAYERS = ["foundation", "description", "model", "native", "kinematics", "dynamics", "identification", "controllers",
          "simulation", "analysis", "experiments", "viewer", "cli"]
FOUNDATION = {"exceptions", "validation", "files", "native_output", "linalg", "references"}
#: The longest a module may be [lines].
MODULE_LINES = 420
#: The longest a function's code may be [lines, from its first statement after the docstring to its end].
FUNCTION_LINES = 60


def _modules() -> dict[str, Path]:
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute (in-package) module an ``ImportFrom`` names."""
    base = module.split(".") if module else []
    if not _is_package(module):
        base = base[:-1]
    if node.level:
        base = base[: len(base) - (node.level - 1)]
        return ".".join([*base, *([node.module] if node.module else [])])
    name = node.module or ""
    return name[len("parallel_adaptive") + 1:] if name.startswith("parallel_adaptive.") else (
        "" if name == "parallel_adaptive" else None)


def _imports(module: str) -> list[tuple[str, list[str], int]]:
    """``(imported module, names, line)`` of every in-package import of a module."""
    tree = ast.parse(MODULES[module].read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _resolve(module, node)
            if target is None:
                continue
            names = [alias.name for alias in node.names]
            found.append((target, names, node.lineno))
            for name in names:  # from . import submodule
                sub = f"{target}.{name}" if target else name
                if sub in MODULES:
                    found.append((sub, [], node.lineno))
    return found


def _edges() -> dict[str, set[str]]:
    edges = {}
    for module in MODULES:
        targets = set()
        for target, _, _ in _imports(module):
            if target in MODULES and target != module and not (target == "" or MODULES[target].name == "__init__.py"
                                                                and module.startswith(target + ".")):
                targets.add(target)
        edges[module] = targets
    return edges


def _layer(module: str) -> str:
    top = module.split(".")[0]
    if module == "" or top in FOUNDATION:
        return "foundation"
    if top in ("cli", "__main__"):
        return "cli"
    return top


def test_every_module_is_in_a_layer():
    assert {_layer(m) for m in MODULES} <= set(LAYERS), {m: _layer(m) for m in MODULES if _layer(m) not in LAYERS}


def test_the_import_graph_has_no_cycle():
    edges = _edges()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for target in sorted(edges[node]):
            if state.get(target) == 1:
                cycle = stack[stack.index(target):] + [target]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target)
        stack.pop()
        state[node] = 2

    for module in sorted(edges):
        if module not in state:
            visit(module)


def test_imports_follow_the_data_flow():
    """No arrow back up: a layer imports from itself and the layers before it only
    (the package's ``__init__`` re-exports, and the CLI uses everything)."""
    order = {layer: i for i, layer in enumerate(LAYERS)}
    backwards = []
    for module, targets in _edges().items():
        if module == "":
            continue
        for target in targets:
            if order[_layer(target)] > order[_layer(module)]:
                backwards.append(f"{module} ({_layer(module)}) imports {target} ({_layer(target)})")
    assert not backwards, "\n".join(sorted(backwards))


def _defined_names(tree: ast.AST) -> set[str]:
    """Names a module defines: functions, classes, assigned names and attributes."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                for sub in ast.walk(target):
                    if isinstance(sub, ast.Attribute):
                        names.add(sub.attr)
                    elif isinstance(sub, ast.Name):
                        names.add(sub.id)
        elif isinstance(node, ast.arg):
            names.add(node.arg)
    return names


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _external_names(tree: ast.AST) -> set[str]:
    """Names bound to modules or objects from outside the package (``import os``)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {(alias.asname or alias.name).split(".")[0] for alias in node.names
                      if not alias.name.startswith("parallel_adaptive")}
        elif isinstance(node, ast.ImportFrom) and not node.level and not (node.module or "").startswith(
                "parallel_adaptive"):
            names |= {alias.asname or alias.name for alias in node.names}
    return names


def test_no_private_name_is_used_outside_its_module():
    used = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text())
        own = _defined_names(tree)
        external = _external_names(tree)
        for target, names, line in _imports(module):
            used += [f"{module}:{line} imports {name} from {target or 'parallel_adaptive'}" for name in names
                     if _private(name)]
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in own and not (
                    isinstance(node.value, ast.Name) and node.value.id in external):
                used.append(f"{module}:{node.lineno} reads {ast.unparse(node)}")
    assert not used, "\n".join(used)


def test_no_module_is_over_the_line_limit():
    long = {f"{module or '__init__'} ({MODULES[module].relative_to(PACKAGE)})": count for module in sorted(MODULES)
            if (count := len(MODULES[module].read_text().splitlines())) > MODULE_LINES}
    assert not long, f"modules over {MODULE_LINES} lines (split each along a concept): {long}"


def _code_lines(function: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function's code: from its first statement after the docstring to its last line."""
    body = function.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(
            body[0].value.value, str):
        body = body[1:]
    return function.end_lineno - body[0].lineno + 1 if body else 0


def test_code_lines_counts_code_only():
    source = 'def f():\n    """Doc.\n\n    More.\n    """\n    a = 1\n\n    return a\n\n\ndef g():\n    """Doc."""\n'
    assert [_code_lines(node) for node in ast.parse(source).body] == [3, 0]


def test_no_function_is_over_the_line_limit():
    long = []
    for path in sorted(MODULES.values()):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and _code_lines(node) > FUNCTION_LINES:
                long.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}: {_code_lines(node)} lines")
    assert not long, f"functions over {FUNCTION_LINES} lines of code (split into named helpers):\n" + "\n".join(long)
