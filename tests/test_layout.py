"""The layout of the wristdyn package (issue 12): no module over 1,000 lines, no import cycle, ≤ 10 parameters.

The checks read the source with :mod:`ast` (nothing is imported). Known offenders are listed
explicitly, so that the test fails for a new offender and for a listed one that is fixed (the
lists only shrink).

An import edge is every ``import`` / ``from … import`` that runs: at module level and inside
functions (a lazy import that closes a loop is still a loop), but not under ``if TYPE_CHECKING:``
(never executed) and not into the root package ``wristdyn`` itself (the public façade, which
imports everything; the scripts inside modules load it as a user would).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "wristdyn"
ROOT = "wristdyn"
MAX_LINES = 1000

KNOWN_OVERSIZE: set[str] = set()
KNOWN_CYCLES: set[frozenset[str]] = set()
MAX_PARAMETERS = 10
KNOWN_MANY_PARAMETERS: set[str] = set()  # issue 12 brought every function to <= 10 parameters


def _module_name(path: Path) -> str:
    """Dotted name of a source file under the package (``wristdyn/viz/__init__.py`` → ``wristdyn.viz``)."""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    """Whether an ``if`` condition is ``TYPE_CHECKING`` (or ``typing.TYPE_CHECKING``)."""
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _runtime_imports(node: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """The import statements below node, skipping the bodies of ``if TYPE_CHECKING:`` (their ``else`` runs)."""
    for child in ast.iter_child_nodes(node):
        runs = child.orelse if isinstance(child, ast.If) and _is_type_checking(child.test) else [child]
        for stmt in runs:
            if isinstance(stmt, ast.Import | ast.ImportFrom):
                yield stmt
            yield from _runtime_imports(stmt)


def _imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that one module imports at run time (see the module docstring)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in _runtime_imports(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name in modules)
            continue
        if node.level:
            base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
            source = ".".join(base + ([node.module] if node.module else []))
        else:
            source = node.module or ""
        for alias in node.names:
            if f"{source}.{alias.name}" in modules:  # `from . import fast`: the submodule
                found.add(f"{source}.{alias.name}")
            elif source in modules:
                found.add(source)
    found.discard(name)
    found.discard(ROOT)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module → the package's modules it imports at run time."""
    modules = _modules()
    return {name: _imports_of(name, path, modules) for name, path in modules.items()}


def import_cycles(graph: dict[str, set[str]]) -> set[frozenset[str]]:
    """The strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: set[frozenset[str]] = set()
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    cycles.add(frozenset(component))
    return cycles


def test_no_module_over_a_thousand_lines() -> None:
    """No module of wristdyn has more than 1,000 lines, but for the listed ones being split (which must still be)."""
    sizes = {
        p.relative_to(PACKAGE.parent).as_posix(): len(p.read_text(encoding="utf-8").splitlines())
        for p in _modules().values()
    }
    oversize = {path for path, n in sizes.items() if n > MAX_LINES}
    new = {path: sizes[path] for path in sorted(oversize - KNOWN_OVERSIZE)}
    fixed = sorted(KNOWN_OVERSIZE - oversize)
    assert not new, f"modules over {MAX_LINES} lines: {new}"
    assert not fixed, f"no longer over {MAX_LINES} lines, remove from KNOWN_OVERSIZE: {fixed}"


def test_no_import_cycle() -> None:
    """No import cycle among wristdyn's modules, but for the listed ones being split (which must still be cycles)."""
    graph = import_graph()
    cycles = import_cycles(graph)
    new = [sorted(c) for c in cycles - KNOWN_CYCLES]
    edges = {m: sorted(graph[m] & c) for c in cycles - KNOWN_CYCLES for m in sorted(c)}
    assert not new, f"import cycles: {new}; edges inside them: {edges}"
    fixed = [sorted(c) for c in KNOWN_CYCLES - cycles]
    assert not fixed, f"no longer a cycle, remove from KNOWN_CYCLES: {fixed}"


def parameter_counts(source: str) -> dict[str, int]:
    """Function name → its number of parameters (positional, keyword-only, ``*args``, ``**kwargs``; ``self`` counts).

    Nested functions and methods are listed under their own name (the last definition of a name wins).
    """
    counts: dict[str, int] = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            a = node.args
            counts[node.name] = (
                len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None) + (a.kwarg is not None)
            )
    return counts


def test_no_function_takes_more_than_ten_parameters() -> None:
    """No function of wristdyn takes more than 10 parameters, but for the listed ones being reduced (which still do)."""
    many: set[str] = set()
    for path in _modules().values():
        counts = parameter_counts(path.read_text(encoding="utf-8"))
        rel = path.relative_to(PACKAGE.parent).as_posix()
        many.update(f"{rel}:{name}" for name, n in counts.items() if n > MAX_PARAMETERS)
    new = sorted(many - KNOWN_MANY_PARAMETERS)
    fixed = sorted(KNOWN_MANY_PARAMETERS - many)
    assert not new, f"functions with more than {MAX_PARAMETERS} parameters: {new}"
    assert not fixed, f"no longer over {MAX_PARAMETERS} parameters, remove from KNOWN_MANY_PARAMETERS: {fixed}"


def test_parameter_count_counts_every_kind() -> None:
    """The counter counts positional-only, positional, *args, keyword-only and **kwargs, in nested defs too."""
    source = "def f(a, /, b, *c, d, e=1, **g):\n    def h(x, y):\n        pass\nclass K:\n    def m(self, z): pass\n"
    assert parameter_counts(source) == {"f": 6, "h": 2, "m": 2}


def test_cycle_finder_finds_a_planted_cycle() -> None:
    """The cycle finder reports a three-module loop and a two-module loop, and not the acyclic part beside them."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": {"e"}, "e": {"d"}, "f": {"a"}, "g": set()}
    assert import_cycles(graph) == {frozenset({"a", "b", "c"}), frozenset({"d", "e"})}


def test_import_graph_resolves_relative_and_lazy_imports() -> None:
    """The graph has edges known from the source: a package's relative import, a submodule import, a lazy one."""
    graph = import_graph()
    assert "wristdyn.viz.scene" in graph["wristdyn.viz.html"]  # from .scene import ...
    assert "wristdyn.model.wrist" in graph["wristdyn.viz.drawing"]  # from ..model import Wrist
    assert (
        "wristdyn.model.compiled_dynamics" in graph["wristdyn.sim.mechanics"]
    )  # from ..model import compiled_dynamics
    assert "wristdyn.sim.compiled" in graph["wristdyn.sim.simulation"]  # a lazy import inside a function
    assert "wristdyn.sim.simulation" not in graph["wristdyn.sim.health"]  # only under TYPE_CHECKING
