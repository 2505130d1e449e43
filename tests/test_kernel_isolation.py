"""The kernel loads only the standard library and python-flint."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

CODE = """
import sys
sys.path.insert(0, {tests!r})
import certify.kernel
from helpers import double_integrator, ex211, inertia, interval, irrational, kalman_pendulum, lmi, roa, sos
for build in (double_integrator, ex211, irrational, kalman_pendulum, inertia, interval, lmi, roa, sos):
    assert certify.kernel.verify_document(build()).verdict == "verified"
heavy = {{"numpy", "scipy", "sympy", "cvxpy", "lark"}}
print(sorted(m for m in sys.modules if m.split(".")[0] in heavy))
"""


def test_kernel_imports_no_heavy_module() -> None:
    tests = str(Path(__file__).parent)
    out = subprocess.run([sys.executable, "-c", CODE.format(tests=tests)], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).parent.parent)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_kernel_sources_import_only_stdlib_and_flint() -> None:
    kernel = Path(__file__).parent.parent / "certify" / "kernel"
    allowed = set(sys.stdlib_module_names) | {"flint", "certify"}
    for source in kernel.glob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
            for name in names:
                top = name.split(".")[0]
                assert top in allowed, f"{source.name}:{node.lineno}: import {name}"
                if top == "certify":
                    assert name.startswith("certify.kernel"), f"{source.name}:{node.lineno}: import {name}"


KIND_MODULES = {"kalman", "lyapunov", "delay", "singular", "composite", "sliding", "host", "lie",
                "involutive", "linearization", "model_following", "clearance_tube", "nonnegative"}
REGISTRY = {"__init__", "verify"}  # the modules that dispatch to the kinds


def _kernel_modules(node: ast.AST) -> list[str]:
    """The kernel modules an import statement names (``certify.kernel.lie``, ``from certify.kernel import
    lie``)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    elif isinstance(node, ast.ImportFrom) and node.module == "certify.kernel" and not node.level:
        names = [f"certify.kernel.{a.name}" for a in node.names]
    elif isinstance(node, ast.ImportFrom) and not node.level:
        names = [node.module or ""]
    else:
        names = []
    return [n.split(".")[2] for n in names if n.startswith("certify.kernel.")]


def test_no_kind_imports_another_kind() -> None:
    """A kind is built on the kernel's primitives (closedloop, controlaffine, …), never on another kind;
    only the registry imports the kinds."""
    kernel = Path(__file__).parent.parent / "certify" / "kernel"
    found = [f"{source.stem} imports {module} (line {node.lineno})"
             for source in kernel.glob("*.py") if source.stem not in REGISTRY
             for node in ast.walk(ast.parse(source.read_text()))
             for module in _kernel_modules(node) if module in KIND_MODULES and module != source.stem]
    assert found == []
    assert KIND_MODULES <= {p.stem for p in kernel.glob("*.py")}



def test_every_registered_kind_has_theorems_and_a_kind_module() -> None:
    """The kernel's table of kinds and its table of theorems name the same kinds, each checked by a kind
    module."""
    from certify.kernel.statements import THEOREMS
    from certify.kernel.verify import KINDS
    assert set(KINDS) == set(THEOREMS)
    assert {kind.read.__module__.rsplit(".", 1)[1] for kind in KINDS.values()} == KIND_MODULES
