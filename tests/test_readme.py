"""What the README and docs/ say is what certify does: numbers, printed output, examples, links.

The numbers of docs/systems.md (the README's Systems table, in full) are read from its text and
compared with proofs/*.cert.json, so regenerating the proofs (or editing the docs) cannot silently make
the two disagree. The README's Python examples and the module docstring of ``certify`` run as doctests,
its walkthrough's commands are run and their output compared line by line, and every relative link of
the README and docs/ must resolve (file, and heading anchor).
"""

from __future__ import annotations

import doctest
import json
import os
import re
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from helpers import ROOT

import certify

README = (ROOT / "README.md").read_text()
SYSTEMS_DOC = (ROOT / "docs" / "systems.md").read_text()
FIRST = ROOT / "docs" / "examples" / "first.sys"


def _system_rows() -> dict[str, str]:
    """docs/systems.md's Systems table: system file stem → the text of its certificates column."""
    rows = re.findall(r"^\| `systems/(\w+)\.sys` \|[^|]*\|(.*)\|\s*$", SYSTEMS_DOC, flags=re.MULTILINE)
    assert len(rows) >= 10, "the Systems table of docs/systems.md was not found"
    return dict(rows)


ROWS = _system_rows()


def _certificates(name: str) -> list[dict]:
    return json.loads((ROOT / "proofs" / f"{name}.cert.json").read_text())["certificates"]


def _claims(name: str, key: str) -> list:
    return [c["claims"][key] for c in _certificates(name) if key in c["claims"]]


def _rounds_to(shown: str, exact: str) -> bool:
    """Whether the decimal ``shown`` is ``exact`` (a rational "p/q") rounded to the digits shown."""
    digits = len(shown.partition(".")[2])
    return abs(Fraction(shown) - Fraction(exact)) <= Fraction(1, 2 * 10 ** digits)


def test_every_system_has_a_row_and_a_proof():
    assert set(ROWS) == {p.stem for p in (ROOT / "systems").glob("*.sys")}
    assert all((ROOT / "proofs" / f"{name}.cert.json").is_file() for name in ROWS)


@pytest.mark.parametrize("name", sorted(n for n, text in ROWS.items() if "rank" in text))
def test_ranks(name):
    stated = [int(r) for r in re.findall(r"rank (\d+)", ROWS[name])]
    assert stated == _claims(name, "rank")


@pytest.mark.parametrize("name", sorted(n for n, text in ROWS.items() if "uncontrollable mode" in text))
def test_uncontrollable_modes(name):
    stated = re.search(r"uncontrollable modes? ([^;(]+)", ROWS[name]).group(1)
    assert [m.strip() for m in stated.split(",")] == _claims(name, "uncontrollable_modes")[0]


@pytest.mark.parametrize("name", sorted(n for n, text in ROWS.items() if re.search(r"≤ [\d.]+\}", text)))
def test_levels(name):
    stated = re.findall(r"≤ (\d+(?:\.\d+)?)\}", ROWS[name])
    levels = _claims(name, "level")
    assert stated and len(stated) == len(levels)
    for shown, exact in zip(stated, levels, strict=True):
        assert _rounds_to(shown, exact), f"docs/systems.md says {shown}, proofs/{name}.cert.json has {exact}"


SLIDING = {"mu_max": r"μ_max = (\d+\.\d+)", "reaching_time": r"within (\d+\.\d+)",
           "delta": r"\\\|Δ\\\| ≤ (\d+\.\d+)", "v_max": r"\\\|v \+ Δ\\\| ≤ (\d+\.\d+)"}


@pytest.mark.parametrize("name", sorted(n for n in ROWS
                                        if "sliding_mode" in {c["kind"] for c in _certificates(n)}))
def test_sliding_mode_numbers(name):
    """μ_max, the reaching time, δ and the bound of |v + Δ| as docs/systems.md states them are the claims."""
    stated = {key: re.findall(pattern, ROWS[name]) for key, pattern in SLIDING.items()}
    assert stated["reaching_time"], f"the docs/systems.md row of {name} gives no reaching time"
    for key, shown in stated.items():
        for value in shown:
            assert any(_rounds_to(value, exact) for exact in _claims(name, key)), (name, key, value)


HOST = {"c": r"V̇1 ≤ −(\d+\.\d+)·V1", "d": r"Ẇ ≤ −(\d+\.\d+)·W", "A": r"A = (\d+\.\d+)"}


@pytest.mark.parametrize("name", sorted(n for n in ROWS if "host" in {c["kind"] for c in _certificates(n)}))
def test_host_numbers(name):
    """c, d and A of a HOST certificate as docs/systems.md states them are the claims."""
    for key, pattern in HOST.items():
        shown = re.findall(pattern, ROWS[name])
        assert shown, f"the docs/systems.md row of {name} gives no {key}"
        for value in shown:
            assert any(_rounds_to(value, exact) for exact in _claims(name, key)), (name, key, value)


def test_rounding_rule_catches_the_old_mistake():
    assert not _rounds_to("0.999849", "499923/500000")  # the README once had this (issue 7.7)
    assert _rounds_to("0.999846", "499923/500000") and _rounds_to("2.304", "230401/100000")


def test_quick_tour_json_matches_the_proof():
    command = re.search(r"certify check systems/(\w+)\.sys --json \| jq -c '\.systems\[0\]"
                        r"\.certificates\[(\d+)\]\.claims'\n(.*)\n", README)
    assert command, "the README's jq example was not found"
    name, index, shown = command.group(1), int(command.group(2)), command.group(3)
    assert json.loads(shown) == _certificates(name)[index]["claims"]


def test_quick_tour_table_is_what_certify_prints():
    golden = (Path(__file__).parent / "golden" / "check_uncontrollable.txt").read_text()
    tour = README.partition("## Quick tour")[2]
    assert "\n".join(line.rstrip() for line in golden.splitlines()) in tour


def test_readme_opens_with_the_two_commands():
    first_block = README.split("```")[1]
    commands = [line.split("#")[0].strip() for line in first_block.strip().splitlines()]
    assert commands == ["make demo", "make test"]


def test_ci_runs_both_tiers_and_make_test_the_fast_one():
    makefile = (ROOT / "Makefile").read_text()
    assert '$(PYTEST) -m "not slow"' in makefile and "$(PYTEST) -m slow\n" in makefile
    assert "test-all: test test-slow\n" in makefile and "`make test-all`" in README
    assert (ROOT / ".ci" / "run").read_text().rstrip().endswith("\nmake test-all")


# --- the README's short tables ---------------------------------------------------------------------

def _short_rows(folder: str) -> dict[str, tuple[str, list[str]]]:
    """The README's table of ``folder``: system name → (what it is, the kinds listed)."""
    rows = re.findall(rf"^\| `{folder}(\w+)\.sys` \| ([^|]*) \| ([^|]*) \|\s*$", README, flags=re.MULTILINE)
    return {name: (what, re.findall(r"`(\w+)`", kinds)) for name, what, kinds in rows}


def _requested(path: Path) -> list[str]:
    kinds: list[str] = []
    for request in certify.load(path).certificates:
        if request.kind not in kinds:
            kinds.append(request.kind)
    return kinds


@pytest.mark.parametrize("folder", ["systems/", "systems/expected_failures/"])
def test_readme_lists_every_system_in_one_short_line(folder):
    rows = _short_rows(folder)
    assert set(rows) == {p.stem for p in (ROOT / folder).glob("*.sys")}
    for name, (what, kinds) in rows.items():
        assert len(what.split()) <= 12, f"README: the row of {name} is not short"
        assert kinds == _requested(ROOT / folder / f"{name}.sys"), name


def test_expected_failures_are_explained_in_docs():
    explained = re.findall(r"^\| `systems/expected_failures/(\w+)\.sys` \|[^|]*\|([^|]+)\|", SYSTEMS_DOC,
                           flags=re.MULTILINE)
    assert {name for name, _ in explained} == set(_short_rows("systems/expected_failures/"))
    assert all(len(why.split()) > 5 for _, why in explained)


def _kinds_table(text: str, section: str) -> list[str]:
    body = text.partition(f"## {section}")[2].partition("\n## ")[0]
    return re.findall(r"^\| `(\w+)` \|", body, flags=re.MULTILINE)


def test_every_kind_is_in_the_readme_and_explained_in_docs():
    from certify.dsl.model import CERTIFICATE_KINDS

    assert sorted(_kinds_table(README, "Certificate kinds")) == sorted(CERTIFICATE_KINDS)
    assert sorted(_kinds_table(SYSTEMS_DOC, "Certificate kinds")) == sorted(CERTIFICATE_KINDS)


# --- the README's Python examples and the module docstring, as doctests --------------------------------

@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working folder that looks like the project root (systems/, with the walkthrough's first.sys
    as the README has the reader put it), so that the examples' relative paths resolve and what they
    write lands here, not in the repository."""
    (tmp_path / "systems").mkdir()
    for entry in (ROOT / "systems").iterdir():
        (tmp_path / "systems" / entry.name).symlink_to(entry)
    shutil.copy(FIRST, tmp_path / "systems" / "first.sys")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _doctest(text: str, name: str) -> tuple[int, int, str]:
    """Run the ``>>>`` examples of ``text`` (one namespace): (attempted, failed, the runner's report)."""
    test = doctest.DocTestParser().get_doctest(text, {}, name, name, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    runner.run(test, out=report.append)
    return runner.tries, runner.failures, "".join(report)


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


def test_readme_python_examples_are_doctests(project):
    blocks = _python_blocks(README)
    assert len(blocks) >= 3 and all(block.lstrip().startswith(">>>") for block in blocks)
    tries, failures, report = _doctest("\n".join(blocks), "README.md")
    assert failures == 0, report
    assert tries >= 15
    # what certify.write wrote is the committed proof, byte for byte (the proofs are deterministic)
    written = project / "proofs" / "double_integrator.cert.json"
    assert written.read_bytes() == (ROOT / "proofs" / "double_integrator.cert.json").read_bytes()


def test_module_docstring_is_a_doctest(project):
    tries, failures, report = _doctest(certify.__doc__ or "", "certify/__init__.py")
    assert failures == 0, report
    assert tries >= 5 and (project / "proofs" / "double_integrator.cert.json").is_file()


# --- the walkthrough ----------------------------------------------------------------------------------

WALKTHROUGH = README.partition("## Write your first system")[2].partition("\n## ")[0]


def test_walkthrough_shows_the_example_file():
    shown = re.findall(r"^```\n(.*?)^```", WALKTHROUGH, flags=re.MULTILINE | re.DOTALL)
    assert shown and shown[0] == FIRST.read_text()
    assert "(docs/examples/first.sys)" in WALKTHROUGH


def _segments() -> list[tuple[str, str]]:
    """The walkthrough as ("prose", text) and ("shell", block) in order (shell: a block with ``$``)."""
    parts = re.split(r"^```[a-z]*\n(.*?)^```", WALKTHROUGH, flags=re.MULTILINE | re.DOTALL)
    out = []
    for i, part in enumerate(parts):
        if i % 2 == 0:
            out.append(("prose", part))
        elif part.startswith("$ "):
            out.append(("shell", part))
    return out


def _commands(block: str) -> list[tuple[str, list[str]]]:
    """Each ``$ command`` of a block (its comment cut off) with the lines shown after it."""
    out: list[tuple[str, list[str]]] = []
    for line in block.splitlines():
        if line.startswith("$ "):
            out.append((re.sub(r"\s+# .*$", "", line[2:]).strip(), []))
        else:
            out[-1][1].append(line)
    return out


def test_walkthrough_commands_print_what_the_readme_shows(tmp_path):
    """The commands run as the reader runs them, in a folder of their own, and print exactly the lines
    shown; an edit the prose asks for (```parameter kp = -2```) is made before the next block."""
    first = tmp_path / "systems" / "first.sys"
    ran = 0
    for kind, text in _segments():
        if kind == "prose":
            for name, value in re.findall(r"`parameter (\w+) = ([^`]+)`", text):
                source, n = re.subn(rf"^parameter {name} = \S+", f"parameter {name} = {value}",
                                    first.read_text(), flags=re.MULTILINE)
                assert n == 1, name
                first.write_text(source)
            continue
        for command, shown in _commands(text):
            if command.startswith("source "):
                assert command == "source .venv/bin/activate"
                continue
            if command.startswith("mkdir "):   # what the test did: tmp_path is the reader's ~/first
                assert command == ("mkdir -p ~/first/systems && cp docs/examples/first.sys ~/first/systems/ "
                                   "&& cd ~/first")
                first.parent.mkdir(exist_ok=True)
                shutil.copy(FIRST, first)
                continue
            words = command.split()
            assert words[0] == "certify", command
            proc = subprocess.run([sys.executable, "-m", "certify.cli", *words[1:]], cwd=tmp_path,
                                  capture_output=True, text=True, timeout=600, env={**os.environ})
            assert proc.stdout.splitlines() + proc.stderr.splitlines() == shown, command
            verified = re.fullmatch(r"1 (system|certificate file): 1 verified", proc.stdout.splitlines()[-1])
            assert proc.returncode == (0 if verified else 1), (command, proc.returncode)
            ran += 1
    assert ran == 3


# --- links, and facts moved out of the README ---------------------------------------------------------

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _prose(text: str) -> str:
    """``text`` without fenced code blocks and inline code (where brackets are not links)."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    return re.sub(r"`[^`\n]*`", "", text)


def _anchors(page: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation but ``-`` and ``_`` dropped, spaces as ``-``."""
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.MULTILINE | re.DOTALL)
    anchors: set[str] = set()
    for heading in re.findall(r"^#+ (.*)$", text, flags=re.MULTILINE):
        slug = re.sub(r"[^\w\- ]", "", heading.replace("`", "").strip().lower()).replace(" ", "-")
        n = sum(a == slug or re.fullmatch(rf"{re.escape(slug)}-\d+", a) is not None for a in anchors)
        anchors.add(slug if n == 0 else f"{slug}-{n}")
    return anchors


def _links(page: Path) -> list[str]:
    """The link targets of ``page``: an anchor, a URL, or a path (with a ``.`` or ``/``: not the ``(x°)``
    of a formula such as ``[g, h](x°)``)."""
    return re.findall(r"\]\((#[\w-]+|[a-z]+://[^)\s]+|[\w.~-]*[./][\w./-]*(?:#[\w-]+)?)\)",
                      _prose(page.read_text()))


def test_anchor_rule():
    assert "check---expect-failure" in _anchors(ROOT / "docs" / "cli.md")
    assert {"write-your-first-system", "cli-and-exit-codes", "from-python"} <= _anchors(ROOT / "README.md")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_relative_links_resolve(page):
    links = [link for link in _links(page) if not re.match(r"[a-z]+:", link)]
    for link in links:
        target, _, anchor = link.partition("#")
        path = page if not target else (page.parent / target).resolve()
        assert path.exists(), f"{page.name}: {link}: no {path}"
        if anchor:
            assert path.suffix == ".md" and anchor in _anchors(path), f"{page.name}: {link}: no such heading"


def test_readme_links_every_new_page():
    linked = {(ROOT / link.partition("#")[0]).resolve() for link in _links(ROOT / "README.md")}
    for page in ("systems.md", "cli.md", "reproduce.md", "speed.md", "dsl.md", "formats.md"):
        assert (ROOT / "docs" / page).resolve() in linked, page


def test_exit_codes_are_the_same_in_readme_and_cli_docs():
    table = re.compile(r"^\| exit code \| meaning \|\n(?:\|.*\|\n)+", flags=re.MULTILINE)
    readme, cli = table.search(README), table.search((ROOT / "docs" / "cli.md").read_text())
    assert readme and cli and readme.group(0) == cli.group(0)
    assert [row.split("|")[1].strip() for row in readme.group(0).splitlines()[2:]] == ["0", "1", "2"]


def test_cli_docs_name_every_option():
    from certify import cli

    text = (ROOT / "docs" / "cli.md").read_text()
    commands = cli.build_parser()._subparsers._group_actions[0].choices
    for command in commands.values():
        for option in command._option_string_actions:
            if option.startswith("--") and option != "--help":
                assert option in text, option


def test_reproduce_counts_are_what_reproduce_finds():
    from collections import Counter

    from certify.reproduce import reproduce_all

    counts = Counter(row["verdict"] for row in reproduce_all())
    total = sum(counts.values())
    line = (f"{total} claims: {counts['reproduced']} reproduced, {counts['differs']} differs, "
            f"{counts['not_reproduced']} not_reproduced")
    doc = " ".join((ROOT / "docs" / "reproduce.md").read_text().split())
    assert line in doc
    assert (f"{total} rows: {counts['reproduced']} reproduced, {counts['differs']} differ, "
            f"{counts['not_reproduced']} not reproduced") in doc
    assert (f"{total} rows, {counts['reproduced']} reproduced, {counts['differs']} differ, "
            f"{counts['not_reproduced']} not reproduced") in " ".join(README.split())


def test_speed_summary_is_the_tables():
    speed = (ROOT / "docs" / "speed.md").read_text()
    ratios = {problem: float(ratio) for problem, ratio in
              re.findall(r"^\| ([^|]+?) \|[^|]*\|[^|]*\| ([\d.]+)× \|", speed, flags=re.MULTILINE)}
    searched = [r for p, r in ratios.items() if "level search" in p]
    low, high = re.search(r"(\d+)–(\d+)× faster than\s+SumOfSquares", README).groups()
    assert (int(low), int(high)) == (int(min(searched) + 0.5), int(max(searched) + 0.5))
    (duffing,) = [r for p, r in ratios.items() if "Duffing" in p]
    assert f"({duffing}× on the global Duffing problem" in README
    rk45 = re.search(r"RK45 is about \*\*(\d+)× slower\*\*", speed).group(1)
    assert f"about {rk45}× faster than RK45" in README
    for timing in ("about 3 minutes", "3 min 8 s", "about 15 minutes"):  # demo and test, test, test-all
        assert timing in " ".join(README.split()) and timing in " ".join(speed.split())
