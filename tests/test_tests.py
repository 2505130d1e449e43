"""The test modules share what they share through ``helpers.py`` and ``conftest.py``: no test module
imports another (issue 19, item 8)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def imported_tests(path: Path) -> list[str]:
    """The test modules ``path`` imports, in its code and in code it holds in strings (to run elsewhere)."""
    tree = ast.parse(path.read_text(), str(path))
    found = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    found += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module and not n.level]
    found += re.findall(r"^\s*(?:from|import)\s+(test_[\w.]+)", path.read_text(), flags=re.M)
    return sorted({m for m in found if m.split(".")[0].startswith("test_")})


def test_no_test_module_imports_another() -> None:
    files = sorted(p for p in TESTS.rglob("*.py") if "golden" not in p.relative_to(TESTS).parts)
    assert len(files) > 50
    imports = {str(p.relative_to(TESTS)): imported_tests(p) for p in files}
    assert {name: found for name, found in imports.items() if found} == {}


def test_the_check_sees_an_import_and_one_in_a_string(tmp_path: Path) -> None:
    (tmp_path / "a.py").write_text('import test_x\nfrom test_y.z import w\nfrom helpers import ROOT\n'
                                   'CODE = """\nfrom test_v import u\n"""\n')
    assert imported_tests(tmp_path / "a.py") == ["test_v", "test_x", "test_y.z"]
