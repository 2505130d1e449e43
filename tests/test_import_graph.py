"""The import graph of ``certify/``, read with ``ast``: no cycle, and no import from a layer to a higher one.

Every ``import`` and ``from … import`` of a ``certify`` module counts, wherever it is: at module level, inside
a function (a lazy import is still a dependency) and under ``if TYPE_CHECKING:`` (a type is a dependency
too). ``from certify.x import name`` is an edge to the module ``certify.x.name`` when there is one, else to
``certify.x``; importing ``certify.x.y`` is not counted as importing the package ``certify.x``, whose
``__init__`` Python runs first (else every package that re-exports its submodules would be a cycle).
Imports by name at run time (``importlib.import_module``) are not seen.

`LAYERS` is the order of the code today, bottom first. A module belongs to the unit named by its first two
dotted parts (``certify.simulate.numeric`` to ``certify.simulate``). A unit may import its own modules and
any unit of a lower layer; the units of one layer are independent (none imports another). Inside the
kernel, what may import what is tests/test_kernel_isolation.py's business.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "certify"

#: Bottom first. Each row: units that import only from the rows below (and from themselves).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("certify.kernel",),                     # trusted: the standard library and python-flint only
    ("certify.errors", "certify.atomic", "certify.version", "certify.results", "certify.document"),
    ("certify.dsl",),                        # parses with the kernel's expression grammar
    ("certify.solvers", "certify.certified_sets"),
    ("certify.simulate",),                   # float evidence; a generator may search with it (fcl hints)
    ("certify.generators",),
    ("certify.report",),
    ("certify.pipeline", "certify.interop"),  # interop: python-control in and out, over dsl and generators
    ("certify.reproduce", "certify.cache"),  # cache: the check cache, standard library only
    ("certify.system_memo",),                # canonical systems by content, over dsl and the cache's key
    ("certify.cli",),
    ("certify.__main__",),                   # python -m certify
    ("certify",),                            # the package root: load, check, write
)
LAYER = {unit: rank for rank, units in enumerate(LAYERS) for unit in units}


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name (a package by the name of its ``__init__``)."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> list[tuple[str, int]]:
    """The ``certify`` modules that module ``name`` imports, with the line of each import."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    edges = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            edges += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            edges += [(f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base, node.lineno)
                      for alias in node.names]
    return sorted(((target, line) for target, line in edges if target.partition(".")[0] == "certify"),
                  key=lambda edge: edge[1])


Graph = dict[str, list[tuple[str, int]]]


def _graph() -> Graph:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _unit(module: str) -> str:
    return ".".join(module.split(".")[:2])


def _layer_errors(graph: Graph) -> list[str]:
    """One line per import that goes to a higher layer or across one (``module:line: …``)."""
    wrong = []
    for module, edges in graph.items():
        for target, line in edges:
            source_unit, target_unit = _unit(module), _unit(target)
            if source_unit == target_unit:
                continue
            if LAYER[target_unit] > LAYER[source_unit]:
                wrong.append(f"{module}:{line}: imports {target}, a higher layer ({target_unit} is above "
                             f"{source_unit} in LAYERS)")
            elif LAYER[target_unit] == LAYER[source_unit]:
                wrong.append(f"{module}:{line}: imports {target}, in the same layer ({source_unit} and "
                             f"{target_unit} are to be independent)")
    return list(dict.fromkeys(wrong))  # one line for ``from x import a, b``


def _cycles(graph: Graph) -> list[str]:
    """One line per cycle a depth-first walk meets: each import of it, with its line."""
    lines = {(module, target): line for module, edges in graph.items() for target, line in edges}
    state: dict[str, str] = {}
    cycles = []

    def visit(module: str, stack: list[str]) -> None:
        state[module] = "open"
        for target in sorted({t for t, _ in graph.get(module, []) if t != module}):
            if state.get(target) == "open":
                loop = [*stack[stack.index(target):], module, target]
                cycles.append("; ".join(f"{a}:{lines[a, b]} imports {b}"
                                        for a, b in zip(loop, loop[1:], strict=False)))
            elif target not in state:
                visit(target, [*stack, module])
        state[module] = "done"

    for module in graph:
        if module not in state:
            visit(module, [])
    return cycles


def test_every_unit_has_a_layer():
    unplaced = sorted({_unit(m) for m in _modules()} - set(LAYER))
    assert not unplaced, f"put these in LAYERS (tests/test_import_graph.py): {', '.join(unplaced)}"


def test_no_import_goes_up_or_across_a_layer():
    wrong = _layer_errors(_graph())
    assert not wrong, "\n".join(wrong)


def test_no_import_cycle():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_checks_name_an_upward_import_a_sideways_one_and_a_cycle():
    graph: Graph = {
        "certify.simulate.tracking": [("certify.generators", 12), ("certify.solvers.sos", 13)],
        "certify.solvers.sos": [("certify.certified_sets", 4)],
        "certify.simulate": [("certify.simulate.sliding", 3)],
        "certify.simulate.sliding": [("certify.simulate", 9)],
    }
    assert _layer_errors(graph) == [
        "certify.simulate.tracking:12: imports certify.generators, a higher layer (certify.generators is "
        "above certify.simulate in LAYERS)",
        "certify.solvers.sos:4: imports certify.certified_sets, in the same layer (certify.solvers and "
        "certify.certified_sets are to be independent)"]
    assert _cycles(graph) == ["certify.simulate:3 imports certify.simulate.sliding; "
                              "certify.simulate.sliding:9 imports certify.simulate"]


def test_the_graph_sees_lazy_type_checking_and_relative_imports(tmp_path):
    """The reader itself, on a made-up package: each kind of import is an edge, to the right module."""
    root = tmp_path / "certify"
    (root / "sub").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "low.py").write_text("")
    (root / "sub" / "__init__.py").write_text("VALUE = 1\n")
    (root / "sub" / "leaf.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from certify import low\n"
        "def f():\n    from . import VALUE\n    import certify.low\n    from .. import low as again\n")
    modules = {"certify": root / "__init__.py", "certify.low": root / "low.py",
               "certify.sub": root / "sub" / "__init__.py", "certify.sub.leaf": root / "sub" / "leaf.py"}
    assert _imports("certify.sub.leaf", modules["certify.sub.leaf"], modules) == [
        ("certify.low", 3), ("certify.sub", 5), ("certify.low", 6), ("certify.low", 7)]
