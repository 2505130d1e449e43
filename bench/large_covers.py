"""The kernel on large covers: certificates of ``proofs/`` with their covers refined uniformly to 2^k leaves.

A leaf label ``L`` refined into ``[d, L, L]`` states the same thing on two halves, and the leaf checks
enclose on smaller boxes at least as well, so each refined certificate should keep its committed verdict
at every k: the script exits 1 if one does not (inconclusive on the kernel's work budget is shown as
``budget`` and allowed). Each case keeps only its certificate in the document and refines the named
covers together to exactly 2^k leaves: every leaf of the committed trees becomes 2^m or 2^(m+1) (the
first ones in walk order) leaves, cut along the coordinates in turn; ``linear`` leaves of
``interval_lyapunov`` must hold x* and stay whole. Per row: wall and CPU seconds (best of
``--repeats``), the work units the document charged (numbers.budget), the verdict.

    .venv/bin/python bench/large_covers.py [--k 12 17] [--only sta …] [--repeats R] [--json FILE]
    .venv/bin/python bench/large_covers.py --compare BASE.json NEW.json   # side by side, as ratios

The kernel is whatever ``certify`` imports: to compare with HEAD, ``git worktree add /tmp/base HEAD`` and
run the script (from this tree) once with ``PYTHONPATH=/tmp/base --json base.json`` and once without
(``--json new.json``), then ``--compare``; it exits 1 if a verdict or the work charged differs.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

PROOFS = Path(__file__).resolve().parents[1] / "proofs"
#: key: (proof file, certificate index, the covers refined, the dimension of each one's box: of every tree
#: of a list of covers)
CASES: dict[str, tuple[str, int, tuple[str, ...], dict[str, int]]] = {
    "smc_dynamic": ("smc_dynamic.cert.json", 0, ("cover",), {"cover": 5}),
    "sta": ("sta.cert.json", 0, ("cover",), {"cover": 6}),
    "implicit_scalar": ("implicit_scalar.cert.json", 1, ("cover",), {"cover": 2}),
    "pendulum": ("pendulum.cert.json", 1, ("cover",), {"cover": 2}),
    "arm_ik": ("arm_ik.cert.json", 1, ("cover",), {"cover": 8}),
    "host_r2": ("host_r2.cert.json", 0, ("z_covers", "zxi_covers"), {"z_covers": 1, "zxi_covers": 2}),
    "arm_pd_gravity": ("arm_pd_gravity.cert.json", 0, ("S_cover",), {"S_cover": 1}),
}
KEEP = {"pendulum": "linear"}  # labels left unsplit
#: arm_ik only with --only: its leaves cost 5·10⁵ units each (the budget ends it near 1 800 leaves), and
#: refined twice along θ2h, θ3h one of them is no longer proved (as at HEAD: bench/README.md)
DEFAULT = [case for case in CASES if case != "arm_ik"]


def _split(label: str, leaves: int, dim: int, depth: int) -> Any:
    """A full tree of ``leaves`` (a power of 2) copies of ``label``, cutting coordinate depth mod dim."""
    if leaves == 1:
        return label
    d = depth % dim
    return [d, _split(label, leaves // 2, dim, depth + 1), _split(label, leaves // 2, dim, depth + 1)]


def _count(tree: Any, keep: str = "") -> int:
    """The leaves of ``tree`` (those labelled ``keep`` left out)."""
    return int(tree != keep) if isinstance(tree, str) else _count(tree[1], keep) + _count(tree[2], keep)


def refine(trees: list[tuple[Any, int]], total: int, keep: str = "") -> list[Any] | None:
    """The trees (each with its box's dimension) with their leaves split so that they hold ``total``
    leaves together: each leaf becomes 2^m or 2^(m+1) leaves, except those labelled ``keep`` (a
    ``linear`` leaf of ``interval_lyapunov`` must hold x*: its halves would not); None if the trees
    already hold more."""
    kept = sum(_count(t) - _count(t, keep) for t, _ in trees)
    leaves, total = sum(_count(t, keep) for t, _ in trees), total - kept
    if total < leaves:
        return None
    m = (total // leaves).bit_length() - 1
    bigger = [(total - leaves * 2**m) // 2**m]  # leaves still to split once more, in walk order

    def go(node: Any, dim: int, depth: int) -> Any:
        if node == keep:
            return node
        if isinstance(node, str):
            extra = 1 if bigger[0] > 0 else 0
            bigger[0] -= extra
            return _split(node, 2 ** (m + extra), dim, depth)
        return [node[0], go(node[1], dim, depth + 1), go(node[2], dim, depth + 1)]

    return [go(t, dim, 0) for t, dim in trees]


def document(case: str, k: int) -> dict[str, Any] | None:
    """The document of ``case`` with its certificate's covers refined to 2^k leaves (None if the
    committed covers have more)."""
    name, index, keys, dims = CASES[case]
    doc = json.loads((PROOFS / name).read_text())
    cert = copy.deepcopy(doc["certificates"][index])
    inst = cert["instantiation"]
    trees: list[tuple[Any, int]] = []
    for key in keys:
        value = inst[key]
        trees += [(t, dims[key]) for t in value] if isinstance(value, list) and value and \
            not isinstance(value[0], int) else [(value, dims[key])]
    split = refine(trees, 2**k, KEEP.get(case, ""))
    if split is None:
        return None
    refined = iter(split)
    for key in keys:
        value = inst[key]
        inst[key] = [next(refined) for _ in value] if isinstance(value, list) and value and \
            not isinstance(value[0], int) else next(refined)
    doc["certificates"] = [cert]
    return doc


def _verify(doc: dict[str, Any]) -> tuple[Any, int]:
    """``verify_document(doc)`` and the work units it charged (read off the kernel's budget counter, which
    HEAD and this tree share: numbers.budget, numbers._Budget.left)."""
    from certify.kernel import numbers, verify  # the kernel on PYTHONPATH: HEAD's worktree or this tree

    spent = []

    @contextmanager
    def counted(units: int = numbers.MAX_WORK) -> Iterator[None]:
        with numbers.budget(units):
            try:
                yield
            finally:
                spent.append(units - (numbers._Budget.left or 0))

    saved, verify.budget = verify.budget, counted
    try:
        return verify.verify_document(doc), spent[0]
    finally:
        verify.budget = saved


def run(case: str, k: int, repeats: int = 1) -> dict[str, Any] | None:
    """One case at 2^k leaves: the best wall and CPU seconds of ``repeats`` checks, work, verdict."""
    doc = document(case, k)
    if doc is None:
        return None
    best = (float("inf"), float("inf"))
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        verdict, units = _verify(doc)
        best = min(best, (time.perf_counter() - start, time.process_time() - cpu))
    cert = verdict.certificates[0] if verdict.certificates else None
    v = cert.verdict if cert is not None else "rejected"
    details = [o.detail for o in cert.obligations if o.verdict != "verified"] if cert is not None else \
        [str(verdict.error)]
    if v == "inconclusive" and any("budget" in d for d in details):
        v = "budget"
    return {"case": case, "kind": doc["certificates"][0]["kind"], "k": k, "leaves": 2**k,
            "seconds": round(best[0], 3), "cpu": round(best[1], 3), "units": units, "verdict": v,
            "detail": details[0][:160] if details else ""}


def compare(base: list[dict[str, Any]], new: list[dict[str, Any]]) -> tuple[str, int]:
    """The side-by-side Markdown table (CPU seconds, HEAD / new, work units, verdicts) and the number of
    rows whose verdict or work differs."""
    index = {(r["case"], r["k"]): r for r in base}
    lines = ["| case | kind | leaves | HEAD s | new s | HEAD / new | work (units) | ns/unit | verdict |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    differ = 0
    for r in new:
        b = index.get((r["case"], r["k"]))
        if b is None:
            continue
        same = b["verdict"] == r["verdict"] and b["units"] == r["units"]
        differ += not same
        work = f"{r['units']:.3g}" if b["units"] == r["units"] else f"{b['units']:.3g} → {r['units']:.3g}"
        verdict = r["verdict"] if b["verdict"] == r["verdict"] else f"{b['verdict']} → {r['verdict']}"
        leaves = f"{r['leaves']:,}".replace(",", " ")
        lines.append(f"| {r['case']} | {r['kind']} | {leaves} | {b['cpu']:.2f} | {r['cpu']:.2f} | "
                     f"{b['cpu'] / max(r['cpu'], 1e-9):.2f}× | {work.replace('e+0', 'e')} | "
                     f"{r['cpu'] / r['units'] * 1e9:.0f} | {verdict} |")
    return "\n".join(lines), differ


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, nargs=2, default=[12, 17], metavar=("FIRST", "LAST"),
                    help="2^FIRST … 2^LAST leaves (default 12 17)")
    ap.add_argument("--only", nargs="+", choices=list(CASES), help="cases to run (default: all but arm_ik)")
    ap.add_argument("--repeats", type=int, default=1, help="checks per row; the best time is kept")
    ap.add_argument("--json", type=Path, help="write every row to this file")
    ap.add_argument("--compare", type=Path, nargs=2, metavar=("BASE", "NEW"),
                    help="print two --json files side by side; exit 1 if a verdict or the work differs")
    args = ap.parse_args(argv)
    if args.compare:
        table, differ = compare(*(json.loads(p.read_text()) for p in args.compare))
        print(table)
        return 1 if differ else 0
    import certify

    print(f"kernel: {Path(certify.__file__).parent}", flush=True)
    rows, bad = [], 0
    for case in args.only or DEFAULT:
        name, index, _, _ = CASES[case]
        committed = json.loads((PROOFS / name).read_text())
        committed["certificates"] = [committed["certificates"][index]]
        expected = _verify(committed)[0].certificates[0].verdict
        for k in range(args.k[0], args.k[1] + 1):
            row = run(case, k, args.repeats)
            if row is None:
                continue
            rows.append(row)
            ok = row["verdict"] in (expected, "budget")
            bad += not ok
            print(f"{case:16} {row['kind']:31} {row['leaves']:>7} leaves {row['seconds']:8.2f} s "
                  f"{row['cpu']:8.2f} s CPU {row['units']:10.3e} units  {row['verdict']}"
                  f"{'' if ok else ' (committed: ' + expected + ')'}  "
                  f"{row['detail'] if row['verdict'] != 'verified' else ''}", flush=True)
            if args.json:
                args.json.write_text(json.dumps(rows, indent=1))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
